#pragma once
#include <span>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "core/segment.hpp"
#include "core/transfer_function.hpp"

namespace strata {

// One segment's share of DESIGN.md's emission–absorption integral: its premultiplied colour (emitted
// light reaching the segment's entry) and its optical depth ∫τ, so alpha = 1 − e^(−depth).
struct SegmentLight {
  glm::dvec3 colour{0.0};
  double optical_depth = 0.0;
};

// Exact to ~1e-12 in double precision: the scalar is linear along the segment and the transfer function
// piecewise linear, so the segment is split at control points and each piece integrated in closed form
// up to one smooth 1-D integral ∫e^(−T(t))dt (T quadratic), taken by Gauss–Legendre quadrature on
// sub-intervals over which T grows by at most 1.
SegmentLight integrate_segment(const TransferFunction& tf, const Segment& segment);

// A whole list, already in visibility order (back to front): premultiplied RGBA.
glm::dvec4 composite_list(const TransferFunction& tf, std::span<const Segment> back_to_front);

}  // namespace strata
