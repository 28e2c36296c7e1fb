#version 450
#extension GL_GOOGLE_include_directive : require
// A batch's cells, for a frame the vulkan projector fills in several batches: the visiting ranks of the
// cells whose pixel box (written once a frame by project_cells.comp's box mode) meets one of the batch's
// boxes (the rows it holds of each tile, a box a tile; past kBoxes tiles the last box spans the rest), so
// that each batch's fill runs one invocation per cell it may hold rather than one per cell of the mesh.
// Ranks are appended a workgroup at a time (one global atomic a group); their order in the bin is the
// device's, and the fill keys segments by rank, not by place in the bin.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
// Per rank: x0 | x1 << 16, y0 | y1 << 16, the pixel centres the cell's box holds (x0 > x1: none, or a
// cell the fill takes block by block).
layout(std430, binding = 0) readonly buffer Boxes { uvec2 boxes[]; };
layout(std430, binding = 1) buffer Bin { uint bin[]; };  // [0]: ranks binned; then the ranks

const uint kBoxes = 6u;
layout(push_constant) uniform Push {
  uint count;               // ranks (the mesh's cells)
  uint box_count;           // 1 .. kBoxes
  ivec4 batch_box[kBoxes];  // x in [.x, .y], y in [.z, .w]; at 16
};

shared uint group_hits, group_base;

void main() {
  if (gl_LocalInvocationID.x == 0u) group_hits = 0u;
  barrier();
  const uint rank = invocation_index();
  bool hit = false;
  if (rank < count) {
    const uvec2 b = boxes[rank];
    const int x0 = int(b.x & 0xffffu), x1 = int(b.x >> 16), y0 = int(b.y & 0xffffu), y1 = int(b.y >> 16);
    for (uint k = 0u; k < box_count && x0 <= x1 && y0 <= y1; ++k) {
      const ivec4 q = batch_box[k];
      hit = hit || (x0 <= q.y && x1 >= q.x && y0 <= q.w && y1 >= q.z);
    }
  }
  const uint local = hit ? atomicAdd(group_hits, 1u) : 0u;
  barrier();
  if (gl_LocalInvocationID.x == 0u) group_base = group_hits > 0u ? atomicAdd(bin[0], group_hits) : 0u;
  barrier();
  if (hit) bin[1u + group_base + local] = rank;
}
