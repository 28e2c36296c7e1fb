#version 450
#extension GL_GOOGLE_include_directive : require
// Callahan et al.'s k-buffer (HAVS, 2005): segments stream in incoming order through a buffer of k
// entries kept in visibility order; whenever it is full, its backmost entry is emitted. Writes never
// overtake reads, so a list is rewritten in place. Mode 0: one invocation streams a whole list. Mode 1:
// one window of each long list per dispatch, the buffer carried between dispatches in a state record,
// so that no invocation exceeds lavapipe's loop budget.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };

struct State {
  uint first, count, size, out_pos;
  vec4 buf[64];
};
layout(std430, binding = 2) buffer States { State states[]; };

layout(push_constant) uniform Push {
  uint count;       // lists (mode 0) or long lists (mode 1)
  uint k;           // 1..64
  uint window;      // mode 0: longest list streamed whole; mode 1: segments per window
  uint mode;
  uint window_begin;  // mode 1: first segment of this window
};

void main() {
  const uint i = invocation_index();
  if (i >= count) return;
  uint first, n, size = 0u, out_pos, begin = 0u, end;
  vec4 buf[64];
  if (mode == 0u) {
    first = offsets[i];
    n = offsets[i + 1] - first;
    if (n > window) return;
    out_pos = first;
    end = n;
  } else {
    first = states[i].first;
    n = states[i].count;
    if (window_begin >= n) return;
    size = states[i].size;
    out_pos = states[i].out_pos;
    for (uint j = 0; j < size; ++j) buf[j] = states[i].buf[j];
    begin = window_begin;
    end = min(n, window_begin + window);
  }
  // buf[0 .. size) in reverse visibility order: the backmost entry, next to leave, is buf[size − 1].
  for (uint t = begin; t < end; ++t) {
    const vec4 v = segments[first + t];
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
  if (end == n) {
    while (size > 0u) segments[out_pos++] = buf[--size];
  } else {
    states[i].size = size;
    states[i].out_pos = out_pos;
    for (uint j = 0; j < size; ++j) states[i].buf[j] = buf[j];
  }
}
