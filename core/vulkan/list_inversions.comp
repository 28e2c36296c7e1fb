#version 450
#extension GL_GOOGLE_include_directive : require
// ListInversions (list_inversions.hpp): one invocation a segment, which counts itself where it sorts
// before the segment ahead of it in its list.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };  // batch-local, list_count + 1
layout(std430, binding = 2) buffer Counters { uint counters[1024]; };

layout(push_constant) uniform Push {
  uint segment_count, list_count;
};

void main() {
  const uint k = invocation_index();
  if (k >= segment_count) return;
  uint lo = 0u, hi = list_count;
  while (hi - lo > 1u) {
    const uint mid = (lo + hi) / 2u;
    if (offsets[mid] <= k) lo = mid; else hi = mid;
  }
  if (k > offsets[lo] && visibility_before(unpack_segment(segments[k]), unpack_segment(segments[k - 1u])))
    atomicAdd(counters[(gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) % 1024u], 1u);
}
