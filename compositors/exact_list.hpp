#pragma once
// The exact light of one list in visibility order (the CPU compositor's `method = "exact"`), a vector
// register of segments at a time (8 with AVX-512). A segment that lies within one linear piece of the
// transfer function is one closed form of piecewise_light.hpp in a lane: a handful of vector operations
// and one exp, plus, where the piece is thick and its colour changes, Ψ by the same Gauss–Legendre rule
// as psi_gl, in lanes too. A segment that crosses control points is cut there into pieces, and the pieces
// of a run of segments go through the lanes together, by the same closed form. Each segment's value
// depends on that segment alone (not on its lane, its neighbours, nor the instruction set) and the list is
// summed in order, so images stay bit-identical across instruction sets, thread counts, tile layouts and
// rank splits.
#include <span>
#include <vector>

#include <glm/vec4.hpp>

#include "compositors/piecewise_light.hpp"
#include "core/segment.hpp"
#include "core/transfer_function.hpp"

namespace strata {

// The transfer function as the kernel reads it: for each region between control points (and the two
// constant ends) its start, value there and slope, so a value is one multiply-add and no division.
// Region k holds the scalars with k control points at or below them.
struct ExactTable {
  // Columns of the region table: start, then r, g, b, tau at the start, then their slopes per unit
  // normalised s. Each column is padded to at least 16 entries, so that 16 regions fit two AVX-512
  // registers and a lane's region is one permute.
  enum Column { start = 0, value = 1, slope = 5, columns = 9 };
  FlatPoints points;
  std::size_t regions;  // points.size() + 1: below the first point, between points, above the last
  std::size_t stride;   // entries per column
  std::vector<double> table;
  double range_min, range_scale;

  ExactTable(const TransferFunction& tf, double range_min, double range_scale);
  const double* column(int c) const { return table.data() + static_cast<std::size_t>(c) * stride; }
};

// Which instructions carry the lanes (8, 4 or 2 doubles): all give the same bits
// (tests/test_exact_list.cpp); the widest this CPU runs is the fastest.
enum class LaneSet { portable, avx2, avx512 };
LaneSet best_lane_set();

glm::vec4 composite_exact(const ExactTable& table, std::span<const Segment> sorted, LaneSet lanes = best_lane_set());
// The same before its rounding to float, where the tests compare instruction sets: a difference in the
// last bits of a double would mostly vanish in the rounded value, and show in an image only now and then.
glm::dvec4 composite_exact_unrounded(const ExactTable& table, std::span<const Segment> sorted, LaneSet lanes);

}  // namespace strata
