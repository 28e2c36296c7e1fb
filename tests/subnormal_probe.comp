#version 450
#extension GL_GOOGLE_include_directive : require
// tests/test_device_floats.cpp: whether this device flushes subnormal floats in a comparison and in a
// product, the two places Vulkan lets it. The values come from a buffer, so no compiler can fold them.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
// v: the least subnormal (bits 1), 0 and 1; result: [0] 1 where the subnormal compares above zero,
// [1] the product subnormal · 1's bits (1 kept, 0 flushed).
layout(std430, binding = 0) buffer Probe { float v[4]; uint result[4]; };

void main() {
  if (invocation_index() != 0u) return;
  result[0] = v[0] > v[1] ? 1u : 0u;
  result[1] = floatBitsToUint(v[0] * v[2]);
}
