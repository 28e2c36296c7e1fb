#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
// The subgroup class of the segmented sort (segmented_sort.hpp), after HotSort: one subgroup sorts one list of
// at most gl_SubgroupSize × kPerLane segments in registers, a bitonic network over lanes (shuffles) and
// over each lane's slots. Element i of the network is slot i / width of lane i % width, so partners
// closer than the width are in other lanes and the others in the same lane. The width is read at run
// time, never assumed: with EMULATE_WIDTH the workgroup's invocations form subgroups of that width whose
// shuffles go through shared memory, so that tests run the network at widths the device does not have.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Runs { uvec2 runs[]; };  // first segment, count

layout(push_constant) uniform Push {
  uint run_count;
};

const uint kPerLane = 8u;

#ifdef EMULATE_WIDTH
shared vec4 exchange[STRATA_LOCAL_SIZE];
uint width() { return EMULATE_WIDTH; }
uint lane() { return gl_LocalInvocationID.x % EMULATE_WIDTH; }
uint subgroup_id() { return gl_LocalInvocationID.x / EMULATE_WIDTH; }
uint subgroups() { return STRATA_LOCAL_SIZE / EMULATE_WIDTH; }
vec4 shuffle_xor(vec4 v, uint mask) {
  exchange[gl_LocalInvocationID.x] = v;
  barrier();
  const vec4 other = exchange[subgroup_id() * EMULATE_WIDTH + (lane() ^ mask)];
  barrier();
  return other;
}
#else
uint width() { return gl_SubgroupSize; }
uint lane() { return gl_SubgroupInvocationID; }
uint subgroup_id() { return gl_SubgroupID; }
uint subgroups() { return gl_NumSubgroups; }
vec4 shuffle_xor(vec4 v, uint mask) { return subgroupShuffleXor(v, mask); }
#endif

// Whether b goes first, with padding (count = 0 past the list) after everything.
bool first_of(vec4 a, vec4 b) { return visibility_before(unpack_segment(b), unpack_segment(a)); }

void main() {
  const uint w = width(), size = w * kPerLane;
  // Every subgroup of a workgroup takes the same number of turns (so emulated shuffles' barriers are
  // reached by all); a turn past the last run sorts padding only.
  const uint stride = gl_NumWorkGroups.x * gl_NumWorkGroups.y * subgroups();
  const uint workgroup = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
  for (uint base = workgroup * subgroups(); base < run_count; base += stride) {
    const uint r = base + subgroup_id();
    const uint first = r < run_count ? runs[r].x : 0u, n = r < run_count ? runs[r].y : 0u;
    vec4 v[kPerLane];
    for (uint e = 0u; e < kPerLane; ++e) {
      const uint i = e * w + lane();
      v[e] = i < n ? segments[first + i] : pack_segment(null_segment());
    }
    for (uint k = 2u; k <= size; k <<= 1u) {
      for (uint j = k >> 1u; j > 0u; j >>= 1u) {
        if (j >= w) {
          // Partners in this lane's slots: e and e ^ (j / w).
          const uint d = j / w;
          for (uint e = 0u; e < kPerLane; ++e) {
            const uint f = e ^ d;
            if (f <= e) continue;
            const bool ascending = ((e * w + lane()) & k) == 0u;
            if (first_of(v[e], v[f]) == ascending) {
              const vec4 t = v[e];
              v[e] = v[f];
              v[f] = t;
            }
          }
        } else {
          for (uint e = 0u; e < kPerLane; ++e) {
            const uint i = e * w + lane();
            const vec4 other = shuffle_xor(v[e], j);
            const bool lower = (lane() & j) == 0u, ascending = (i & k) == 0u;
            // The lower of the pair keeps what goes first, the upper what goes last; equal values keep
            // their own, so the pair stays a permutation.
            const bool take_other = lower == ascending ? first_of(v[e], other) : first_of(other, v[e]);
            if (take_other) v[e] = other;
          }
        }
      }
    }
    for (uint e = 0u; e < kPerLane; ++e) {
      const uint i = e * w + lane();
      if (i < n) segments[first + i] = v[e];
    }
  }
}
