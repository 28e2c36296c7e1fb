#pragma once
#include <array>
#include <cstddef>
#include <deque>

namespace strata {

// The resolution scale of moving frames, chosen so that the time from one displayed frame to the next
// stays within a budget. A frame costs a fixed part (every cell is projected, however small the image) and
// a part in proportion to its pixels: t = f + k s², fitted to the recent frames. Scales come from a fixed
// ladder (a quarter octave of pixels a step) so that the worker's pipelines, kept per size, are reused.
class FrameBudget {
 public:
  static constexpr std::array<double, 13> kLevels = {1.0,    0.8409, 0.7071, 0.5946, 0.5,   0.4204, 0.3536,
                                                     0.2973, 0.25,   0.2102, 0.1768, 0.1487, 0.125};

  explicit FrameBudget(double seconds) : budget_(seconds) {}
  void set_budget(double seconds) { budget_ = seconds; }
  double budget() const { return budget_; }

  // A frame at `scale` (a ladder level) that cost `seconds`.
  void record(double scale, double seconds);
  // Forget what was measured: a new scene, method set or window size makes it stale.
  void reset();
  // The largest level predicted within the budget, at most one above the last frame's (the smallest when none is).
  double next_scale() const;
  // The predicted cost of a scale; 0 before anything was measured.
  double predict(double scale) const;

 private:
  struct Sample {
    double scale, seconds;
  };
  double budget_;
  std::deque<Sample> recent_;
  double last_scale_ = 0.3536;  // before any measurement
};

}  // namespace strata
