#version 450
#extension GL_GOOGLE_include_directive : require
// Copies each list (or window of a list) into its power-of-two slot of the sorting buffer, padded with
// nulls; a list longer than its slot keeps the segments of its window.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };
#include "sorters/bitonic_rows.glsl"
layout(std430, binding = 3) writeonly buffer Sorting { vec4 sorting[]; };

layout(push_constant) uniform Push {
  uint total;
  uint row_count;
};

void main() {
  const uint e = invocation_index();
  if (e >= total) return;
  const SortRow r = rows[row_of(e, row_count)];
  // A row the device's plan left unwritten (zeros: the host's totals check then fails the sort) maps
  // nothing, rather than element e of list e.
  if (((e - r.base) >> r.log_size) >= r.width) return;
  const uvec2 source = row_source(r, e - r.base);
  const uint first = offsets[source.x];
  const uint count = offsets[source.x + 1] - first;
  const uint pos = source.y;
  sorting[e] = pos < count ? segments[first + pos] : pack_segment(null_segment());
}
