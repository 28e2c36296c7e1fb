#include "viewer/frame_budget.hpp"

#include <algorithm>
#include <cmath>

namespace strata {

namespace {
// The fit follows this many recent frames: enough to see two levels, few enough to follow the view.
constexpr std::size_t kWindow = 12;
// A level above the current one must be predicted this far inside the budget: noise alone should not
// make the scale flip between two levels every frame.
constexpr double kClimbMargin = 0.85;
}  // namespace

void FrameBudget::record(double scale, double seconds) {
  recent_.push_back({scale, seconds});
  if (recent_.size() > kWindow) recent_.pop_front();
  last_scale_ = scale;
}

void FrameBudget::reset() { recent_.clear(); }

double FrameBudget::predict(double scale) const {
  if (recent_.empty()) return 0.0;
  // Least squares of t = f + k s² over the recent frames, f and k kept non-negative; with one level
  // seen, the cost is taken as all per pixel (which overrates larger levels, so climbing is cautious).
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Sample& s : recent_) {
    const double x = s.scale * s.scale;
    n += 1, sx += x, sy += s.seconds, sxx += x * x, sxy += x * s.seconds;
  }
  const double var = sxx - sx * sx / n;
  double f = 0.0, k = sy / std::max(sx, 1e-12);
  if (var > 1e-9 * sxx) {
    k = (sxy - sx * sy / n) / var;
    f = (sy - k * sx) / n;
    if (k <= 0.0) k = 0.0, f = sy / n;
    if (f < 0.0) f = 0.0, k = sxy / sxx;
  }
  return f + k * scale * scale;
}

double FrameBudget::next_scale() const {
  if (recent_.empty()) return last_scale_;
  for (double level : kLevels) {
    const double limit = level > last_scale_ * 1.0001 ? budget_ * kClimbMargin : budget_;
    if (predict(level) <= limit) return level;
  }
  return kLevels.back();
}

}  // namespace strata
