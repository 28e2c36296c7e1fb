// The layout of a bitonic sorting buffer, shared by its fill and compact passes: a run of entries, each
// `width` consecutive lists padded to 2^log_size elements, optionally a window of a longer list.
#ifndef STRATA_BITONIC_ROWS_GLSL
#define STRATA_BITONIC_ROWS_GLSL

struct SortRow {
  uint base;          // first element in the sorting buffer
  uint log_size;
  uint list_begin;    // batch-local index of the first list
  uint width;         // lists in the entry
  uint chunk_offset;  // the window [chunk_offset, chunk_offset + 2^log_size) of each list
};

layout(std430, binding = 2) readonly buffer Rows { SortRow rows[]; };

// The entry holding element e: entries are stored by increasing base.
uint row_of(uint e, uint row_count) {
  uint lo = 0, hi = row_count;
  while (hi - lo > 1) {
    const uint mid = (lo + hi) / 2;
    if (rows[mid].base <= e) lo = mid; else hi = mid;
  }
  return lo;
}

#endif
