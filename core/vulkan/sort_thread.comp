#version 450
#extension GL_GOOGLE_include_directive : require
// The thread class of the segmented sort (segmented_sort.hpp): one invocation sorts one list by insertion, in
// place, as long as it shifts at most `shift_budget` segments in all; a list that would take more (far
// from ordered) is appended to `failed_runs` and left a permutation, for its length's class to sort. No padding
// and no passes: for short lists, and for long ones that come nearly ordered (a deep list seen end-on),
// nothing does less work.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Runs { uvec2 runs[]; };  // first segment, count
layout(std430, binding = 2) writeonly buffer Failed { uvec2 failed_runs[]; };
// The class tables' claims (sort_classes.comp) and, last, the hand-backs so far (zeroed before the dispatch).
layout(std430, binding = 3) buffer Filled { uint filled[4]; };

layout(push_constant) uniform Push {
  uint run_count;
  uint loop_budget;   // loop steps one invocation may take (lavapipe's limit), or 0xffffffff
  uint shift_factor;  // without a loop limit: shifts allowed per segment
};

void main() {
  const uint r = invocation_index();
  if (r >= run_count) return;
  const uint first = runs[r].x, n = runs[r].y;
  // The outer loop and each inner loop's exit cost a step a segment besides the shifts.
  uint budget = loop_budget == 0xffffffffu ? shift_factor * n : (loop_budget > 2u * n + 8u ? loop_budget - 2u * n - 8u : 0u);
  uint result = 0u;
  for (uint k = 1; k < n; ++k) {
    const vec4 v = segments[first + k];
    const Segment sv = unpack_segment(v);
    uint j = k;
    while (j > 0u) {
      const vec4 u = segments[first + j - 1u];
      if (!visibility_before(sv, unpack_segment(u))) break;
      if (budget == 0u) break;
      --budget;
      segments[first + j] = u;
      --j;
    }
    segments[first + j] = v;
    if (budget == 0u && j > 0u && visibility_before(sv, unpack_segment(segments[first + j - 1u]))) {
      result = 1u;
      break;
    }
  }
  if (result != 0u) failed_runs[atomicAdd(filled[3], 1u)] = uvec2(first, n);
}
