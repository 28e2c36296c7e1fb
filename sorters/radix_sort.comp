#version 450
#extension GL_GOOGLE_include_directive : require
// A cooperative LSD radix sort, one workgroup a tile: a tile is a run of whole consecutive lists of at
// most kTile segments together (or one chunk of a longer list, which RunMerger merges afterwards), sorted
// in shared memory by the key (local list, depth key) — so short lists share a workgroup and each pass
// is one workgroup-wide counting sort, never one invocation's serial loop. Per 4-bit pass: each
// invocation counts the digits of its kPer consecutive positions into a digit-major table, the
// workgroup scans the table (each invocation reduces 16 entries, one invocation scans the 64 sums, each
// adds its prefix back: reduce-then-scan, within the workgroup, so nothing waits on another workgroup and
// no forward-progress guarantee is needed), and each invocation scatters its positions, stably. Only a
// permutation moves; depth keys and list indices stay where they were read. Depth passes first (key_bits
// of them), list passes last. With 32 key bits a tile in which some list holds two equal depths is sorted
// again by the whole visibility order (s_back, s_front, length, depth, list: stable passes on each), so
// the result is exact, and bounded: an insertion of the ties could take n² steps. With fewer bits, close
// depths share a key and keep their incoming order.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) buffer Scratch { vec4 scratch[]; };
layout(std430, binding = 2) readonly buffer Offsets { uint offsets[]; };
// first list (batch-local), lists, first segment (batch-local), segments
layout(std430, binding = 3) readonly buffer Tiles { uvec4 tiles[]; };

layout(push_constant) uniform Push {
  uint tile_count;
  uint key_bits;  // depth-key bits, a multiple of 4 in 4..32
};

const uint kTile = 512u, kPer = kTile / STRATA_LOCAL_SIZE, kDigits = 16u;
// 12 KiB: well inside the 16 KiB every device has.
shared uint depth[kTile];
shared uint list_of[kTile];
shared uint perm[2][kTile];
shared uint table[kDigits * STRATA_LOCAL_SIZE];
shared uint sums[STRATA_LOCAL_SIZE];
shared bool ties;

const uint kDepth = 0u, kLength = 1u, kFront = 2u, kBack = 3u, kList = 4u;
uint first_segment;

// Element e's key in `field`, ascending in sort order: depth and length descend, the scalars ascend.
uint key_of(uint e, uint field) {
  if (field == kDepth) return depth[e];
  if (field == kList) return list_of[e];
  const vec4 s = segments[first_segment + e];
  return field == kLength ? ~order_key(s.y) : order_key(field == kFront ? s.z : s.w);
}

// One stable counting-sort pass of perm[from] into perm[1 − from] on digit `shift` of `field`.
void pass(uint n, uint from, uint shift, uint field) {
  const uint t = gl_LocalInvocationID.x;
  uint counts[kDigits];
  for (uint d = 0u; d < kDigits; ++d) counts[d] = 0u;
  for (uint k = 0u; k < kPer; ++k) {
    const uint p = t * kPer + k;
    if (p < n) {
      const uint e = perm[from][p];
      ++counts[(key_of(e, field) >> shift) & 15u];
    }
  }
  for (uint d = 0u; d < kDigits; ++d) table[d * STRATA_LOCAL_SIZE + t] = counts[d];
  barrier();
  uint sum = 0u;
  for (uint k = 0u; k < kDigits; ++k) sum += table[t * kDigits + k];
  sums[t] = sum;
  barrier();
  if (t == 0u) {
    uint run = 0u;
    for (uint k = 0u; k < STRATA_LOCAL_SIZE; ++k) {
      const uint s = sums[k];
      sums[k] = run;
      run += s;
    }
  }
  barrier();
  uint run = sums[t];
  for (uint k = 0u; k < kDigits; ++k) {
    const uint c = table[t * kDigits + k];
    table[t * kDigits + k] = run;
    run += c;
  }
  barrier();
  for (uint d = 0u; d < kDigits; ++d) counts[d] = table[d * STRATA_LOCAL_SIZE + t];
  for (uint k = 0u; k < kPer; ++k) {
    const uint p = t * kPer + k;
    if (p < n) {
      const uint e = perm[from][p];
      const uint d = (key_of(e, field) >> shift) & 15u;
      perm[1u - from][counts[d]++] = e;
    }
  }
  barrier();
}

void main() {
  const uint tile = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
  if (tile >= tile_count) return;  // uniform across the workgroup
  const uvec4 tl = tiles[tile];
  const uint first_list = tl.x, lists = tl.y, first = tl.z, n = tl.w;
  first_segment = first;
  const uint t = gl_LocalInvocationID.x;
  if (t == 0u) ties = false;
  for (uint p = t; p < n; p += STRATA_LOCAL_SIZE) {
    depth[p] = ~order_key(segments[first + p].x);
    // The list holding segment first + p: the last of the tile's lists that starts at or before it.
    uint lo = 0u, hi = lists;
    while (hi - lo > 1u) {
      const uint mid = (lo + hi) / 2u;
      if (offsets[first_list + mid] <= first + p) lo = mid; else hi = mid;
    }
    list_of[p] = lo;
    perm[0][p] = p;
  }
  barrier();
  uint from = 0u;
  for (uint shift = 32u - key_bits; shift < 32u; shift += 4u) {
    pass(n, from, shift, kDepth);
    from = 1u - from;
  }
  for (uint shift = 0u; (lists - 1u) >> shift != 0u; shift += 4u) {
    pass(n, from, shift, kList);
    from = 1u - from;
  }
  if (key_bits == 32u) {
    for (uint p = t + 1u; p < n; p += STRATA_LOCAL_SIZE) {
      const uint a = perm[from][p - 1u], b = perm[from][p];
      if (depth[a] == depth[b] && list_of[a] == list_of[b]) ties = true;
    }
    barrier();
    if (ties) {
      // Start again from the tile's own order: the least significant field first, each pass stable.
      for (uint p = t; p < n; p += STRATA_LOCAL_SIZE) perm[0][p] = p;
      barrier();
      from = 0u;
      for (uint field = kBack; field != kList; field = field == kDepth ? kList : field - 1u)
        for (uint shift = 0u; shift < 32u; shift += 4u) {
          pass(n, from, shift, field);
          from = 1u - from;
        }
      for (uint shift = 0u; (lists - 1u) >> shift != 0u; shift += 4u) {
        pass(n, from, shift, kList);
        from = 1u - from;
      }
    }
  }
  for (uint p = t; p < n; p += STRATA_LOCAL_SIZE) scratch[first + p] = segments[first + perm[from][p]];
  memoryBarrierBuffer();
  barrier();
  for (uint p = t; p < n; p += STRATA_LOCAL_SIZE) segments[first + p] = scratch[first + p];
}
