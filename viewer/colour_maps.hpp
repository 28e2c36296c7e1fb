#pragma once
#include <string>
#include <vector>

#include "core/transfer_function.hpp"

namespace strata {

// A colour map a ParaView user knows, as a polyline in normalised s within `error` of ParaView's own
// (viewer/presets.py derives them).
struct ColourMapPreset {
  struct Knot {
    double s, r, g, b;
  };
  const char* name;
  double error;
  std::vector<Knot> knots;
  // The polyline's colour at s in [0, 1].
  Knot at(double s) const;
};
const std::vector<ColourMapPreset>& colour_map_presets();

// `points` with its colours taken from `preset`, in at most `max_points` control points: every s where
// `points` has one is kept, with its tau (so the opacity is unchanged), and further points are placed
// where the colour bends most. Every control point costs exact compositing time, hence the cap.
struct ResampledColours {
  std::vector<ControlPoint> points;
  double error = 0.0;  // largest difference of any channel from the preset, over s in [0, 1]
};
ResampledColours apply_colour_map(const ColourMapPreset& preset, const std::vector<ControlPoint>& points, std::size_t max_points = 16);

}  // namespace strata
