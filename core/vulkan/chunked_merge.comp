#version 450
#extension GL_GOOGLE_include_directive : require
// One merge pass of chunked_bitonic, radix and bucketed: in every list longer than D, pairs of sorted runs
// of run_length become one run, as a merge path does it (ModernGPU's): each invocation writes `span`
// consecutive outputs of one pair, finding where they start by one binary search along the pair's
// diagonal, then merging sequentially, one compare an output, where a search per element cost log2 of the
// run for every segment. span divides the first run length (the host picks it), so a span never crosses a
// pair. On ties the left run's elements go first. The order is the whole visibility order, or, for radix's
// quantised keys (key_bits < 32), the depth key's top bits alone, which is how those runs were sorted:
// merging them under the whole order would place elements by a rank their run does not keep, losing some
// and doubling others.
// The lists ping-pong between the batch's segment buffer (indexed by list offset) and a scratch
// buffer holding only the long lists (indexed from elem_base).
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) buffer Scratch { vec4 scratch[]; };

struct LongList {
  uint elem_base;  // first element in the scratch buffer
  uint first;      // first element in the segment buffer
  uint count;
  uint span_base;  // its first span among all lists' (each list has ceil(count / span))
};
layout(std430, binding = 2) readonly buffer Lists { LongList lists[]; };

layout(push_constant) uniform Push {
  uint spans;  // invocations: every list's spans
  uint list_count;
  uint run_length;
  uint from_scratch;  // 0: read segments, write scratch; 1: the other way
  uint key_bits;      // 32: the whole visibility order; fewer: radix's depth key, quantised
  uint span;
};

// The depth key radix sorts by (radix_sort.comp): grows as z_back falls.
uint depth_key(float z) { return ~order_key(z); }

bool before(Segment a, Segment b) {
  if (key_bits >= 32u) return visibility_before(a, b);
  return (depth_key(a.z_back) >> (32u - key_bits)) < (depth_key(b.z_back) >> (32u - key_bits));
}

vec4 load(LongList l, uint k) { return from_scratch != 0u ? scratch[l.elem_base + k] : segments[l.first + k]; }
void store(LongList l, uint k, vec4 x) {
  if (from_scratch != 0u) segments[l.first + k] = x;
  else scratch[l.elem_base + k] = x;
}

void main() {
  const uint e = invocation_index();
  if (e >= spans) return;
  uint lo = 0, hi = list_count;
  while (hi - lo > 1) {
    const uint mid = (lo + hi) / 2;
    if (lists[mid].span_base <= e) lo = mid; else hi = mid;
  }
  const LongList l = lists[lo];
  const uint k0 = (e - l.span_base) * span;
  const uint k1 = min(k0 + span, l.count);
  // The pair of runs A = [a0, a0 + na), B = [b0, b0 + nb) that outputs [k0, k1) come from, and the
  // outputs' diagonal d within it.
  const uint a0 = k0 / (2u * run_length) * (2u * run_length);
  const uint na = min(run_length, l.count - a0);
  const uint b0 = a0 + na;
  const uint nb = l.count > b0 ? min(run_length, l.count - b0) : 0u;
  const uint d = k0 - a0;
  // How many of the first d outputs come from A: the least i at which A[i] no longer goes first.
  uint i = d > nb ? d - nb : 0u, i_hi = min(d, na);
  while (i < i_hi) {
    const uint m = (i + i_hi) / 2;
    if (!before(unpack_segment(load(l, b0 + d - 1u - m)), unpack_segment(load(l, a0 + m)))) i = m + 1u;
    else i_hi = m;
  }
  uint j = d - i;
  vec4 x = i < na ? load(l, a0 + i) : vec4(0.0);
  vec4 y = j < nb ? load(l, b0 + j) : vec4(0.0);
  for (uint k = k0; k < k1; ++k) {
    const bool take_a = j >= nb || (i < na && !before(unpack_segment(y), unpack_segment(x)));
    if (take_a) {
      store(l, k, x);
      if (++i < na) x = load(l, a0 + i);
    } else {
      store(l, k, y);
      if (++j < nb) y = load(l, b0 + j);
    }
  }
}
