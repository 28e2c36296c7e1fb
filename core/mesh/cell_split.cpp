#include "core/mesh/cell_split.hpp"

#include <algorithm>
#include <array>
#include <cstddef>

namespace strata {

namespace {

using Quad = std::array<uint32_t, 4>;
using Wedge = std::array<uint32_t, 6>;  // triangles 0-2 and 3-5, edges i–(i+3)

// Whether quad a-b-c-d (in cyclic order) is cut along a-c rather than b-d: the diagonal through the
// lowest index, which both cells sharing the face agree on.
bool cuts_ac(const Quad& q) { return std::min(q[0], q[2]) < std::min(q[1], q[3]); }

void split_pyramid(const Quad& base, uint32_t apex, std::vector<glm::uvec4>& out) {
  const int s = cuts_ac(base) ? 0 : 1;
  out.emplace_back(base[s], base[s + 1], base[(s + 2) % 4], apex);
  out.emplace_back(base[s], base[(s + 2) % 4], base[(s + 3) % 4], apex);
}

// Dompierre et al.: relabel so that the lowest vertex is u[0]; the two quads through it are then cut from
// it, and only the third quad (u1 u2 u5 u4) chooses between the two remaining splits.
void split_wedge(const Wedge& w, std::vector<glm::uvec4>& out) {
  const auto k = static_cast<int>(std::min_element(w.begin(), w.end()) - w.begin());
  const int b = k % 3, t = k < 3 ? 0 : 3, o = 3 - t;  // o: the other triangle
  const Wedge u{w[t + b], w[t + (b + 1) % 3], w[t + (b + 2) % 3], w[o + b], w[o + (b + 1) % 3], w[o + (b + 2) % 3]};
  if (std::min(u[1], u[5]) < std::min(u[2], u[4])) {
    out.emplace_back(u[0], u[1], u[2], u[5]);
    out.emplace_back(u[0], u[1], u[5], u[4]);
  } else {
    out.emplace_back(u[0], u[1], u[2], u[4]);
    out.emplace_back(u[0], u[4], u[2], u[5]);
  }
  out.emplace_back(u[0], u[4], u[5], u[3]);
}

// Corner positions in VTK's hexahedron order, as quads whose i-th corners are joined by hex edges.
struct OppositeFaces {
  std::array<int, 4> a, b;
};
constexpr OppositeFaces kOppositeFaces[] = {
    {{0, 1, 2, 3}, {4, 5, 6, 7}},
    {{0, 1, 5, 4}, {3, 2, 6, 7}},
    {{0, 3, 7, 4}, {1, 2, 6, 5}},
};
constexpr std::array<int, 4> kHexFaces[] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                            {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

void split_hexahedron(std::span<const uint32_t> v, std::vector<glm::uvec4>& out, std::vector<glm::vec3>& positions,
                      std::vector<float>* point_scalars) {
  const auto quad = [&](const std::array<int, 4>& f) { return Quad{v[f[0]], v[f[1]], v[f[2]], v[f[3]]}; };
  for (const OppositeFaces& pair : kOppositeFaces) {
    const Quad a = quad(pair.a), b = quad(pair.b);
    if (cuts_ac(a) != cuts_ac(b)) continue;
    // Parallel diagonals span a plane that halves the hexahedron into two wedges whose every quad face
    // (hex faces and the shared cut) is then cut by its own lowest-index diagonal.
    const int s = cuts_ac(a) ? 0 : 1;
    const int s1 = s + 1, s2 = (s + 2) % 4, s3 = (s + 3) % 4;
    split_wedge({a[s], a[s1], a[s2], b[s], b[s1], b[s2]}, out);
    split_wedge({a[s], a[s2], a[s3], b[s], b[s2], b[s3]}, out);
    return;
  }
  // No conforming split on the corners alone: a centre vertex, and a tetrahedron from it to each half
  // of every (min-diagonal cut) face.
  glm::dvec3 sum(0.0);
  for (uint32_t i : v) sum += glm::dvec3(positions[i]);
  const auto centre = static_cast<uint32_t>(positions.size());
  positions.push_back(glm::vec3(sum / 8.0));
  // An empty vector is cell data (or none yet): it has no per-vertex values to average.
  if (point_scalars && !point_scalars->empty()) {
    double s = 0.0;
    for (uint32_t i : v) s += (*point_scalars)[i];
    point_scalars->push_back(static_cast<float>(s / 8.0));
  }
  for (const auto& f : kHexFaces) {
    const Quad q = quad(f);
    const int s = cuts_ac(q) ? 0 : 1;
    out.emplace_back(q[s], q[s + 1], q[(s + 2) % 4], centre);
    out.emplace_back(q[s], q[(s + 2) % 4], q[(s + 3) % 4], centre);
  }
}

}  // namespace

void split_cell(CellShape shape, std::span<const uint32_t> v, std::vector<glm::uvec4>& out,
                std::vector<glm::vec3>& positions, std::vector<float>* point_scalars) {
  switch (shape) {
    case CellShape::tetrahedron:
      out.emplace_back(v[0], v[1], v[2], v[3]);
      return;
    case CellShape::pyramid:
      split_pyramid({v[0], v[1], v[2], v[3]}, v[4], out);
      return;
    case CellShape::wedge:
      split_wedge({v[0], v[1], v[2], v[3], v[4], v[5]}, out);
      return;
    case CellShape::hexahedron:
      split_hexahedron(v.first(8), out, positions, point_scalars);
      return;
  }
}

int max_tetrahedra(CellShape shape) {
  switch (shape) {
    case CellShape::tetrahedron:
      return 1;
    case CellShape::pyramid:
      return 2;
    case CellShape::wedge:
      return 3;
    case CellShape::hexahedron:
      return 12;
  }
  return 12;
}

int corner_count(CellShape shape) {
  switch (shape) {
    case CellShape::tetrahedron:
      return 4;
    case CellShape::pyramid:
      return 5;
    case CellShape::wedge:
      return 6;
    case CellShape::hexahedron:
      return 8;
  }
  return 0;
}

}  // namespace strata
