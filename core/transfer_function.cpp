#include "core/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace strata {

TransferFunction::TransferFunction(std::vector<ControlPoint> points, double range_min, double range_max)
    : points_(std::move(points)), range_min_(range_min), range_max_(range_max) {
  if (points_.empty()) throw Error("transfer_function.points must hold at least one control point");
  if (!std::isfinite(range_min_) || !std::isfinite(range_max_))
    throw Error("transfer_function.range must be finite");
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const ControlPoint& p = points_[i];
    const std::string where = "transfer_function.points[" + std::to_string(i) + "]";
    if (!std::isfinite(p.s)) throw Error(where + ": s must be finite");
    for (double c : {p.r, p.g, p.b})
      if (!(c >= 0.0 && c <= 1.0)) throw Error(where + ": colour components must lie in [0, 1]");
    if (!(p.tau >= 0.0) || !std::isfinite(p.tau)) throw Error(where + ": tau must be finite and >= 0");
    if (i > 0 && p.s < points_[i - 1].s) throw Error(where + ": control points must be sorted by s");
  }
}

TransferSample TransferFunction::at(double s) const { return piece_at(s, s); }

TransferSample TransferFunction::piece_at(double inside, double s) const {
  const ControlPoint& first = points_.front();
  const ControlPoint& last = points_.back();
  if (!(inside > first.s)) return {first.r, first.g, first.b, first.tau};
  if (!(inside < last.s)) return {last.r, last.g, last.b, last.tau};
  auto it = std::upper_bound(points_.begin(), points_.end(), inside, [](double v, const ControlPoint& p) { return v < p.s; });
  const ControlPoint& b = *it;
  const ControlPoint& a = *(it - 1);
  const double w = (s - a.s) / (b.s - a.s);
  return {a.r + w * (b.r - a.r), a.g + w * (b.g - a.g), a.b + w * (b.b - a.b), a.tau + w * (b.tau - a.tau)};
}

std::vector<ControlPoint> TransferFunction::default_points() {
  return {{0.0, 0.05, 0.05, 0.30, 0.0}, {0.5, 0.20, 0.90, 0.30, 2.0}, {1.0, 1.00, 0.15, 0.05, 8.0}};
}

}  // namespace strata
