#version 450
#extension GL_GOOGLE_include_directive : require
// The memory-bound limit of a device (copy_bandwidth.hpp): every element read once and written once, as
// a sorter or compositor that touched each segment once would, and nothing else.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Src { vec4 src[]; };
layout(std430, binding = 1) writeonly buffer Dst { vec4 dst[]; };

layout(push_constant) uniform Push {
  uint count;
};

void main() {
  const uint i = invocation_index();
  if (i < count) dst[i] = src[i];
}
