#version 450
#extension GL_GOOGLE_include_directive : require
// The vulkan projector's last pass: each list in visiting order. Its keys (project_cells.comp), sorted,
// say where each segment lies in the list as it was filled; the segments are gathered from there.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Filled { vec4 filled[]; };
layout(std430, binding = 1) readonly buffer Keys { vec4 keys[]; };
layout(std430, binding = 2) readonly buffer Offsets { uint offsets[]; };  // batch-local, list_count + 1
layout(std430, binding = 3) writeonly buffer Segments { vec4 segments[]; };

layout(push_constant) uniform Push {
  uint segment_count, list_count;
};

void main() {
  const uint k = invocation_index();
  if (k >= segment_count) return;
  // The list holding position k: the last one starting at or before it.
  uint lo = 0u, hi = list_count;
  while (hi - lo > 1u) {
    const uint mid = (lo + hi) / 2u;
    if (offsets[mid] <= k) lo = mid; else hi = mid;
  }
  segments[k] = filled[offsets[lo] + uint(keys[k].w)];
}
