#include "core/vulkan/run_merger.hpp"

#include <algorithm>
#include <bit>
#include <string>

#include "core/error.hpp"
#include "core/segment.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

#include "chunked_merge.spv.h"

namespace strata {

namespace {

struct MergePush {
  uint32_t spans, list_count, run_length, from_scratch, key_bits, span;
};
// Outputs an invocation merges (chunked_merge.comp): a power of two dividing the first run, so a span never
// crosses a pair of runs in any pass, at most this.
constexpr uint32_t kMaxSpan = 16;

}  // namespace

RunMerger::RunMerger(const VulkanContext& ctx)
    : ctx_(ctx), merge_(ctx, chunked_merge_spv, 3, sizeof(MergePush), "chunked_merge"), timer_(ctx, 2) {}

uint32_t RunMerger::span_for(uint32_t run) { return std::max(1u, std::min(kMaxSpan, run & (~run + 1))); }

void RunMerger::merge(const ListPlan& plan, const ListPlanShape& shape, uint32_t run, const DeviceLists& dev, GpuSortStats& stats,
                      uint32_t key_bits) {
  if (shape.long_lists == 0) return;
  const uint32_t span = span_for(run);
  if (shape.span != span || shape.chunk != run)
    throw Error("internal: a long-list table planned for runs of " + std::to_string(shape.chunk) + " merged as runs of " +
                std::to_string(run));
  const uint32_t elements = shape.long_elements, longest = shape.longest, spans = shape.spans, n = shape.long_lists;
  ensure_capacity(ctx_, scratch_, uint64_t{elements} * sizeof(Segment), "merge scratch buffer");
  ctx_.run([&](VkCommandBuffer cmd) {
    timer_.reset(cmd);
    timer_.write(cmd, 0);
    uint32_t from_scratch = 0;
    auto pass = [&](uint32_t run_length) {
      const MergePush push{spans, n, run_length, from_scratch, key_bits, span};
      merge_.dispatch(cmd, {&dev.segments(), &scratch_, &plan.long_lists()}, &push, spans,
                      {uint64_t{elements} * sizeof(Segment), uint64_t{elements} * sizeof(Segment)});
      compute_barrier(cmd);
      from_scratch ^= 1u;
      ++stats.passes, ++stats.dispatches, ++passes_;
      stats.elements += elements;
    };
    for (uint64_t r = run; r < longest; r *= 2) pass(static_cast<uint32_t>(r));
    // An odd number of merges leaves the lists in scratch: a pass with runs at least as long as any list
    // is a plain copy back (a power of two, so the span divides it, and twice it still fits 32 bits).
    if (from_scratch) pass(std::bit_ceil(std::max(longest, kMaxSpan)));
    timer_.write(cmd, 1);
  });
  stats.device_seconds += timer_.seconds(0, 1);
}

}  // namespace strata
