#pragma once
// Independent 3-D answers for the projector tests: rays clipped against half-spaces, no rasterisation.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace strata::oracle {

struct Hit {
  double t_in, t_out;  // ray parameters of entry and exit (unit direction: distances)
  int face_in, face_out;
};

// The ray o + t·d against the tetrahedron (a, b, c, e): clipping by its four face planes.
inline std::optional<Hit> ray_tet(const glm::dvec3& o, const glm::dvec3& d, const std::array<glm::dvec3, 4>& v) {
  static constexpr int faces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  Hit h{-INFINITY, INFINITY, -1, -1};
  for (int f = 0; f < 4; ++f) {
    const glm::dvec3 p = v[faces[f][0]];
    glm::dvec3 n = glm::cross(v[faces[f][1]] - p, v[faces[f][2]] - p);
    if (glm::dot(n, v[f] - p) > 0) n = -n;  // outward: away from the opposite vertex
    const double nd = glm::dot(n, d), dist = glm::dot(n, p - o);
    if (nd == 0.0) {
      if (dist < 0.0) return std::nullopt;
      continue;
    }
    const double t = dist / nd;
    if (nd < 0.0) {
      if (t > h.t_in) h.t_in = t, h.face_in = f;
    } else if (t < h.t_out) {
      h.t_out = t, h.face_out = f;
    }
  }
  if (!(h.t_out > h.t_in)) return std::nullopt;
  return h;
}

// Linear interpolation of per-vertex values at point x through 3-D barycentric coordinates.
inline double barycentric_value(const std::array<glm::dvec3, 4>& v, const std::array<double, 4>& s, const glm::dvec3& x) {
  const glm::dmat3 m(v[1] - v[0], v[2] - v[0], v[3] - v[0]);
  const glm::dvec3 w = glm::inverse(m) * (x - v[0]);
  return s[0] * (1.0 - w.x - w.y - w.z) + s[1] * w.x + s[2] * w.y + s[3] * w.z;
}

struct Slab {
  double t_in, t_out;
  int axis_in, axis_out;  // which slab bounds the entry and exit (−1: none)
};

// The ray against an axis-aligned box: Kay & Kajiya's slab test.
inline std::optional<Slab> ray_box(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi) {
  Slab s{-INFINITY, INFINITY, -1, -1};
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return std::nullopt;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    int side0 = 2 * a, side1 = 2 * a + 1;
    if (t0 > t1) std::swap(t0, t1), std::swap(side0, side1);
    if (t0 > s.t_in) s.t_in = t0, s.axis_in = side0;
    if (t1 < s.t_out) s.t_out = t1, s.axis_out = side1;
  }
  if (!(s.t_out > s.t_in)) return std::nullopt;
  return s;
}

}  // namespace strata::oracle
