#include "projectors/projection_driver.hpp"

namespace strata {

nlohmann::json ProjectionStats::to_json() const {
  nlohmann::json h = nlohmann::json::array();
  for (std::size_t b = 0; b < histogram.size(); ++b) {
    const std::size_t lo = b == 0 ? 0 : std::size_t{1} << (b - 1), hi = b == 0 ? 0 : (std::size_t{1} << b) - 1;
    h.push_back({{"min", lo}, {"max", hi}, {"lists", histogram[b]}});
  }
  return {{"segments", segments}, {"covered_pixels", covered_pixels}, {"longest_list", longest_list}, {"list_lengths", h},
          {"peak_bytes", peak_bytes}, {"bin_entries", bin_entries}, {"bin", bin}, {"threads", threads},
          {"seconds", {{"bin", bin_seconds}, {"count", count_seconds}, {"fill", fill_seconds}}}};
}

}  // namespace strata

namespace strata {

void screen_positions(const Mesh& mesh, const Camera& camera, int threads, ScreenVertices& out) {
  const std::string what = " of " + std::to_string(mesh.positions.size()) + " vertices";
  size_buffer(out.position, mesh.positions.size(), "the screen positions" + what);
  size_buffer(out.snapped, mesh.positions.size(), "the snapped screen positions" + what);
  parallel_for(out.position.size(), threads, 4096, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const glm::dvec3 p = camera.to_screen(glm::dvec3(mesh.positions[i]));
      out.position[i] = p;
      const bool near = std::abs(p.x) <= kMaxScreenCoordinate && std::abs(p.y) <= kMaxScreenCoordinate;
      out.snapped[i] = near ? SnappedPoint{snap(p.x), snap(p.y)} : SnappedPoint{kFarVertex, 0};
    }
  });
}

}  // namespace strata
