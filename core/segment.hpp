#pragma once
#include <cstdint>

namespace strata {

// One ray segment through one cell, as the paper's 4-tuple {z_back, l, s_front, s_back}: depth of the
// exit point and length inside the cell in world units, and the raw scalar at entry and exit.
struct Segment {
  float z_back;
  float length;
  float s_front;
  float s_back;
};
static_assert(sizeof(Segment) == 16, "Segment is 16 bytes on host and device alike");

// DESIGN.md's visibility order: back to front, i.e. decreasing z_back, ties broken by decreasing
// length, then increasing s_front, then increasing s_back. A total order on segment values, so every
// exact sorter yields the same list.
inline bool visibility_before(const Segment& a, const Segment& b) {
  if (a.z_back != b.z_back) return a.z_back > b.z_back;
  if (a.length != b.length) return a.length > b.length;
  if (a.s_front != b.s_front) return a.s_front < b.s_front;
  return a.s_back < b.s_back;
}

}  // namespace strata
