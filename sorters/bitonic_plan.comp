#version 450
#extension GL_GOOGLE_include_directive : require
// chunked_bitonic's row table (bitonic_rows.glsl's SortRow), built on the device from a batch's offsets,
// so that a frame whose lists stay there sends no table up. Each list of [list_lo, list_hi) with two or
// more segments is cut into windows of 2^log_chunk: its windows that pad to a whole chunk (the full ones,
// and a last one longer than half a chunk) are one row of the chunk's class, and a shorter last window of
// two or more segments a row of the class of its power of two (a last window of one segment is sorted as
// it is). Rows are laid out by decreasing class, in list order within a class, each class's elements after
// the larger classes', as BitonicNetwork lays out the rows it builds on the host. As list_plan.comp:
//   count: one invocation a block of kBlock lists counts its rows of every class and its whole-chunk windows;
//   scan:  one workgroup turns the counts into exclusive prefixes over the blocks, writes the totals and
//          each class's first row and first element;
//   write: one invocation a block writes its rows at those places.
// The host, which has the counts, works out the same totals to size the table and compares them with what
// this found; no write lands past the rows it sized.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };  // the batch's, batch-local
// log_chunk + 1 fields a block: field L - 1 its rows of class L (1..log_chunk), field log_chunk its
// whole-chunk windows; after the scan, the exclusive prefix of each over the blocks before it.
layout(std430, binding = 1) buffer Blocks { uint blocks[]; };
// The fields' totals, then for each class L (0..log_chunk) its first row, then its first element.
layout(std430, binding = 2) buffer Totals { uint totals[]; };
// SortRow's six words: base, log_size, list_begin, width, chunk_offset, one_list.
layout(std430, binding = 3) writeonly buffer Rows { uint rows[]; };

layout(push_constant) uniform Push {
  uint list_lo, list_hi;  // batch-local
  uint block_count, mode;
  uint log_chunk;
  uint row_capacity;  // rows the host made room for
};

const uint kBlock = 256u, kRowWords = 6u, kMaxFields = 25u;  // chunk ≤ 2^24
const uint kCount = 0u, kScan = 1u, kWrite = 2u;

shared uint partial[STRATA_LOCAL_SIZE];

uint fields() { return log_chunk + 1u; }
uint first_row(uint c) { return totals[fields() + c]; }
uint first_element(uint c) { return totals[2u * fields() + c]; }

void put(uint at, uint base, uint log_size, uint list, uint width, uint chunk_offset) {
  if (at >= row_capacity) return;
  rows[at * kRowWords + 0u] = base;
  rows[at * kRowWords + 1u] = log_size;
  rows[at * kRowWords + 2u] = list;
  rows[at * kRowWords + 3u] = width;
  rows[at * kRowWords + 4u] = chunk_offset;
  rows[at * kRowWords + 5u] = 1u;
}

void walk(uint b, bool write) {
  const uint begin = list_lo + b * kBlock, end = min(begin + kBlock, list_hi);
  const uint f = fields(), c = log_chunk;
  uint seen[kMaxFields];
  for (uint k = 0u; k < f; ++k) seen[k] = write ? blocks[b * f + k] : 0u;
  for (uint i = begin; i < end; ++i) {
    const uint n = offsets[i + 1u] - offsets[i];
    if (n < 2u) continue;
    uint whole = n >> c, last = 0u;
    const uint r = n & ((1u << c) - 1u);
    if (r >= 2u) {
      const uint cls = uint(findMSB(r - 1u)) + 1u;
      if (cls == c) ++whole; else last = cls;
    }
    if (whole > 0u) {
      if (write) put(first_row(c) + seen[c - 1u], first_element(c) + (seen[c] << c), c, i, whole, 0u);
      seen[c - 1u] += 1u;
      seen[c] += whole;
    }
    if (last > 0u) {
      if (write) put(first_row(last) + seen[last - 1u], first_element(last) + (seen[last - 1u] << last), last, i, 1u, (n >> c) << c);
      seen[last - 1u] += 1u;
    }
  }
  if (!write)
    for (uint k = 0u; k < f; ++k) blocks[b * f + k] = seen[k];
}

// One workgroup, a field at a time: each invocation sums a run of blocks, invocation 0 scans the sums,
// each writes its blocks' prefixes; then invocation 0 lays out the classes.
void scan() {
  const uint t = gl_LocalInvocationID.x, f = fields();
  const uint per = (block_count + STRATA_LOCAL_SIZE - 1u) / STRATA_LOCAL_SIZE;
  const uint first = min(t * per, block_count), last = min(first + per, block_count);
  for (uint k = 0u; k < f; ++k) {
    uint sum = 0u;
    for (uint b = first; b < last; ++b) sum += blocks[b * f + k];
    partial[t] = sum;
    barrier();
    if (t == 0u) {
      uint run = 0u;
      for (uint j = 0u; j < STRATA_LOCAL_SIZE; ++j) {
        const uint s = partial[j];
        partial[j] = run;
        run += s;
      }
      totals[k] = run;
    }
    barrier();
    uint run = partial[t];
    for (uint b = first; b < last; ++b) {
      const uint s = blocks[b * f + k];
      blocks[b * f + k] = run;
      run += s;
    }
    barrier();
  }
  if (t == 0u) {
    uint row = 0u, element = 0u;
    totals[f] = 0u;
    totals[2u * f] = 0u;
    for (uint cls = log_chunk; cls >= 1u; --cls) {
      totals[f + cls] = row;
      totals[2u * f + cls] = element;
      row += totals[cls - 1u];
      element += (cls == log_chunk ? totals[log_chunk] : totals[cls - 1u]) << cls;
    }
  }
}

void main() {
  if (mode == kScan) {
    if (gl_WorkGroupID.x == 0u && gl_WorkGroupID.y == 0u) scan();
    return;
  }
  const uint b = invocation_index();
  if (b < block_count) walk(b, mode == kWrite);
}
