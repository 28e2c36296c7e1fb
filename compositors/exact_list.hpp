#pragma once
// The exact light of one list in visibility order (the CPU compositor's `method = "exact"`), a vector
// register of segments at a time (8 with AVX-512): most segments lie within one linear piece of the
// transfer function, and for those the closed form of piecewise_light.hpp is a handful of vector
// operations and one exp. Segments that cross a control point, or thick pieces whose colour changes
// (where Ψ needs quadrature), are integrated one by one by piecewise_segment. Each segment's value
// depends on that segment alone (not on its lane, nor on the instruction set) and the list is summed in
// order, so images stay bit-identical across thread counts, tile layouts and rank splits.
#include <span>
#include <vector>

#include <glm/vec4.hpp>

#include "compositors/piecewise_light.hpp"
#include "core/segment.hpp"
#include "core/transfer_function.hpp"

namespace strata {

// The transfer function as the kernel reads it: for each region between control points (and the two
// constant ends) its start, value there and slope, so a value is one multiply-add and no division.
struct ExactTable {
  struct Region {
    double s;
    double value[4];  // r, g, b, tau at s
    double slope[4];  // per unit normalised s
  };
  FlatPoints points;
  std::vector<Region> regions;  // points.size() + 1: below the first point, between points, above the last
  double range_min, range_scale;

  ExactTable(const TransferFunction& tf, double range_min, double range_scale);
};

// Which instructions carry the lanes (8, 4 or 2 doubles): all give the same bits
// (tests/test_exact_list.cpp); the widest this CPU runs is the fastest.
enum class LaneSet { portable, avx2, avx512 };
LaneSet best_lane_set();

glm::vec4 composite_exact(const ExactTable& table, std::span<const Segment> sorted, LaneSet lanes = best_lane_set());

}  // namespace strata
