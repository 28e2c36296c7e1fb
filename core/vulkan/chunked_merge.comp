#version 450
#extension GL_GOOGLE_include_directive : require
// One merge pass of chunked_bitonic, radix and bucketed: in every list longer than D, pairs of sorted runs
// of run_length become one run. Each element finds its place by binary search in the partner run: its
// index in its own run plus the partner elements that go before it (on ties, the left run's elements go
// first). The order is the whole visibility order, or, for radix's quantised keys (key_bits < 32), the
// depth key's top bits alone, which is how those runs were sorted: merging them under the whole order
// would place elements by a rank their run does not keep, losing some and doubling others.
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
};
layout(std430, binding = 2) readonly buffer Lists { LongList lists[]; };

layout(push_constant) uniform Push {
  uint total;
  uint list_count;
  uint run_length;
  uint from_scratch;  // 0: read segments, write scratch; 1: the other way
  uint key_bits;      // 32: the whole visibility order; fewer: radix's depth key, quantised
};

// The depth key radix sorts by (radix_sort.comp): grows as z_back falls, −0 as +0.
uint depth_key(float z) {
  uint f = floatBitsToUint(z);
  if (f == 0x80000000u) f = 0u;
  return ~(((f & 0x80000000u) != 0u) ? ~f : (f | 0x80000000u));
}

bool before(Segment a, Segment b) {
  if (key_bits >= 32u) return visibility_before(a, b);
  return (depth_key(a.z_back) >> (32u - key_bits)) < (depth_key(b.z_back) >> (32u - key_bits));
}

vec4 load(LongList l, uint k) { return from_scratch != 0u ? scratch[l.elem_base + k] : segments[l.first + k]; }

void main() {
  const uint e = invocation_index();
  if (e >= total) return;
  uint lo = 0, hi = list_count;
  while (hi - lo > 1) {
    const uint mid = (lo + hi) / 2;
    if (lists[mid].elem_base <= e) lo = mid; else hi = mid;
  }
  const LongList l = lists[lo];
  const uint k = e - l.elem_base;
  const uint run = k / run_length;
  const uint own_start = run * run_length;
  const uint partner_start = (run ^ 1u) * run_length;
  const uint pair_start = (run & ~1u) * run_length;
  const vec4 x = load(l, k);
  uint rank = 0;
  if (partner_start < l.count) {
    const Segment sx = unpack_segment(x);
    const bool left = (run & 1u) == 0u;
    // Partner elements before x: strictly (x is from the left run) or also equal ones (x from the right).
    uint a = partner_start, b = min(partner_start + run_length, l.count);
    while (a < b) {
      const uint m = (a + b) / 2;
      const Segment sm = unpack_segment(load(l, m));
      const bool goes_first = left ? before(sm, sx) : !before(sx, sm);
      if (goes_first) a = m + 1; else b = m;
    }
    rank = a - partner_start;
  }
  const uint out_k = pair_start + (k - own_start) + rank;
  if (from_scratch != 0u) segments[l.first + out_k] = x;
  else scratch[l.elem_base + out_k] = x;
}
