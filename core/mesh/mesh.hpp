#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace strata {

enum class ScalarLocation { point, cell };

// A tetrahedral mesh with the one scalar being rendered: per vertex (linear inside each cell) or per
// cell (constant inside it). Readers and generators produce it; validate_mesh() makes it safe to render.
struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec4> tets;
  std::vector<float> scalars;  // positions.size() entries for point data, tets.size() for cell data
  ScalarLocation scalar_location = ScalarLocation::point;
  std::string scalar_name;
};

struct MeshStats {
  std::size_t points = 0;
  std::size_t tetrahedra = 0;
  glm::dvec3 bounds_min{0.0};
  glm::dvec3 bounds_max{0.0};
  double max_edge = 0.0;
  double min_volume = 0.0;
  double total_volume = 0.0;
  float scalar_min = 0.0f;
  float scalar_max = 0.0f;
  std::size_t components = 0;  // connected through shared faces
};

struct ValidationReport {
  std::size_t zero_volume_removed = 0;
  std::size_t reoriented = 0;
};

// Checks indices and values (throws Error naming `source`, the cell or point and the problem), drops
// zero-volume cells and flips inverted ones so every cell has positive volume.
ValidationReport validate_mesh(Mesh& mesh, const std::string& source);

// `components`: also count face-connected components (a sort of every face: skip it where only bounds
// and ranges are wanted).
MeshStats compute_stats(const Mesh& mesh, bool components = true);

// Signed volume of tetrahedron (a, b, c, d); positive when (b−a, c−a, d−a) is right-handed.
double signed_volume(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d);

}  // namespace strata
