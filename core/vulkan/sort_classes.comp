#version 450
#extension GL_GOOGLE_include_directive : require
// The segmented sort's class tables (segmented_sort.hpp) built where the lists are, in two dispatches:
//   count: one invocation a list reads its length from the offsets on the device and adds it to its
//          class's load (the entries and segments of each table, the lists of each class, the global class's
//          lists longer than a chunk), summed in the workgroup first, so a dispatch takes a handful of
//          atomics a workgroup; the host reads the load back and sizes the tables from it;
//   write: each list appends (first segment, count) to its class's table, a list past the workgroup class
//          as chunks of `chunk` to the workgroup table.
// The order within a table is the atomics' and does not matter, since each list is sorted on its own.
// Nothing about the lists crosses from the host, and no list size is read there.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };  // list_count + 1, from the batch's first segment
layout(std430, binding = 1) writeonly buffer ThreadRuns { uvec2 thread_runs[]; };
layout(std430, binding = 2) writeonly buffer SubgroupRuns { uvec2 subgroup_runs[]; };
layout(std430, binding = 3) writeonly buffer WorkgroupRuns { uvec2 workgroup_runs[]; };
// Entries claimed so far (thread, subgroup, workgroup), and the thread class's hand-backs (sort_thread.comp).
layout(std430, binding = 4) buffer Filled { uint filled[4]; };
// The count's load (zeroed before): entries of each table, their segments, lists of each class (thread,
// subgroup, workgroup, global), global lists longer than a chunk.
const uint kLoadFields = 11u;
layout(std430, binding = 5) buffer Load { uint load[kLoadFields]; };

layout(push_constant) uniform Push {
  uint list_count;
  uint thread_max, subgroup_max, workgroup_max;  // a class's longest list (0: the class is off)
  uint chunk;                                    // the global class's chunk length
  uint capacity[3];                              // the entries each table has room for: what the count found
  uint mode;                                     // 0: count, 1: write
};

shared uint group_load[kLoadFields];

// A list's class: 0 thread, 1 subgroup, 2 workgroup, 3 global (SegmentedSort::class_of).
uint class_of(uint n) { return n <= thread_max ? 0u : n <= subgroup_max ? 1u : n <= workgroup_max ? 2u : 3u; }

void count(uint i) {
  const uint t = gl_LocalInvocationIndex;
  if (t < kLoadFields) group_load[t] = 0u;
  barrier();
  if (i < list_count) {
    const uint n = offsets[i + 1u] - offsets[i], c = class_of(n);
    atomicAdd(group_load[6u + c], 1u);
    if (n >= 2u) {
      const uint table = min(c, 2u);
      atomicAdd(group_load[table], c == 3u ? (n + chunk - 1u) / chunk : 1u);
      atomicAdd(group_load[3u + table], n);
      if (c == 3u && n > chunk) atomicAdd(group_load[10], 1u);
    }
  }
  barrier();
  if (t < kLoadFields && group_load[t] != 0u) atomicAdd(load[t], group_load[t]);
}

// A table's entry, written only where the count made room for it: were the two dispatches ever to see
// other lengths, the host sees the claims pass the count (filled) and stops, and no write lands outside a
// table.
void put(uint table, uint at, uvec2 run) {
  if (at >= capacity[table]) return;
  if (table == 0u) thread_runs[at] = run;
  else if (table == 1u) subgroup_runs[at] = run;
  else workgroup_runs[at] = run;
}

void main() {
  const uint i = invocation_index();
  if (mode == 0u) {
    count(i);
    return;
  }
  if (i >= list_count) return;
  const uint first = offsets[i], n = offsets[i + 1u] - first;
  if (n < 2u) return;
  const uint c = class_of(n);
  if (c < 3u) {
    put(c, atomicAdd(filled[c], 1u), uvec2(first, n));
  } else {
    const uint pieces = (n + chunk - 1u) / chunk;
    const uint at = atomicAdd(filled[2], pieces);
    for (uint k = 0u; k < pieces; ++k) put(2u, at + k, uvec2(first + k * chunk, min(chunk, n - k * chunk)));
  }
}
