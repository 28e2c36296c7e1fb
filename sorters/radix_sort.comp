#version 450
#extension GL_GOOGLE_include_directive : require
// LSD radix sort of each list on its depth key, one invocation per list: key_bits/4 stable counting-sort
// passes of 4-bit digits between the segment buffer and a scratch buffer of the same layout. With the
// full 32-bit key, runs of equal depth are then put in order by the rest of the visibility order, which
// makes the result exact; with fewer bits, close depths share a key and keep their incoming order.
#include "segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) buffer Scratch { vec4 scratch[]; };
layout(std430, binding = 2) readonly buffer Offsets { uint offsets[]; };

layout(push_constant) uniform Push {
  uint list_count;
  uint key_bits;  // a multiple of 4 in 4..32
};

// Ascending key = decreasing depth: IEEE bits made monotonic, then complemented.
uint depth_key(float z) {
  const uint f = floatBitsToUint(z);
  return ~(((f & 0x80000000u) != 0u) ? ~f : (f | 0x80000000u));
}

uint digit(vec4 v, uint shift) { return (depth_key(v.x) >> shift) & 15u; }

void main() {
  const uint list = invocation_index();
  if (list >= list_count) return;
  const uint first = offsets[list];
  const uint n = offsets[list + 1] - first;
  if (n < 2u) return;
  const uint passes = key_bits / 4u;
  for (uint p = 0; p < passes; ++p) {
    const uint shift = 32u - key_bits + 4u * p;
    const bool from_segments = (p & 1u) == 0u;
    uint pos[16];
    for (uint d = 0; d < 16u; ++d) pos[d] = 0u;
    for (uint k = 0; k < n; ++k) ++pos[digit(from_segments ? segments[first + k] : scratch[first + k], shift)];
    uint sum = 0;
    for (uint d = 0; d < 16u; ++d) {
      const uint c = pos[d];
      pos[d] = sum;
      sum += c;
    }
    for (uint k = 0; k < n; ++k) {
      const vec4 v = from_segments ? segments[first + k] : scratch[first + k];
      const uint d = digit(v, shift);
      if (from_segments) scratch[first + pos[d]] = v; else segments[first + pos[d]] = v;
      ++pos[d];
    }
  }
  if ((passes & 1u) != 0u)
    for (uint k = 0; k < n; ++k) segments[first + k] = scratch[first + k];
  if (key_bits == 32u) {
    // Equal keys mean equal depths: insertion sort by the full order within each such run.
    for (uint k = 1; k < n; ++k) {
      const vec4 v = segments[first + k];
      const Segment sv = unpack_segment(v);
      uint j = k;
      while (j > 0u) {
        const vec4 u = segments[first + j - 1u];
        if (u.x != v.x || !visibility_before(sv, unpack_segment(u))) break;
        segments[first + j] = u;
        --j;
      }
      segments[first + j] = v;
    }
  }
}
