#version 450
#extension GL_GOOGLE_include_directive : require
// The segmented sort's class tables (segmented_sort.hpp) built where the lists are: one invocation a list
// reads its length from the offsets on the device and appends (first segment, count) to its class's table,
// a list past the workgroup class as chunks of `chunk` to the workgroup table. The host knows how many each
// table gets (it has the counts) and dispatches that many; the order within a table is the atomics' and
// does not matter, since each list is sorted on its own. Nothing about the lists crosses from the host.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };  // list_count + 1, from the batch's first segment
layout(std430, binding = 1) writeonly buffer ThreadRuns { uvec2 thread_runs[]; };
layout(std430, binding = 2) writeonly buffer SubgroupRuns { uvec2 subgroup_runs[]; };
layout(std430, binding = 3) writeonly buffer WorkgroupRuns { uvec2 workgroup_runs[]; };
// Entries claimed so far (thread, subgroup, workgroup), and the thread class's hand-backs (sort_thread.comp).
layout(std430, binding = 4) buffer Filled { uint filled[4]; };

layout(push_constant) uniform Push {
  uint list_count;
  uint thread_max, subgroup_max, workgroup_max;  // a class's longest list (0: the class is off)
  uint chunk;                                    // the global class's chunk length
  uint capacity[3];                              // the entries each table has room for: what the host counted
};

// A table's entry, written only where the host made room for it: were the device's lengths ever to differ
// from the host's counts, the host sees the claims pass its counts (filled) and stops, and no write lands
// outside a table.
void put(uint table, uint at, uvec2 run) {
  if (at >= capacity[table]) return;
  if (table == 0u) thread_runs[at] = run;
  else if (table == 1u) subgroup_runs[at] = run;
  else workgroup_runs[at] = run;
}

void main() {
  const uint i = invocation_index();
  if (i >= list_count) return;
  const uint first = offsets[i], n = offsets[i + 1u] - first;
  if (n < 2u) return;
  if (n <= thread_max) {
    put(0u, atomicAdd(filled[0], 1u), uvec2(first, n));
  } else if (n <= subgroup_max) {
    put(1u, atomicAdd(filled[1], 1u), uvec2(first, n));
  } else if (n <= workgroup_max) {
    put(2u, atomicAdd(filled[2], 1u), uvec2(first, n));
  } else {
    const uint pieces = (n + chunk - 1u) / chunk;
    const uint at = atomicAdd(filled[2], pieces);
    for (uint k = 0u; k < pieces; ++k) put(2u, at + k, uvec2(first + k * chunk, min(chunk, n - k * chunk)));
  }
}
