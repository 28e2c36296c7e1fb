#version 450
#extension GL_GOOGLE_include_directive : require
// Insertion sort of each short list in one invocation, in place: for lists of a few tens of segments it
// beats any network (no padding, no passes) and stays far inside lavapipe's loop budget.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };

layout(push_constant) uniform Push {
  uint list_count;
  uint longest;  // lists longer than this are left to other methods
};

void main() {
  const uint list = invocation_index();
  if (list >= list_count) return;
  const uint first = offsets[list];
  const uint n = offsets[list + 1] - first;
  if (n < 2u || n > longest) return;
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
