#version 450
#extension GL_GOOGLE_include_directive : require
// One pass of Kipfer's bitonic network over every active list at once: each output element is its
// input or its partner's, whichever the compare-exchange of (phase, step) puts there (ping-pong).
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer In { vec4 src[]; };
layout(std430, binding = 1) writeonly buffer Out { vec4 dst[]; };

layout(push_constant) uniform Push {
  uint active_end;   // lists of 2^(phase+1) elements or more lie before this element
  uint final_begin;  // from here on, lists are exactly 2^(phase+1) long: this is their last merge
  uint phase_shift;  // phase + 1
  uint partner_bit;  // 2^step
};

void main() {
  const uint e = invocation_index();
  if (e >= active_end) return;
  const uint p = e ^ partner_bit;
  // Blocks of 2^(phase+1) alternate direction so that pairs of them form bitonic sequences; in the
  // last phase every list is sorted the same way. Lists start at multiples of their size, so the
  // block's parity is bit phase+1 of the element index.
  const bool reversed = e < final_begin && ((e >> phase_shift) & 1u) != 0u;
  const vec4 a = src[e], b = src[p];
  const Segment sa = unpack_segment(a), sb = unpack_segment(b);
  const bool b_first = visibility_before(sb, sa);
  const bool take_first = (e < p) != reversed;
  // A tie (values that differ at most in the sign of a zero) keeps each element where it is: taking
  // the same one on both sides would copy it over the other.
  dst[e] = (b_first || visibility_before(sa, sb)) && take_first == b_first ? b : a;
}
