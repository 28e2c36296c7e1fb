#include "core/mesh/lattice_generator.hpp"

#include <array>
#include <cmath>
#include <vector>
#include <numbers>

#include <glm/geometric.hpp>

#include "core/error.hpp"

namespace strata {

namespace {

glm::dvec3 unit_coords(const LatticeOptions& o, const glm::dvec3& p) { return (p - o.box_min) / (o.box_max - o.box_min); }

// Marschner & Lobb (1994) on [−1, 1]³ with their constants f_M = 6, α = 0.25; values in [0, 1].
double marschner_lobb(const glm::dvec3& q) {
  constexpr double fm = 6.0, alpha = 0.25, pi = std::numbers::pi;
  const double r = std::sqrt(q.x * q.x + q.y * q.y);
  const double rho = std::cos(2.0 * pi * fm * std::cos(pi * r / 2.0));
  return (1.0 - std::sin(pi * q.z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha));
}

// Three fixed Gaussians in unit box coordinates: a smooth field with interior maxima and a few
// overlapping features, the same for every seed so scenes stay comparable.
double blobs(const glm::dvec3& u) {
  struct Blob {
    glm::dvec3 c;
    double sigma, weight;
  };
  static constexpr Blob kBlobs[] = {
      {{0.35, 0.40, 0.45}, 0.16, 1.0}, {{0.68, 0.62, 0.55}, 0.12, 0.8}, {{0.50, 0.30, 0.75}, 0.09, 0.6}};
  double v = 0.0;
  for (const auto& b : kBlobs) {
    const glm::dvec3 d = u - b.c;
    v += b.weight * std::exp(-glm::dot(d, d) / (2.0 * b.sigma * b.sigma));
  }
  return v;
}

}  // namespace

double lattice_field(const LatticeOptions& o, const glm::dvec3& p) {
  const glm::dvec3 u = unit_coords(o, p);
  if (o.field == "blobs") return blobs(u);
  if (o.field == "marschner_lobb") return marschner_lobb(2.0 * u - 1.0);
  if (o.field == "ramp") return u.x;
  if (o.field == "constant") return 1.0;
  throw Error("mesh.field = \"" + o.field + "\" is unknown (valid: blobs, marschner_lobb, ramp, constant)");
}

namespace {

void check_options(const LatticeOptions& o) {
  // Vertex ids are 32-bit: the lattice may be long on one axis (a deep scene seen end-on) as long as its
  // vertices fit.
  for (int a = 0; a < 3; ++a)
    if (o.cells[a] < 1) throw Error("mesh.cells must be at least 1 per axis, got " + std::to_string(o.cells[a]));
  const uint64_t vertices = uint64_t(o.cells[0] + 1) * uint64_t(o.cells[1] + 1) * uint64_t(o.cells[2] + 1);
  if (vertices > UINT32_MAX)
    throw Error("mesh.cells = [" + std::to_string(o.cells[0]) + ", " + std::to_string(o.cells[1]) + ", " + std::to_string(o.cells[2]) +
                "] needs " + std::to_string(vertices) + " vertices, more than 32-bit vertex ids hold (4294967295)");
  for (int a = 0; a < 3; ++a)
    if (!(o.box_max[a] > o.box_min[a])) throw Error("mesh.box: the maximum corner must exceed the minimum on every axis");
  if (!(o.jitter >= 0.0 && o.jitter < 0.25)) throw Error("mesh.jitter must lie in [0, 0.25) (fraction of a cell)");
  if (o.variant != "solid" && o.variant != "hole" && o.variant != "split")
    throw Error("mesh.variant = \"" + o.variant + "\" is unknown (valid: solid, hole, split)");
  lattice_field(o, o.box_min);  // rejects an unknown field before any allocation
}

// A counter-based generator (splitmix64), so each vertex's jitter depends on the seed and its own index
// alone and any part of the lattice can be generated without the rest.
uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
double unit(uint64_t bits) { return (bits >> 11) * (2.0 / 9007199254740992.0) - 1.0; }

// Visits the full lattice's cells in generation order: f(cell index, i, j, k, orientation, vertex ids).
template <class F>
void for_each_cell(const LatticeOptions& o, F&& f) {
  const int nx = o.cells[0], ny = o.cells[1], nz = o.cells[2];
  const glm::dvec3 h = (o.box_max - o.box_min) / glm::dvec3(nx, ny, nz);
  auto vid = [&](int i, int j, int k) { return static_cast<uint32_t>((uint64_t(k) * (ny + 1) + j) * (nx + 1) + i); };
  const glm::dvec3 centre = 0.5 * (o.box_min + o.box_max);
  const glm::dvec3 extent = o.box_max - o.box_min;
  const double hole_radius = 0.3 * std::min(extent.x, std::min(extent.y, extent.z));
  auto keep = [&](const glm::dvec3& c) {
    if (o.variant == "hole") return glm::length(c - centre) > hole_radius;
    if (o.variant == "split") return std::abs(c.x - centre.x) > 0.1 * extent.x;
    return true;
  };
  // Kuhn's 6 tetrahedra: corner 000 to 111 through one axis step at a time, one tet per axis order.
  // Odd axis orders give negative volume, so their last two vertices are swapped.
  static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  static constexpr bool kOdd[6] = {false, true, true, false, false, true};
  uint64_t cell = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!keep(o.box_min + (glm::dvec3(i, j, k) + 0.5) * h)) continue;
        for (int o6 = 0; o6 < 6; ++o6) {
          const auto& order = kOrders[o6];
          int c[3] = {i, j, k};
          std::array<uint32_t, 4> v;
          v[0] = vid(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[order[s]];
            v[s + 1] = vid(c[0], c[1], c[2]);
          }
          if (kOdd[o6]) std::swap(v[2], v[3]);
          f(cell++, i, j, k, v);
        }
      }
}

}  // namespace

uint64_t lattice_cell_count(const LatticeOptions& o) {
  check_options(o);
  uint64_t n = 0;
  for_each_cell(o, [&](uint64_t, int, int, int, const std::array<uint32_t, 4>&) { ++n; });
  return n;
}

Mesh generate_lattice(const LatticeOptions& o) {
  return generate_lattice(o, [](uint64_t, int, int, int) { return true; });
}

Mesh generate_lattice(const LatticeOptions& o, const LatticeCellFilter& keep_cell) {
  check_options(o);
  const int nx = o.cells[0], ny = o.cells[1], nz = o.cells[2];
  const glm::dvec3 h = (o.box_max - o.box_min) / glm::dvec3(nx, ny, nz);
  const uint64_t points = uint64_t(nx + 1) * (ny + 1) * (nz + 1);
  Mesh m;
  m.scalar_name = o.field;
  m.scalar_location = ScalarLocation::point;
  std::vector<uint32_t> local(points, UINT32_MAX);
  auto point = [&](uint32_t g) {
    if (local[g] != UINT32_MAX) return local[g];
    const int i = static_cast<int>(g % (nx + 1)), j = static_cast<int>(g / (nx + 1) % (ny + 1)), k = static_cast<int>(g / (uint64_t(nx + 1) * (ny + 1)));
    glm::dvec3 p = o.box_min + glm::dvec3(i, j, k) * h;
    const bool interior = i > 0 && i < nx && j > 0 && j < ny && k > 0 && k < nz;
    if (interior && o.jitter > 0.0) {
      const uint64_t base = mix(o.seed ^ (uint64_t(g) * 3));
      p += o.jitter * glm::dvec3(unit(mix(base)), unit(mix(base + 1)), unit(mix(base + 2))) * h;
    }
    local[g] = static_cast<uint32_t>(m.positions.size());
    m.positions.emplace_back(p);
    m.scalars.push_back(static_cast<float>(lattice_field(o, glm::dvec3(glm::vec3(p)))));
    return local[g];
  };
  for_each_cell(o, [&](uint64_t cell, int i, int j, int k, const std::array<uint32_t, 4>& v) {
    if (keep_cell(cell, i, j, k)) m.tets.emplace_back(point(v[0]), point(v[1]), point(v[2]), point(v[3]));
  });
  return m;
}

}  // namespace strata
