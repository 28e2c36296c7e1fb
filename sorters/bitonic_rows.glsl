// The per-scanline layout of the bitonic sorting buffer, shared by its fill and compact passes.
#ifndef STRATA_BITONIC_ROWS_GLSL
#define STRATA_BITONIC_ROWS_GLSL

// One tile scanline in the sorting buffer: `width` lists of 2^log_size elements from element `base`.
struct SortRow {
  uint base;
  uint log_size;
  uint list_begin;  // batch-local index of the row's first list
  uint width;
};

layout(std430, binding = 2) readonly buffer Rows { SortRow rows[]; };

// The row holding element e: rows are stored by increasing base.
uint row_of(uint e, uint row_count) {
  uint lo = 0, hi = row_count;
  while (hi - lo > 1) {
    const uint mid = (lo + hi) / 2;
    if (rows[mid].base <= e) lo = mid; else hi = mid;
  }
  return lo;
}

#endif
