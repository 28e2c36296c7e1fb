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
  const uint local = e - r.base;
  const uint list = r.list_begin + (local >> r.log_size);
  const uint k = local & ((1u << r.log_size) - 1u);
  const uint first = offsets[list];
  const uint count = offsets[list + 1] - first;
  const uint pos = r.chunk_offset + k;
  sorting[e] = pos < count ? segments[first + pos] : pack_segment(null_segment());
}
