#version 450
#extension GL_GOOGLE_include_directive : require
// Copies the sorted lists (or windows) back over the batch's compact lists. An entry's lists end in the
// buffer its pass count leaves them in; with drop_tail, what lies beyond a list's window becomes nulls,
// which contribute nothing (bitonic's on_overflow = "truncate").
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer SortA { vec4 sort_a[]; };
layout(std430, binding = 1) readonly buffer SortB { vec4 sort_b[]; };
#include "sorters/bitonic_rows.glsl"
layout(std430, binding = 3) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 4) writeonly buffer Segments { vec4 segments[]; };

layout(push_constant) uniform Push {
  uint total;
  uint row_count;
  uint drop_tail;
};

void main() {
  const uint e = invocation_index();
  if (e >= total) return;
  const SortRow r = rows[row_of(e, row_count)];
  const uint size = 1u << r.log_size;
  // A row the device's plan left unwritten (zeros: the host's totals check then fails the sort) maps
  // nothing, rather than element e of list e.
  if (((e - r.base) >> r.log_size) >= r.width) return;
  const uvec2 source = row_source(r, e - r.base);
  const uint first = offsets[source.x];
  const uint count = offsets[source.x + 1] - first;
  const uint pos = source.y;
  if (pos >= count) return;
  const uint passes = r.log_size * (r.log_size + 1u) / 2u;
  segments[first + pos] = (passes & 1u) != 0u ? sort_b[e] : sort_a[e];
  if (drop_tail != 0u)
    for (uint t = pos + size; t < count; t += size) segments[first + t] = pack_segment(null_segment());
}
