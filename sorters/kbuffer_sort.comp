#version 450
#extension GL_GOOGLE_include_directive : require
// Callahan et al.'s k-buffer (HAVS, 2005), one invocation per list: segments stream in incoming order
// through a buffer of k entries kept in visibility order; whenever it is full, its backmost entry is
// emitted. Writes never overtake reads, so the list is rewritten in place.
#include "segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };

layout(push_constant) uniform Push {
  uint list_count;
  uint k;  // 1..64
};

void main() {
  const uint list = invocation_index();
  if (list >= list_count) return;
  const uint first = offsets[list];
  const uint n = offsets[list + 1] - first;
  // buf[0 .. size) in reverse visibility order: the backmost entry, next to leave, is buf[size − 1].
  vec4 buf[64];
  uint size = 0, out_pos = first;
  for (uint i = 0; i < n; ++i) {
    const vec4 v = segments[first + i];
    const Segment sv = unpack_segment(v);
    uint j = size;
    while (j > 0u && visibility_before(unpack_segment(buf[j - 1u]), sv)) {
      buf[j] = buf[j - 1u];
      --j;
    }
    buf[j] = v;
    ++size;
    if (size == k) segments[out_pos++] = buf[--size];
  }
  while (size > 0u) segments[out_pos++] = buf[--size];
}
