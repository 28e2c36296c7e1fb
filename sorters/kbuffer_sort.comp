#version 450
#extension GL_GOOGLE_include_directive : require
// Callahan et al.'s k-buffer (HAVS, 2005), with HAVS's k: the buffer holds up to k segments besides the
// incoming one. Segments stream in incoming order; while fewer than k are held, an arrival is only
// stored; once k are held, each arrival is compared with all k, and the backmost of those k + 1 (first
// in visibility order; among equal ones, the earliest arrival) is emitted. At the end of the list the
// held ones are emitted backmost first. So k = 1 already swaps an adjacent pair that arrives front
// first. Writes never overtake reads (after t + 1 reads at most t + 1 − k writes), so a list is
// rewritten in place. Mode 0: one invocation streams a whole list. Mode 1: one window of each long list
// per dispatch, the held entries carried between dispatches in a state record, so that no invocation
// exceeds a device's loop budget (lavapipe's; elsewhere the window covers any list).
// No subgroup operations and no shared memory: one invocation owns one list, on any device.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };

const uint kMaxK = 64u;  // the parameter's bound (kbuffer_sorter.cpp)

struct State {
  uint first, count, size, out_pos;
  vec4 buf[kMaxK];  // at most k held between windows
};
layout(std430, binding = 2) buffer States { State states[]; };

layout(push_constant) uniform Push {
  uint count;       // lists (mode 0) or long lists (mode 1)
  uint k;           // 1..64: entries held besides the incoming one
  uint window;      // mode 0: longest list streamed whole; mode 1: segments per window
  uint mode;
  uint window_begin;  // mode 1: first segment of this window
};

void main() {
  const uint i = invocation_index();
  if (i >= count) return;
  uint first, n, size = 0u, out_pos, begin = 0u, end;
  // The k held entries and the incoming one.
  vec4 buf[kMaxK + 1u];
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
  // buf[0 .. size) in reverse leaving order: the entry to leave next is buf[size − 1]. An arrival goes
  // below every held entry that is before it or equal to it, so that among equal entries the earliest
  // arrival leaves first.
  for (uint t = begin; t < end; ++t) {
    const vec4 v = segments[first + t];
    const Segment sv = unpack_segment(v);
    uint j = size;
    while (j > 0u && !visibility_before(sv, unpack_segment(buf[j - 1u]))) {
      buf[j] = buf[j - 1u];
      --j;
    }
    buf[j] = v;
    ++size;
    if (size > k) segments[out_pos++] = buf[--size];
  }
  if (end == n) {
    while (size > 0u) segments[out_pos++] = buf[--size];
  } else {
    states[i].size = size;
    states[i].out_pos = out_pos;
    for (uint j = 0; j < size; ++j) states[i].buf[j] = buf[j];
  }
}
