// Reading speed of one mesh file, in a process of its own so that its peak memory is the read's:
// the format's reader (parse and convert), then validate_mesh (orientation, degenerate cells, ranges),
// each timed; file bytes per second and peak resident memory against the mesh's own size.
// Prints one JSON object. Usage: mesh_read_benchmark FILE
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"

namespace {

// Peak resident set of this process so far (VmHWM), in bytes.
double peak_rss_bytes() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      double kib = 0.0;
      status >> kib;
      return kib * 1024.0;
    }
    status.ignore(1 << 20, '\n');
  }
  return 0.0;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: mesh_read_benchmark FILE\n");
    return 2;
  }
  const std::filesystem::path path = argv[1];
  try {
    const double rss_before = peak_rss_bytes();
    const std::string ext = path.extension().string();
    strata::MeshFileInfo info;
    auto t = std::chrono::steady_clock::now();
    strata::Mesh mesh = ext == ".vtu"   ? strata::read_vtu(path, {}, &info)
                        : ext == ".msh" ? strata::read_gmsh(path, {}, &info)
                                        : strata::read_vtk_legacy(path, {}, &info);
    const double read_s = seconds_since(t);
    const double peak_after_read = peak_rss_bytes();
    t = std::chrono::steady_clock::now();
    strata::validate_mesh(mesh, path.string());
    const double validate_s = seconds_since(t);
    const double file_bytes = static_cast<double>(std::filesystem::file_size(path));
    const double mesh_bytes = static_cast<double>(mesh.positions.size() * sizeof(mesh.positions[0]) +
                                                  mesh.tets.size() * sizeof(mesh.tets[0]) +
                                                  mesh.scalars.size() * sizeof(mesh.scalars[0]));
    const double peak = peak_rss_bytes();
    const nlohmann::json j = {{"file", path.string()},
                              {"format", info.format},
                              {"tets", mesh.tets.size()},
                              {"points", mesh.positions.size()},
                              {"file_bytes", file_bytes},
                              {"read_s", read_s},
                              {"validate_s", validate_s},
                              {"read_mb_per_s", file_bytes / read_s / 1e6},
                              {"read_and_validate_mb_per_s", file_bytes / (read_s + validate_s) / 1e6},
                              {"mesh_bytes", mesh_bytes},
                              {"peak_rss_bytes", peak},
                              {"peak_rss_before_bytes", rss_before},
                              {"peak_rss_after_read_bytes", peak_after_read},
                              {"peak_over_mesh", (peak - rss_before) / mesh_bytes}};
    std::printf("%s\n", j.dump().c_str());
  } catch (const strata::Error& e) {
    std::fprintf(stderr, "mesh_read_benchmark: %s\n", e.what());
    return 1;
  }
}
