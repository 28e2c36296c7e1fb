#version 450
#extension GL_GOOGLE_include_directive : require
// The workgroup class of the segmented sort (segmented_sort.hpp): one workgroup sorts one run of at most
// kCapacity segments in shared memory, a bitonic network padded to the run's power of two, a barrier
// between steps. 16 KiB of shared memory, the least every Vulkan device has. Runs are whole lists, or
// chunks of a longer list that RunMerger merges afterwards (the global class).
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Runs { uvec2 runs[]; };  // first segment, count

layout(push_constant) uniform Push {
  uint run_count;
};

const uint kCapacity = 1024u;
shared vec4 keys[kCapacity];

void main() {
  const uint r = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
  if (r >= run_count) return;  // uniform across the workgroup
  const uint first = runs[r].x, n = runs[r].y;
  uint size = 2u;
  while (size < n) size <<= 1u;
  const uint t = gl_LocalInvocationID.x;
  for (uint i = t; i < size; i += STRATA_LOCAL_SIZE) keys[i] = i < n ? segments[first + i] : pack_segment(null_segment());
  barrier();
  for (uint k = 2u; k <= size; k <<= 1u) {
    for (uint j = k >> 1u; j > 0u; j >>= 1u) {
      for (uint p = t; p < size / 2u; p += STRATA_LOCAL_SIZE) {
        const uint i = (p / j) * 2u * j + p % j, q = i + j;
        const bool ascending = (i & k) == 0u;
        const vec4 a = keys[i], b = keys[q];
        if (visibility_before(unpack_segment(b), unpack_segment(a)) == ascending) {
          keys[i] = b;
          keys[q] = a;
        }
      }
      barrier();
    }
  }
  for (uint i = t; i < n; i += STRATA_LOCAL_SIZE) segments[first + i] = keys[i];
}
