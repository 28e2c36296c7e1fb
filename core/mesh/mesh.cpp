#include "core/mesh/mesh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <glm/geometric.hpp>

#include "core/error.hpp"

namespace strata {

double signed_volume(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
  return glm::dot(b - a, glm::cross(c - a, d - a)) / 6.0;
}

namespace {

glm::dvec3 pos(const Mesh& m, uint32_t i) { return glm::dvec3(m.positions[i]); }

double tet_volume(const Mesh& m, const glm::uvec4& t) {
  return signed_volume(pos(m, t.x), pos(m, t.y), pos(m, t.z), pos(m, t.w));
}

// A cell is degenerate when its volume is negligible next to the cube of its longest edge: an absolute
// threshold would misjudge meshes given in millimetres or kilometres alike.
bool degenerate(const Mesh& m, const glm::uvec4& t, double volume) {
  std::array<glm::dvec3, 4> p{pos(m, t.x), pos(m, t.y), pos(m, t.z), pos(m, t.w)};
  double e2 = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      glm::dvec3 d = p[i] - p[j];
      e2 = std::max(e2, glm::dot(d, d));
    }
  double e3 = e2 * std::sqrt(e2);
  return !(std::abs(volume) > 1e-12 * e3);
}

}  // namespace

ValidationReport validate_mesh(Mesh& mesh, const std::string& source) {
  const std::size_t np = mesh.positions.size();
  for (std::size_t i = 0; i < np; ++i) {
    const glm::vec3& p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error(source + ": point " + std::to_string(i) + " has a non-finite coordinate");
  }
  const std::size_t expected =
      mesh.scalar_location == ScalarLocation::point ? np : mesh.tets.size();
  if (mesh.scalars.size() != expected)
    throw Error(source + ": scalar '" + mesh.scalar_name + "' has " + std::to_string(mesh.scalars.size()) +
                " values, expected " + std::to_string(expected));
  for (std::size_t i = 0; i < mesh.scalars.size(); ++i)
    if (!std::isfinite(mesh.scalars[i]))
      throw Error(source + ": scalar '" + mesh.scalar_name + "' is not finite at " +
                  (mesh.scalar_location == ScalarLocation::point ? "point " : "cell ") + std::to_string(i));
  for (std::size_t c = 0; c < mesh.tets.size(); ++c)
    for (int k = 0; k < 4; ++k)
      if (mesh.tets[c][k] >= np)
        throw Error(source + ": cell " + std::to_string(c) + " refers to point " +
                    std::to_string(mesh.tets[c][k]) + ", but the mesh has " + std::to_string(np) + " points");

  ValidationReport report;
  std::size_t kept = 0;
  for (std::size_t c = 0; c < mesh.tets.size(); ++c) {
    glm::uvec4 t = mesh.tets[c];
    double v = tet_volume(mesh, t);
    if (degenerate(mesh, t, v)) {
      ++report.zero_volume_removed;
      continue;
    }
    if (v < 0.0) {
      std::swap(t.z, t.w);
      ++report.reoriented;
    }
    if (mesh.scalar_location == ScalarLocation::cell) mesh.scalars[kept] = mesh.scalars[c];
    mesh.tets[kept++] = t;
  }
  mesh.tets.resize(kept);
  if (mesh.scalar_location == ScalarLocation::cell) mesh.scalars.resize(kept);
  return report;
}

namespace {

struct DisjointSets {
  std::vector<uint32_t> parent;
  explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) { parent[find(a)] = find(b); }
};

// Components are counted through shared faces: cells touching only at an edge or vertex are, for a
// renderer, separate pieces.
std::size_t count_components(const Mesh& m) {
  const std::size_t nt = m.tets.size();
  if (nt == 0) return 0;
  struct Face {
    std::array<uint32_t, 3> v;
    uint32_t cell;
  };
  std::vector<Face> faces;
  faces.reserve(nt * 4);
  for (uint32_t c = 0; c < nt; ++c) {
    const glm::uvec4& t = m.tets[c];
    const std::array<std::array<uint32_t, 3>, 4> f{{{t.y, t.z, t.w}, {t.x, t.z, t.w}, {t.x, t.y, t.w}, {t.x, t.y, t.z}}};
    for (auto v : f) {
      std::sort(v.begin(), v.end());
      faces.push_back({v, c});
    }
  }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.v < b.v; });
  DisjointSets sets(nt);
  for (std::size_t i = 1; i < faces.size(); ++i)
    if (faces[i].v == faces[i - 1].v) sets.unite(faces[i].cell, faces[i - 1].cell);
  std::size_t n = 0;
  for (uint32_t c = 0; c < nt; ++c) n += sets.find(c) == c;
  return n;
}

}  // namespace

MeshStats compute_stats(const Mesh& m, bool components) {
  MeshStats s;
  s.points = m.positions.size();
  s.tetrahedra = m.tets.size();
  if (!m.positions.empty()) {
    s.bounds_min = s.bounds_max = glm::dvec3(m.positions[0]);
    for (const auto& p : m.positions) {
      s.bounds_min = glm::min(s.bounds_min, glm::dvec3(p));
      s.bounds_max = glm::max(s.bounds_max, glm::dvec3(p));
    }
  }
  if (!m.scalars.empty()) {
    auto [lo, hi] = std::minmax_element(m.scalars.begin(), m.scalars.end());
    s.scalar_min = *lo;
    s.scalar_max = *hi;
  }
  s.min_volume = m.tets.empty() ? 0.0 : INFINITY;
  for (const auto& t : m.tets) {
    std::array<glm::dvec3, 4> p{pos(m, t.x), pos(m, t.y), pos(m, t.z), pos(m, t.w)};
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) s.max_edge = std::max(s.max_edge, glm::length(p[i] - p[j]));
    double v = signed_volume(p[0], p[1], p[2], p[3]);
    s.min_volume = std::min(s.min_volume, v);
    s.total_volume += v;
  }
  if (components) s.components = count_components(m);
  return s;
}

}  // namespace strata
