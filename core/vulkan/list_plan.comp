#version 450
#extension GL_GOOGLE_include_directive : require
// The device sorters' per-batch tables (list_plan.hpp), built where the lists are, from their offsets:
// radix's tiles (runs of whole consecutive lists of at most `chunk` segments, then one tile per chunk of a
// longer list) and RunMerger's table of the lists longer than `chunk`, both in list order. The lists are
// cut into blocks of kBlock; a tile never crosses a block, so one invocation packs a block greedily, as
// the host once packed the whole batch, and a scan over the blocks says where each block's entries go:
//   count:  one invocation a block counts its entries of every kind;
//   scan:   one workgroup turns the counts into exclusive prefixes, and writes the totals;
//   write:  one invocation a block writes its entries at its prefixes;
//   chunks: one invocation a chunk tile of a long list (one long list may have more chunks than a serial
//           loop could afford on lavapipe) finds its list by a binary search.
// The host reads the totals after the scan (ListPlan::measure) and sizes the tables from them; no write
// lands past what it sized.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;

const uint kFields = 6u;
layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };  // list_count + 1, batch-local
// kFields a block: its short tiles, long lists, their segments, their merge spans, their chunk tiles, and
// its longest long list; after the scan, the exclusive prefix of each but the last over the blocks before
// it (whose total is the longest of all).
layout(std430, binding = 1) buffer Blocks { uint blocks[]; };
layout(std430, binding = 2) buffer Totals { uint totals[kFields]; };
// first list (batch-local), lists, first segment (batch-local), segments: radix_sort.comp's tiles
layout(std430, binding = 3) buffer Tiles { uvec4 tiles[]; };
// elem_base, first, count, span_base: chunked_merge.comp's LongList
layout(std430, binding = 4) buffer Longs { uvec4 longs[]; };
// per long list: its first chunk tile (among the chunk tiles), its list (batch-local)
layout(std430, binding = 5) buffer LongTiles { uvec2 long_tiles[]; };

layout(push_constant) uniform Push {
  uint list_count, block_count, mode;
  uint chunk;       // a tile holds at most this many segments, a long list's chunk tiles this many
  uint long_above;  // lists longer than this are long (with tiles, `chunk`)
  uint span;      // merge outputs one invocation writes (RunMerger): a long list has ceil(n / span) spans
  uint tiles_on;  // 0: the long lists' table only
  uint tile_capacity, long_capacity;  // entries the host made room for
};

const uint kBlock = 256u;
const uint kShortTiles = 0u, kLongs = 1u, kElements = 2u, kSpans = 3u, kChunkTiles = 4u, kLongest = 5u;
const uint kCount = 0u, kScan = 1u, kWrite = 2u, kChunks = 3u;

shared uint partial[kFields][STRATA_LOCAL_SIZE];

uint size_of(uint i) { return offsets[i + 1u] - offsets[i]; }

void walk(uint b, bool write) {
  const uint begin = b * kBlock, end = min(begin + kBlock, list_count);
  uint f[kFields], base[kFields];
  for (uint k = 0u; k < kFields; ++k) f[k] = 0u, base[k] = write ? blocks[b * kFields + k] : 0u;
  uint i = begin;
  while (i < end) {
    const uint n = size_of(i);
    if (n > long_above) {
      const uint at = base[kLongs] + f[kLongs];
      if (write && at < long_capacity) {
        longs[at] = uvec4(base[kElements] + f[kElements], offsets[i], n, base[kSpans] + f[kSpans]);
        long_tiles[at] = uvec2(base[kChunkTiles] + f[kChunkTiles], i);
      }
      f[kLongs] += 1u;
      f[kElements] += n;
      f[kSpans] += (n + span - 1u) / span;
      f[kLongest] = max(f[kLongest], n);
      if (tiles_on != 0u) f[kChunkTiles] += (n + chunk - 1u) / chunk;
      ++i;
    } else if (tiles_on == 0u) {
      ++i;
    } else {
      // The longest run of lists from i that fits a tile (at least list i, which fits on its own).
      uint e = i, total = 0u;
      while (e < end) {
        const uint m = size_of(e);
        if (m > chunk || total + m > chunk) break;
        total += m;
        ++e;
      }
      if (total > 1u) {
        const uint at = base[kShortTiles] + f[kShortTiles];
        if (write && at < tile_capacity) tiles[at] = uvec4(i, e - i, offsets[i], total);
        ++f[kShortTiles];
      }
      i = e;
    }
  }
  if (!write)
    for (uint k = 0u; k < kFields; ++k) blocks[b * kFields + k] = f[k];
}

// One workgroup: each invocation sums a run of blocks, invocation 0 scans the sums, each writes its
// blocks' prefixes; the longest list is a maximum, not a sum, and needs no prefix.
void scan() {
  const uint t = gl_LocalInvocationID.x;
  const uint per = (block_count + STRATA_LOCAL_SIZE - 1u) / STRATA_LOCAL_SIZE;
  const uint first = min(t * per, block_count), last = min(first + per, block_count);
  for (uint k = 0u; k < kFields; ++k) {
    uint sum = 0u;
    for (uint b = first; b < last; ++b) sum = k == kLongest ? max(sum, blocks[b * kFields + k]) : sum + blocks[b * kFields + k];
    partial[k][t] = sum;
  }
  barrier();
  if (t == 0u) {
    for (uint k = 0u; k < kFields; ++k) {
      uint run = 0u;
      for (uint j = 0u; j < STRATA_LOCAL_SIZE; ++j) {
        const uint s = partial[k][j];
        partial[k][j] = run;
        run = k == kLongest ? max(run, s) : run + s;
      }
      totals[k] = run;
    }
  }
  barrier();
  for (uint k = 0u; k + 1u < kFields; ++k) {
    uint run = partial[k][t];
    for (uint b = first; b < last; ++b) {
      const uint s = blocks[b * kFields + k];
      blocks[b * kFields + k] = run;
      run += s;
    }
  }
}

// Chunk tile j of the long lists: the last long list whose first chunk tile is at or before it.
void chunk_tile(uint j) {
  if (j >= totals[kChunkTiles]) return;
  uint lo = 0u, hi = min(totals[kLongs], long_capacity);
  if (hi == 0u) return;
  while (hi - lo > 1u) {
    const uint mid = (lo + hi) / 2u;
    if (long_tiles[mid].x <= j) lo = mid; else hi = mid;
  }
  const uint c = (j - long_tiles[lo].x) * chunk, n = longs[lo].z;
  const uint at = totals[kShortTiles] + j;
  if (at < tile_capacity && c < n) tiles[at] = uvec4(long_tiles[lo].y, 1u, longs[lo].y + c, min(chunk, n - c));
}

void main() {
  if (mode == kScan) {
    if (gl_WorkGroupID.x == 0u && gl_WorkGroupID.y == 0u) scan();
    return;
  }
  const uint i = invocation_index();
  if (mode == kChunks) {
    chunk_tile(i);
  } else if (i < block_count) {
    walk(i, mode == kWrite);
  }
}
