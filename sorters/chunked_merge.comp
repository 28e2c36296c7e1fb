#version 450
#extension GL_GOOGLE_include_directive : require
// One merge pass of chunked_bitonic: in every list longer than D, pairs of sorted runs of run_length
// become one run. Each element finds its place by binary search in the partner run: its index in its
// own run plus the partner elements that go before it (on ties, the left run's elements go first).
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
};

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
      const bool before = left ? visibility_before(sm, sx) : !visibility_before(sx, sm);
      if (before) a = m + 1; else b = m;
    }
    rank = a - partner_start;
  }
  const uint out_k = pair_start + (k - own_start) + rank;
  if (from_scratch != 0u) segments[l.first + out_k] = x;
  else scratch[l.elem_base + out_k] = x;
}
