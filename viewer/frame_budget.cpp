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
    // A cost that falls with the pixels is noise over a narrow range of levels: it would predict every
    // level, full size too, at the mean. Take the cautious model instead.
    if (k <= 0.0) k = sy / std::max(sx, 1e-12), f = 0.0;
    if (f < 0.0) f = 0.0, k = sxy / sxx;
  }
  return f + k * scale * scale;
}

double FrameBudget::next_scale() const {
  if (recent_.empty()) return last_scale_;
  // At most one level above the last frame's: the fit is measured on the few levels recent frames used and
  // is not trusted far beyond them.
  std::size_t top = 0;
  while (top + 1 < kLevels.size() && kLevels[top] > last_scale_ * 1.0001) ++top;
  if (top > 0) --top;
  for (std::size_t i = top; i < kLevels.size(); ++i) {
    const double limit = kLevels[i] > last_scale_ * 1.0001 ? budget_ * kClimbMargin : budget_;
    if (predict(kLevels[i]) <= limit) return kLevels[i];
  }
  return kLevels.back();
}

}  // namespace strata
