#version 450
#extension GL_GOOGLE_include_directive : require
// A batch's list offsets from the count pass's per-list counts, on the device, so that no offset goes up
// from the host: an exclusive scan in chunks of kChunk, one invocation a chunk (each chunk's loop stays
// short for drivers that cut long loops off, as llvmpipe does). The vulkan projector runs it level by level:
//   mode 0 (reduce): sums[i] = the sum of in[first + i·kChunk ...], kChunk of them (fewer in the last);
//   mode 1 (scan): one invocation, in place, sums[0..count) to their exclusive prefix (count at most the
//     projector's kSerialChunks);
//   mode 2 (distribute): out[j] = sums[i] + the sum of in[first + i·kChunk, first + j), for every j of
//     chunk i (sums holding the chunks' exclusive prefix by now), and out[count] = the total.
//   mode 3 (rows): the frame's shape (DeviceFrameShape) from its counts in[0, count): sums holds the first
//     list of each of the layout's `first` rows, in list order; each invocation adds its chunk's counts to
//     out[row] and their longest into out[first + row] for the rows the chunk meets, the covered lists to
//     out[2·first] and the longest into out[2·first + 1] (out zeroed before), and sets out[2·first + 2]
//     where a row's sum wrapped.
// The counts of a batch total less than 2³² segments (the batch planner's bound), so uint sums do not wrap.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer In { uint values[]; };
layout(std430, binding = 1) buffer Sums { uint sums[]; };   // mode 0: out; 1: in place; 2: each chunk's base
layout(std430, binding = 2) buffer Out { uint out_values[]; };  // modes 2 and 3

layout(push_constant) uniform Push {
  uint mode, first, count;
};

const uint kChunk = 64u;

void main() {
  const uint i = invocation_index();
  if (mode == 1u) {
    if (i != 0u) return;
    uint running = 0u;
    for (uint k = 0u; k < count; ++k) {
      const uint v = sums[k];
      sums[k] = running;
      running += v;
    }
    return;
  }
  const uint begin = i * kChunk;
  if (begin >= count) return;
  const uint end = min(begin + kChunk, count);
  if (mode == 3u) {
    const uint rows = first;
    // The last row starting at or before the chunk.
    uint lo = 0u, hi = rows;
    while (hi - lo > 1u) {
      const uint mid = (lo + hi) / 2u;
      if (sums[mid] <= begin) lo = mid; else hi = mid;
    }
    uint row = lo, next = row + 1u < rows ? sums[row + 1u] : count, sum = 0u, row_longest = 0u, covered = 0u, longest = 0u;
    bool wrapped = false;
    for (uint k = begin; k < end; ++k) {
      if (k == next) {
        wrapped = wrapped || atomicAdd(out_values[row], sum) > 0xffffffffu - sum;
        atomicMax(out_values[rows + row], row_longest);
        sum = 0u;
        row_longest = 0u;
        ++row;
        next = row + 1u < rows ? sums[row + 1u] : count;
      }
      const uint n = values[k];
      wrapped = wrapped || sum > 0xffffffffu - n;
      sum += n;
      row_longest = max(row_longest, n);
      covered += n > 0u ? 1u : 0u;
      longest = max(longest, n);
    }
    wrapped = wrapped || atomicAdd(out_values[row], sum) > 0xffffffffu - sum;
    atomicMax(out_values[rows + row], row_longest);
    atomicAdd(out_values[2u * rows], covered);
    atomicMax(out_values[2u * rows + 1u], longest);
    if (wrapped) atomicOr(out_values[2u * rows + 2u], 1u);
    return;
  }
  if (mode == 0u) {
    uint total = 0u;
    for (uint k = begin; k < end; ++k) total += values[first + k];
    sums[i] = total;
    return;
  }
  uint running = sums[i];
  for (uint k = begin; k < end; ++k) {
    out_values[k] = running;
    running += values[first + k];
  }
  if (end == count) out_values[count] = running;
}
