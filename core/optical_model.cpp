#include "core/optical_model.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace strata {

namespace {

// Beyond this optical depth the remaining light is below e^−50 and contributes nothing in double.
constexpr double kOpaqueDepth = 50.0;

// ∫₀^len exp(−(τ0·t + (τ1 − τ0)·t²/(2·len))) dt.
double transmittance_integral(double tau0, double tau1, double len) {
  const double a = (tau1 - tau0) / (2.0 * len);  // T(t) = tau0·t + a·t²
  if (a == 0.0) return tau0 > 0.0 ? -std::expm1(-tau0 * len) / tau0 : len;
  const double total = 0.5 * (tau0 + tau1) * len;
  double upper = len;
  if (total > kOpaqueDepth) {
    // The t at which T reaches kOpaqueDepth: a root of a·t² + tau0·t − kOpaqueDepth = 0 in [0, len].
    const double disc = tau0 * tau0 + 4.0 * a * kOpaqueDepth;
    upper = std::min(len, 2.0 * kOpaqueDepth / (tau0 + std::sqrt(std::max(0.0, disc))));
  }
  static constexpr double x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
  static constexpr double w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  const int pieces = 1 + static_cast<int>(std::min(total, kOpaqueDepth));
  const double h = upper / pieces;
  double sum = 0.0;
  for (int p = 0; p < pieces; ++p) {
    const double mid = (p + 0.5) * h, half = 0.5 * h;
    for (int k = 0; k < 4; ++k)
      for (double t : {mid - half * x[k], mid + half * x[k]}) sum += w[k] * half * std::exp(-(tau0 * t + a * t * t));
  }
  return sum;
}

}  // namespace

SegmentLight integrate_segment(const TransferFunction& tf, const Segment& seg) {
  SegmentLight out;
  const double len = seg.length;
  if (!(len > 0.0)) return out;
  const double u0 = tf.normalise(seg.s_front), u1 = tf.normalise(seg.s_back);
  // Break points in t ∈ [0, 1] (fraction of the length) where the ray crosses a control point.
  thread_local std::vector<double> breaks;
  breaks.assign({0.0, 1.0});
  const double lo = std::min(u0, u1), hi = std::max(u0, u1);
  for (const auto& p : tf.points())
    if (p.s > lo && p.s < hi) breaks.push_back((p.s - u0) / (u1 - u0));
  std::sort(breaks.begin(), breaks.end());

  double depth = 0.0;  // optical depth from the segment's entry so far
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
    const double f0 = breaks[k], f1 = breaks[k + 1];
    if (!(f1 > f0)) continue;
    const double ua = u0 + (u1 - u0) * f0, ub = u0 + (u1 - u0) * f1;
    const double mid = 0.5 * (ua + ub);
    const TransferSample a = tf.piece_at(mid, ua), b = tf.piece_at(mid, ub);
    const double piece = (f1 - f0) * len;
    const double tau_depth = 0.5 * (a.tau + b.tau) * piece;
    const double through = std::exp(-depth);
    if (depth < kOpaqueDepth) {
      const double end = std::exp(-tau_depth);
      const glm::dvec3 ca(a.r, a.g, a.b), cb(b.r, b.g, b.b);
      glm::dvec3 light = ca - cb * end;
      if (ca != cb) light += (cb - ca) / piece * transmittance_integral(a.tau, b.tau, piece);
      out.colour += through * light;
    }
    depth += tau_depth;
  }
  out.optical_depth = depth;
  return out;
}

glm::dvec4 composite_list(const TransferFunction& tf, std::span<const Segment> back_to_front) {
  glm::dvec4 acc(0.0);
  for (const Segment& s : back_to_front) {
    const SegmentLight l = integrate_segment(tf, s);
    const double keep = std::exp(-l.optical_depth);
    acc = glm::dvec4(l.colour + keep * glm::dvec3(acc), (1.0 - keep) + keep * acc.a);
  }
  return acc;
}

}  // namespace strata
