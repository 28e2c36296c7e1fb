#version 450
#extension GL_GOOGLE_include_directive : require
// The vulkan projector's cell passes, the scalar reference's per-tetrahedron projection (§4.1) on the
// device: a cell's covered pixels are those inside the faces of one orientation, tested pixel by pixel
// against exact edge functions; the ray through a covered pixel meets one face of each orientation, whose
// planes give the exit and entry. One invocation a cell whose pixel box is small; a larger cell's box is
// cut into blocks of kBlock × kBlock pixels, listed by the count pass, one invocation a block (so that no
// invocation runs long: lavapipe stops loops past a budget). Modes: 0 counts (and lists large cells'
// blocks), 1 fills, 2 counts a block, 3 fills a block, 4 writes each cell's pixel box (for a frame in
// several batches, whose fills run only the cells project_bin.comp binned for them). Counting adds one per covered pixel to its list's
// count; filling appends the segment to its list at a place an atomic counter gives, with a key of the
// cell's visiting rank, by which the lists are then put in visiting order (vulkan_projector.cpp), as the
// CPU projectors emit them; a fill for a sorter that needs no such order writes no keys.
#include "core/vulkan/segment.glsl"
#include "projectors/vulkan_projection.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
// The cells, cells_per_part a binding (a device's storage-buffer range may hold fewer than the mesh has).
layout(std430, binding = 0) readonly buffer Tets0 { uvec4 tets0[]; };
layout(std430, binding = 1) readonly buffer Scalars { float scalars[]; };
layout(std430, binding = 2) readonly buffer Screen { dvec4 screen[]; };
layout(std430, binding = 3) readonly buffer Snapped { i64vec2 snapped[]; };
layout(std430, binding = 4) readonly buffer Order { uint order[]; };  // rank → cell (centroid order), or unused
// ListMap (cell_projector.hpp): a pixel's list is row_base[y · tiles_x + tile_col[x]] + x.
layout(std430, binding = 5) readonly buffer RowBase { int row_base[]; };
layout(std430, binding = 6) readonly buffer TileCol { int tile_col[]; };
layout(std430, binding = 7) buffer Counts { uint counts[]; };  // mode 0, 2: per list; 1, 3: fill cursors (batch-local)
layout(std430, binding = 8) writeonly buffer Out { vec4 out_segments[]; };
layout(std430, binding = 9) writeonly buffer Keys { vec4 keys[]; };
// [0]: blocks listed, [1]: the first far cell seen in view (or ~0), then (rank, block x, block y) triples.
layout(std430, binding = 10) buffer Blocks { uint blocks[]; };
layout(std430, binding = 11) readonly buffer Offsets { uint offsets[]; };  // fill: the batch's, batch-local
layout(std430, binding = 12) readonly buffer Tets1 { uvec4 tets1[]; };
layout(std430, binding = 13) readonly buffer Tets2 { uvec4 tets2[]; };
layout(std430, binding = 14) readonly buffer Tets3 { uvec4 tets3[]; };
// Mode 4: per rank, the pixel centres its box holds, x0 | x1 << 16, y0 | y1 << 16 (x0 > x1: none, or a
// large cell, filled block by block); project_bin.comp reads them.
layout(std430, binding = 15) writeonly buffer Boxes { uvec2 boxes[]; };
// Mode 1 with `binned`: [0] the ranks binned for the batch, then the ranks.
layout(std430, binding = 16) readonly buffer Bin { uint bin[]; };

layout(push_constant) uniform Push {
  uint count;        // cells (modes 0, 1) or blocks (2, 3)
  uint mode;
  uint ordered;      // the visiting order is `order`, not storage order
  uint point_data;   // scalars per vertex (else per cell)
  int width, height, tiles_x;
  uint list_begin, list_end;  // fill: the batch's lists
  uint block_capacity;        // triples `blocks` holds
  uint keyed;                 // fill: write each segment's visiting-rank key (else the lists stay as filled)
  uint cells_per_part;        // cells in each of Tets0..Tets3 but the last
  uint binned;                // mode 1: item i is the cell of rank bin[1 + i] (else of rank i)
  ivec4 batch_box;            // fill: the batch's pixels lie in x in [.x, .y], y in [.z, .w]; counts: the image
};

const int kBlock = 16;
const uint kInlinePixels = 256u;
const ivec3 kFaces[4] = ivec3[4](ivec3(1, 2, 3), ivec3(0, 3, 2), ivec3(0, 1, 3), ivec3(0, 2, 1));

struct Face {
  ivec3 v;
  int orientation;
};

uint list_of(int i, int j) { return uint(row_base[j * tiles_x + tile_col[i]] + i); }

// Whether pixel centre `centre` lies in face f: inside its three edges, each taken in one canonical order
// (by mesh vertex index) for every cell sharing it, so that a shared edge evaluates the same everywhere.
bool covers(Face f, uvec4 t, i64vec2 q[4], i64vec2 centre, bool small) {
  for (int e = 0; e < 3; ++e) {
    int a = f.v[e], b = f.v[(e + 1) % 3];
    int orientation = f.orientation;
    if (t[a] > t[b]) {
      const int x = a;
      a = b, b = x, orientation = -orientation;
    }
    if (!inside_edge(q[a], q[b], centre, orientation, small)) return false;
  }
  return true;
}

// The segment value of a face's plane at (x, y), scalar_projector.cpp's `interpolate`, operation for
// operation.
dvec2 interpolate(dvec3 a, dvec3 b, dvec3 d, double sa, double sb, double sd, double x, double y) {
  precise const double area = (b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x);
  precise const double nb = (x - a.x) * (d.y - a.y) - (y - a.y) * (d.x - a.x);
  precise const double nd = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
  precise const double wb = div_rn(nb, area);
  precise const double wd = div_rn(nd, area);
  precise const double wa = 1.0 - wb - wd;
  precise const double z = wa * a.z + wb * b.z + wd * d.z;
  precise const double s = wa * sa + wb * sb + wd * sd;
  return dvec2(z, s);
}

void main() {
  const uint item = invocation_index();
  if (item >= count) return;
  const bool per_block = mode == 2u || mode == 3u, filling = mode == 1u || mode == 3u, boxing = mode == 4u;
  const uint rank = per_block ? blocks[2u + 3u * item] : mode == 1u && binned != 0u ? bin[1u + item] : item;
  const uvec2 no_box = uvec2(0xffffu, 0xffffu);
  const uint c = ordered != 0u ? order[rank] : rank;
  const uint part = c / cells_per_part, within = c - part * cells_per_part;
  const uvec4 t = part == 0u ? tets0[within] : part == 1u ? tets1[within] : part == 2u ? tets2[within] : tets3[within];
  i64vec2 q[4];
  bool far = false;
  for (int k = 0; k < 4; ++k) {
    q[k] = snapped[t[k]];
    far = far || q[k].x == kFarVertex;
  }
  if (far && boxing) {
    boxes[rank] = no_box;
    return;
  }
  if (far) {
    // Unsnapped, its box tells a cell that misses the image from one too large for exact arithmetic.
    double xmin = screen[t.x].x, xmax = xmin, ymin = screen[t.x].y, ymax = ymin;
    for (int k = 1; k < 4; ++k) {
      const dvec4 p = screen[t[k]];
      xmin = min(xmin, p.x), xmax = max(xmax, p.x), ymin = min(ymin, p.y), ymax = max(ymax, p.y);
    }
    if (xmax >= 0.0 && ymax >= 0.0 && xmin <= double(width) && ymin <= double(height)) atomicMin(blocks[1], c);
    return;
  }
  int64_t qx0 = q[0].x, qx1 = qx0, qy0 = q[0].y, qy1 = qy0;
  for (int k = 1; k < 4; ++k) {
    qx0 = min(qx0, q[k].x), qx1 = max(qx1, q[k].x), qy0 = min(qy0, q[k].y), qy1 = max(qy1, q[k].y);
  }
  const ivec2 xs = centres_within(qx0, qx1, width), ys = centres_within(qy0, qy1, height);
  if (boxing) {
    const bool inline_box = xs.x <= xs.y && ys.x <= ys.y && uint(xs.y - xs.x + 1) * uint(ys.y - ys.x + 1) <= kInlinePixels;
    boxes[rank] = inline_box ? uvec2(uint(xs.x) | uint(xs.y) << 16, uint(ys.x) | uint(ys.y) << 16) : no_box;
    return;
  }
  if (xs.x > xs.y || ys.x > ys.y) return;
  ivec2 x_range = xs, y_range = ys;
  if (per_block) {
    const int bx = int(blocks[3u + 3u * item]), by = int(blocks[4u + 3u * item]);
    x_range = ivec2(max(xs.x, xs.x + bx * kBlock), min(xs.y, xs.x + bx * kBlock + kBlock - 1));
    y_range = ivec2(max(ys.x, ys.x + by * kBlock), min(ys.y, ys.x + by * kBlock + kBlock - 1));
  } else {
    const uint pixels = uint(xs.y - xs.x + 1) * uint(ys.y - ys.x + 1);
    if (pixels > kInlinePixels) {
      // Too large for one invocation: its blocks are listed (by the count pass) for modes 2 and 3.
      if (!filling) {
        const uint nx = uint((xs.y - xs.x) / kBlock + 1), ny = uint((ys.y - ys.x) / kBlock + 1);
        const uint at = atomicAdd(blocks[0], nx * ny);
        for (uint k = 0u; k < nx * ny; ++k)
          if (at + k < block_capacity) {
            blocks[2u + 3u * (at + k)] = rank;
            blocks[3u + 3u * (at + k)] = k % nx;
            blocks[4u + 3u * (at + k)] = k / nx;
          }
      }
      return;
    }
  }
  // A batch's fill tests only the pixels its lists may hold (the list check below stays exact), so that a
  // frame in many batches tests each pixel once rather than once a batch.
  x_range = ivec2(max(x_range.x, batch_box.x), min(x_range.y, batch_box.y));
  y_range = ivec2(max(y_range.x, batch_box.z), min(y_range.y, batch_box.w));
  if (x_range.x > x_range.y || y_range.x > y_range.y) return;
  // Products of coordinate differences within the box fit 64 bits below 2^31 (128 px); larger cells take
  // the 128-bit products.
  const bool small = qx1 - qx0 < (int64_t(1) << 31) && qy1 - qy0 < (int64_t(1) << 31);
  Face positive[4], negative[4];
  int npos = 0, nneg = 0;
  for (int f = 0; f < 4; ++f) {
    const int a = orient_sign(q[kFaces[f].x], q[kFaces[f].y], q[kFaces[f].z], small);
    if (a > 0) positive[npos++] = Face(kFaces[f], 1);
    if (a < 0) negative[nneg++] = Face(kFaces[f], -1);
  }
  if (npos == 0) return;
  dvec3 p[4];
  double s[4];
  for (int k = 0; k < 4; ++k) {
    p[k] = screen[t[k]].xyz;
    s[k] = double(point_data != 0u ? scalars[t[k]] : scalars[c]);
  }
  const double zlo = min(min(p[0].z, p[1].z), min(p[2].z, p[3].z)), zhi = max(max(p[0].z, p[1].z), max(p[2].z, p[3].z));
  const double slo = min(min(s[0], s[1]), min(s[2], s[3])), shi = max(max(s[0], s[1]), max(s[2], s[3]));
  for (int j = y_range.x; j <= y_range.y; ++j) {
    for (int i = x_range.x; i <= x_range.y; ++i) {
      // A fill skips another batch's pixel inside the box before testing it; a count needs the list of
      // covered pixels only.
      const uint list = filling ? list_of(i, j) : 0u;
      if (filling && (list < list_begin || list >= list_end)) continue;
      const i64vec2 centre = i64vec2(pixel_centre(i), pixel_centre(j));
      int fp = -1, fn = -1;
      for (int k = 0; k < npos && fp < 0; ++k)
        if (covers(positive[k], t, q, centre, small)) fp = k;
      if (fp < 0) continue;
      for (int k = 0; k < nneg && fn < 0; ++k)
        if (covers(negative[k], t, q, centre, small)) fn = k;
      if (fn < 0) continue;  // impossible with exact arithmetic: both orientations tile the projection
      if (!filling) {
        atomicAdd(counts[list_of(i, j)], 1u);
        continue;
      }
      const Face a = positive[fp], b = negative[fn];
      const double x = double(i) + 0.5, y = double(j) + 0.5;
      const dvec2 fa = interpolate(p[a.v.x], p[a.v.y], p[a.v.z], s[a.v.x], s[a.v.y], s[a.v.z], x, y);
      const dvec2 fb = interpolate(p[b.v.x], p[b.v.y], p[b.v.z], s[b.v.x], s[b.v.y], s[b.v.z], x, y);
      // The centre may lie a snap outside the faces whose planes give its values: the clamp keeps a
      // face seen almost edge-on from reaching beyond the cell.
      dvec2 back = fa.x >= fb.x ? fa : fb, front = fa.x >= fb.x ? fb : fa;
      back = dvec2(clamp(back.x, zlo, zhi), clamp(back.y, slo, shi));
      front = dvec2(clamp(front.x, zlo, zhi), clamp(front.y, slo, shi));
      const uint local = list - list_begin;
      const uint slot = atomicAdd(counts[local], 1u);
      precise const double len = back.x - front.x;
      out_segments[slot] = vec4(to_float(back.x), to_float(len), to_float(front.y), to_float(back.y));
      // The visiting rank as a key the visibility order sorts by (decreasing depth: the rank's high half
      // negated; then increasing s_front: its low half, both exact in float), and where the segment lies
      // in its list (ranks are unique in a list, so this never takes part in the order).
      if (keyed != 0u) keys[slot] = vec4(0.0 - float(rank >> 16), 0.0, float(rank & 0xffffu), float(slot - offsets[local]));
    }
  }
}
