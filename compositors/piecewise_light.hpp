#pragma once
// C++ twin of piecewise.glsl, for the CPU compositor and for building the pre-integration table: a
// segment split at control points, each linear piece's light in closed form up to Ψ = ∫₀¹ e^(−T(x)) dx,
// T(x) = p·x + q·x², taken by 4-point Gauss–Legendre on sub-intervals where T grows by at most ~1.
#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/vec3.hpp>

#include "core/transfer_function.hpp"

namespace strata {

template <class T>
T opacity_of(T x) {
  return x < T(1e-2) ? x * (T(1) - x * (T(0.5) - x * (T(1) / T(6)))) : T(1) - std::exp(-x);
}

// Ψ(p, q) − e^(−(p + q)) for a thin piece (p + q ≤ 0.1), from the Taylor series of e^(−T) integrated
// term by term up to T⁴: the error, below T⁵/120 < 1e−7, is far smaller than quadrature's cost. With
// Ψ = 1 − i1 + i2/2 − i3/6 + i4/24, i_k = ∫₀¹ (p·x + q·x²)^k dx, and e^(−t) = 1 − t + t²/2 − t³/6 + t⁴/24,
// the ones cancel and what is left is the polynomial below, its coefficients folded into constants: the
// quotients by 3, 5, 7 and 9 of the term-by-term form were a third of the CPU compositor's time.
// T is double or a GCC vector of doubles (the vector kernel of exact_list.cpp), so constants are plain doubles.
template <class T>
[[gnu::always_inline]] inline T thin_tail(T p, T q) {
  // Degree by degree: (t − i1), (i2 − t²)/2, −(i3 − t³)/6, (i4 − t⁴)/24.
  const T d1 = p * (1.0 / 2) + q * (2.0 / 3);
  const T d2 = p * (p * (-1.0 / 3) + q * (-3.0 / 4)) + q * q * (-2.0 / 5);
  const T d3 = p * (p * (p * (1.0 / 8) + q * (2.0 / 5)) + q * q * (5.0 / 12)) + q * q * q * (1.0 / 7);
  const T d4 = p * (p * (p * (p * (-1.0 / 30) + q * (-5.0 / 36)) + q * q * (-3.0 / 14)) + q * q * q * (-7.0 / 48)) +
               q * q * q * q * (-1.0 / 27);
  return d1 + d2 + d3 + d4;
}

// Ψ(p, q) to ~1e-7 relative (max_pieces = 32), or tighter with more pieces.
template <class T>
T psi_gl(T p, T q, int max_pieces = 32, T cutoff = T(16)) {
  const T t1 = p + q;
  const T xmax = t1 > cutoff ? T(2) * cutoff / (p + std::sqrt(std::max(p * p + T(4) * cutoff * q, T(0)))) : T(1);
  const T slope = std::max(p, p + T(2) * q * xmax);
  const int m = std::clamp(static_cast<int>(std::ceil(slope * xmax)), 1, max_pieces);
  const T h = xmax / T(m);
  static constexpr T node[4] = {T(0.0694318442029737), T(0.3300094782075719), T(0.6699905217924281), T(0.9305681557970263)};
  static constexpr T weight[4] = {T(0.1739274225687269), T(0.3260725774312731), T(0.3260725774312731), T(0.1739274225687269)};
  T sum = 0;
  for (int j = 0; j < m; ++j)
    for (int k = 0; k < 4; ++k) {
      const T x = (T(j) + node[k]) * h;
      sum += weight[k] * std::exp(-(p * x + q * x * x));
    }
  return sum * h;
}

// The transfer function's points in the layout both twins read: normalised s, then r, g, b, tau.
struct FlatPoints {
  std::vector<double> s, r, g, b, tau;
  explicit FlatPoints(const TransferFunction& tf) {
    for (const auto& p : tf.points()) s.push_back(p.s), r.push_back(p.r), g.push_back(p.g), b.push_back(p.b), tau.push_back(p.tau);
  }
  std::size_t size() const { return s.size(); }
};

struct SegmentResult {
  glm::dvec3 colour;
  double depth;
  double transmittance;  // e^(−depth), carried as a product of the pieces' factors
};

// One segment's premultiplied colour and optical depth; `psi(p, q)` supplies Ψ.
template <class Psi>
SegmentResult piecewise_segment(const FlatPoints& pts, double u0, double u1, double len, Psi&& psi) {
  const std::size_t n = pts.size();
  auto piece = [&](double inside, double u) {
    if (!(inside > pts.s[0])) return std::array<double, 4>{pts.r[0], pts.g[0], pts.b[0], pts.tau[0]};
    if (!(inside < pts.s[n - 1])) return std::array<double, 4>{pts.r[n - 1], pts.g[n - 1], pts.b[n - 1], pts.tau[n - 1]};
    std::size_t k = 1;
    while (k < n - 1 && !(inside < pts.s[k])) ++k;
    const double w = (u - pts.s[k - 1]) / (pts.s[k] - pts.s[k - 1]);
    return std::array<double, 4>{pts.r[k - 1] + w * (pts.r[k] - pts.r[k - 1]), pts.g[k - 1] + w * (pts.g[k] - pts.g[k - 1]),
                                 pts.b[k - 1] + w * (pts.b[k] - pts.b[k - 1]),
                                 pts.tau[k - 1] + w * (pts.tau[k] - pts.tau[k - 1])};
  };
  SegmentResult out{glm::dvec3(0.0), 0.0, 1.0};
  const bool rising = u1 > u0;
  double f0 = 0.0;
  double& through = out.transmittance;
  for (std::size_t i = 0; i <= n; ++i) {
    double f1 = 1.0;
    if (i < n) {
      const double ps = pts.s[rising ? i : n - 1 - i];
      if (!(rising ? (ps > u0 && ps < u1) : (ps < u0 && ps > u1))) continue;
      f1 = (ps - u0) / (u1 - u0);
    }
    if (f1 > f0 && out.depth < 40.0) {
      const double ua = u0 + (u1 - u0) * f0, ub = u0 + (u1 - u0) * f1, mid = 0.5 * (ua + ub);
      const auto a = piece(mid, ua), b = piece(mid, ub);
      const double l = (f1 - f0) * len;
      const double p = a[3] * l, q = 0.5 * (b[3] - a[3]) * l, t1 = p + q;
      const double gone = std::exp(-t1);
      const double op = t1 < 1e-2 ? opacity_of(t1) : 1.0 - gone;
      const glm::dvec3 ca(a[0], a[1], a[2]), cb(b[0], b[1], b[2]);
      glm::dvec3 light = ca * op;
      if (cb != ca) light += (cb - ca) * (t1 <= 0.1 ? thin_tail(p, q) : psi(p, q) - gone);
      out.colour += through * light;
      out.depth += t1;
      through *= gone;
    }
    f0 = f1;
  }
  return out;
}

}  // namespace strata
