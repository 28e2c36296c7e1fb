#include "core/segment_lists.hpp"

#include <algorithm>
#include <numeric>

#include "core/error.hpp"
#include "core/memory.hpp"
#include "core/parallel_for.hpp"

namespace strata {

namespace {
// The segment array to offsets.back() entries; an Error naming the frame and the size where it cannot be had.
// An array kept from an earlier frame grows with room to spare: successive frames of a sequence differ a
// little, and each reallocation faults the whole array in again (an MPI projection rank sends from it).
void size_segments(SegmentLists& lists) {
  const uint64_t n = lists.offsets.back();
  const std::string what = "the segment lists of " + frame_name(lists.layout.width(), lists.layout.height()) + " (" +
                           std::to_string(n) + " segments of " + std::to_string(sizeof(Segment)) + " bytes)";
  if (n > lists.segments.capacity() && lists.segments.capacity() > 0) {
    const uint64_t want = n + n / 16;
    allocating(what, want * sizeof(Segment), [&] { lists.segments.reserve(want); });
  }
  size_buffer(lists.segments, n, what);
}
}  // namespace

void SegmentLists::allocate(const TileLayout& l, const std::vector<uint32_t>& counts) {
  if (counts.size() != l.pixel_count()) throw Error("internal: list counts do not match the image size");
  layout = l;
  size_buffer(offsets, counts.size() + 1, "the per-pixel list offsets of " + frame_name(l.width(), l.height()));
  offsets[0] = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) offsets[i + 1] = offsets[i] + counts[i];
  size_segments(*this);
}

void SegmentLists::allocate(const TileLayout& l, std::span<const uint32_t> counts, SegmentLists&& spare, int threads) {
  segments = std::move(spare.segments);
  allocate_offsets(l, counts, std::move(spare), threads);
  size_segments(*this);
}

void SegmentLists::allocate_offsets(const TileLayout& l, std::span<const uint32_t> counts, SegmentLists&& spare, int threads) {
  if (counts.size() != l.pixel_count()) throw Error("internal: list counts do not match the image size");
  layout = l;
  offsets = std::move(spare.offsets);
  size_buffer(offsets, counts.size() + 1, "the per-pixel list offsets of " + frame_name(l.width(), l.height()));
  // Each chunk's total, then each chunk's offsets from the sum of the totals before it. On one thread
  // parallel_for passes the whole range at once: its total lands in chunk 0's slot and the rest stay 0.
  constexpr std::size_t kGrain = std::size_t{1} << 16;
  const std::size_t chunks = (counts.size() + kGrain - 1) / kGrain;
  std::vector<uint64_t> base(chunks + 1, 0);
  parallel_for(counts.size(), threads, kGrain, [&](std::size_t b, std::size_t e) {
    uint64_t sum = 0;
    for (std::size_t i = b; i < e; ++i) sum += counts[i];
    base[b / kGrain + 1] = sum;
  });
  std::partial_sum(base.begin(), base.end(), base.begin());
  parallel_for(counts.size(), threads, kGrain, [&](std::size_t b, std::size_t e) {
    uint64_t sum = base[b / kGrain];
    for (std::size_t i = b; i < e; ++i) offsets[i] = sum, sum += counts[i];
  });
  offsets.back() = base.back();
}

ListStats list_stats(const SegmentLists& lists) {
  ListStats s;
  s.segments = lists.segment_total();
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    const std::size_t n = lists.list_size(i);
    s.covered_pixels += n > 0;
    s.longest_list = std::max(s.longest_list, n);
  }
  return s;
}

std::size_t count_inversions(const SegmentLists& lists) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < lists.list_count(); ++i) {
    auto l = lists.list(i);
    for (std::size_t k = 1; k < l.size(); ++k) n += visibility_before(l[k], l[k - 1]);
  }
  return n;
}

}  // namespace strata
