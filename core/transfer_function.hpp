#pragma once
#include <array>
#include <optional>
#include <vector>

namespace strata {

struct ControlPoint {
  double s;    // normalised scalar: 0 at range[0], 1 at range[1]
  double r, g, b;
  double tau;  // extinction per unit world length
};

struct TransferSample {
  double r, g, b, tau;
};

// DESIGN.md's piecewise-linear transfer function: colour is emission per unit extinction; outside the
// first and last control point the end values hold.
class TransferFunction {
 public:
  // Throws Error unless points are non-empty, sorted by s, with colour in [0, 1] and finite tau >= 0.
  TransferFunction(std::vector<ControlPoint> points, double range_min, double range_max);

  const std::vector<ControlPoint>& points() const { return points_; }
  double range_min() const { return range_min_; }
  double range_max() const { return range_max_; }

  // Raw scalar → normalised s. A degenerate range (constant field) maps every value to 0.
  double normalise(double raw) const {
    return range_max_ == range_min_ ? 0.0 : (raw - range_min_) / (range_max_ - range_min_);
  }
  // Normalised s → colour and extinction.
  TransferSample at(double s) const;

  // The linear piece of the function that holds `inside`, evaluated at `s`: integrators split a ray at
  // control points and need each piece's end values even where the function jumps there.
  TransferSample piece_at(double inside, double s) const;

  // The DESIGN.md example: dark blue, transparent at 0, through green to opaque red.
  static std::vector<ControlPoint> default_points();

 private:
  std::vector<ControlPoint> points_;
  double range_min_, range_max_;
};

}  // namespace strata
