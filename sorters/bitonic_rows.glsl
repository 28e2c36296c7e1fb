// The layout of a bitonic sorting buffer, shared by its fill and compact passes: a run of entries, each
// `width` consecutive lists padded to 2^log_size elements, optionally a window of a longer list; or, with
// `one_list`, `width` consecutive windows of 2^log_size of one list (chunked_bitonic's whole chunks).
#ifndef STRATA_BITONIC_ROWS_GLSL
#define STRATA_BITONIC_ROWS_GLSL

struct SortRow {
  uint base;          // first element in the sorting buffer
  uint log_size;
  uint list_begin;    // batch-local index of the first list
  uint width;         // lists in the entry
  uint chunk_offset;  // the window [chunk_offset, chunk_offset + 2^log_size) of each list (the first, with one_list)
  uint one_list;
};

// Where element `local` of row r (its place in the row) comes from: its list, and its place in the list.
uvec2 row_source(SortRow r, uint local) {
  const uint slot = local >> r.log_size, k = local & ((1u << r.log_size) - 1u);
  return r.one_list != 0u ? uvec2(r.list_begin, r.chunk_offset + (slot << r.log_size) + k)
                          : uvec2(r.list_begin + slot, r.chunk_offset + k);
}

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
