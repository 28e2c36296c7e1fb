#version 450
#extension GL_GOOGLE_include_directive : require
// LSD radix sort of one run of at most `chunk` segments per invocation, 4-bit digits, between the segment
// buffer and a scratch buffer of the same layout. The run is a whole list (mode 0: invocation = list) or
// a chunk of a longer list (mode 1: invocation = entry of the chunk table); chunks are merged afterwards.
// Depth first: key_bits/4 passes on the depth key. With all 32 bits, a run in which two depths tie is
// then re-sorted by the whole visibility order (s_back, s_front, length, depth: 32 stable passes),
// which makes the result exact; with fewer bits, close depths share a key and keep their incoming order.
// Runs are bounded so that one invocation stays within lavapipe's loop budget.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) buffer Scratch { vec4 scratch[]; };
layout(std430, binding = 2) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 3) readonly buffer Chunks { uvec2 chunks[]; };  // first, count

layout(push_constant) uniform Push {
  uint count;     // lists (mode 0) or chunks (mode 1)
  uint key_bits;  // depth-key bits, a multiple of 4 in 4..32
  uint chunk;     // longest run one invocation sorts
  uint mode;
};

// IEEE bits made monotonic: ascending key = ascending value, with −0 as +0 (they compare equal, and the
// visibility order breaks their tie by the other fields, not by the sign).
uint ascending(float x) {
  uint f = floatBitsToUint(x);
  if (f == 0x80000000u) f = 0u;
  return ((f & 0x80000000u) != 0u) ? ~f : (f | 0x80000000u);
}

// field 0: depth (descending), 1: length (descending), 2: s_front, 3: s_back (ascending).
uint key_of(vec4 v, uint field) {
  if (field == 0u) return ~ascending(v.x);
  if (field == 1u) return ~ascending(v.y);
  return ascending(field == 2u ? v.z : v.w);
}

// One stable counting-sort pass on bits [shift, shift + 4) of `field`; returns the buffer now holding it.
bool pass(uint first, uint n, uint field, uint shift, bool in_segments) {
  uint pos[16];
  for (uint d = 0; d < 16u; ++d) pos[d] = 0u;
  for (uint k = 0; k < n; ++k)
    ++pos[(key_of(in_segments ? segments[first + k] : scratch[first + k], field) >> shift) & 15u];
  uint sum = 0;
  for (uint d = 0; d < 16u; ++d) {
    const uint c = pos[d];
    pos[d] = sum;
    sum += c;
  }
  for (uint k = 0; k < n; ++k) {
    const vec4 v = in_segments ? segments[first + k] : scratch[first + k];
    const uint d = (key_of(v, field) >> shift) & 15u;
    if (in_segments) scratch[first + pos[d]] = v; else segments[first + pos[d]] = v;
    ++pos[d];
  }
  return !in_segments;
}

bool sort_field(uint first, uint n, uint field, uint bits, bool in_segments) {
  for (uint shift = 32u - bits; shift < 32u; shift += 4u) in_segments = pass(first, n, field, shift, in_segments);
  return in_segments;
}

void main() {
  const uint i = invocation_index();
  if (i >= count) return;
  uint first, n;
  if (mode == 0u) {
    first = offsets[i];
    n = offsets[i + 1] - first;
    if (n > chunk) return;  // sorted in chunks by a mode-1 dispatch
  } else {
    first = chunks[i].x;
    n = chunks[i].y;
  }
  if (n < 2u) return;
  bool in_segments = sort_field(first, n, 0u, key_bits, true);
  if (key_bits == 32u) {
    bool ties = false;
    for (uint k = 1; k < n; ++k) {
      const float a = in_segments ? segments[first + k - 1u].x : scratch[first + k - 1u].x;
      const float b = in_segments ? segments[first + k].x : scratch[first + k].x;
      ties = ties || a == b;
    }
    if (ties)
      for (uint field = 4u; field-- > 0u;) in_segments = sort_field(first, n, field, 32u, in_segments);
  }
  if (!in_segments)
    for (uint k = 0; k < n; ++k) segments[first + k] = scratch[first + k];
}
