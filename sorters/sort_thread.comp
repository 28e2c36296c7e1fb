#version 450
#extension GL_GOOGLE_include_directive : require
// The thread class of the segmented sort (class_sort.hpp): one invocation sorts one short list by
// insertion, in place. No padding and no passes: for short, nearly ordered lists nothing does less work.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Runs { uvec2 runs[]; };  // first segment, count

layout(push_constant) uniform Push {
  uint run_count;
};

void main() {
  const uint r = invocation_index();
  if (r >= run_count) return;
  const uint first = runs[r].x, n = runs[r].y;
  for (uint k = 1; k < n; ++k) {
    const vec4 v = segments[first + k];
    const Segment sv = unpack_segment(v);
    uint j = k;
    while (j > 0u) {
      const vec4 u = segments[first + j - 1u];
      if (!visibility_before(sv, unpack_segment(u))) break;
      segments[first + j] = u;
      --j;
    }
    segments[first + j] = v;
  }
}
