#include "lattice_generator.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <glm/geometric.hpp>

#include "error.hpp"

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

Mesh generate_lattice(const LatticeOptions& o) {
  for (int a = 0; a < 3; ++a)
    if (o.cells[a] < 1 || o.cells[a] > 2048)
      throw Error("mesh.cells must lie in 1..2048 per axis, got " + std::to_string(o.cells[a]));
  for (int a = 0; a < 3; ++a)
    if (!(o.box_max[a] > o.box_min[a])) throw Error("mesh.box: the maximum corner must exceed the minimum on every axis");
  if (!(o.jitter >= 0.0 && o.jitter < 0.25)) throw Error("mesh.jitter must lie in [0, 0.25) (fraction of a cell)");
  if (o.variant != "solid" && o.variant != "hole" && o.variant != "split")
    throw Error("mesh.variant = \"" + o.variant + "\" is unknown (valid: solid, hole, split)");
  lattice_field(o, o.box_min);  // rejects an unknown field before any allocation

  const int nx = o.cells[0], ny = o.cells[1], nz = o.cells[2];
  const glm::dvec3 h = (o.box_max - o.box_min) / glm::dvec3(nx, ny, nz);
  auto vid = [&](int i, int j, int k) { return static_cast<uint32_t>((k * (ny + 1) + j) * (nx + 1) + i); };

  Mesh m;
  m.scalar_name = o.field;
  m.scalar_location = ScalarLocation::point;
  m.positions.reserve(static_cast<std::size_t>(nx + 1) * (ny + 1) * (nz + 1));
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        glm::dvec3 p = o.box_min + glm::dvec3(i, j, k) * h;
        // Three draws for every vertex, used or not, so a vertex's offset does not depend on its neighbours.
        const glm::dvec3 d(u(rng), u(rng), u(rng));
        const bool interior = i > 0 && i < nx && j > 0 && j < ny && k > 0 && k < nz;
        if (interior) p += o.jitter * d * h;
        m.positions.emplace_back(p);
      }
  m.scalars.reserve(m.positions.size());
  for (const auto& p : m.positions) m.scalars.push_back(static_cast<float>(lattice_field(o, glm::dvec3(p))));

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
  m.tets.reserve(static_cast<std::size_t>(nx) * ny * nz * 6);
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
          m.tets.emplace_back(v[0], v[1], v[2], v[3]);
        }
      }
  return m;
}

}  // namespace strata
