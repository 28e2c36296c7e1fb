#include "cell_order.hpp"

#include <algorithm>
#include <cstring>

#include "error.hpp"

namespace strata {

CellOrder parse_cell_order(const std::string& name) {
  if (name == "incoming") return CellOrder::incoming;
  if (name == "centroid") return CellOrder::centroid;
  throw Error("order = \"" + name + "\" is unknown (valid: incoming, centroid)");
}

const char* to_string(CellOrder order) { return order == CellOrder::centroid ? "centroid" : "incoming"; }

std::vector<uint32_t> cell_order(const Mesh& mesh, const Camera& camera, CellOrder order) {
  if (order == CellOrder::incoming) return {};
  const std::size_t n = mesh.tets.size();
  // Keys: decreasing depth as increasing unsigned integers, then an LSD radix sort (stable, 4 passes
  // of 8 bits): linear in the cells, which matters at 10^7 cells per frame.
  std::vector<uint32_t> key(n);
  for (std::size_t c = 0; c < n; ++c) {
    const glm::uvec4 t = mesh.tets[c];
    glm::dvec3 centroid(0.0);
    for (int k = 0; k < 4; ++k) centroid += glm::dvec3(mesh.positions[t[k]]);
    const float depth = static_cast<float>(camera.depth(0.25 * centroid)) + 0.0f;
    uint32_t bits;
    std::memcpy(&bits, &depth, sizeof bits);
    const uint32_t ascending = (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
    key[c] = ~ascending;
  }
  std::vector<uint32_t> a(n), b(n);
  for (std::size_t c = 0; c < n; ++c) a[c] = static_cast<uint32_t>(c);
  for (int shift = 0; shift < 32; shift += 8) {
    std::size_t count[257] = {};
    for (uint32_t c : a) ++count[((key[c] >> shift) & 255u) + 1];
    for (int d = 0; d < 256; ++d) count[d + 1] += count[d];
    for (uint32_t c : a) b[count[(key[c] >> shift) & 255u]++] = c;
    a.swap(b);
  }
  return a;
}

}  // namespace strata
