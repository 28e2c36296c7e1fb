#include "core/list_shares.hpp"

#include <algorithm>
#include <cstring>

#include "core/memory.hpp"
#include "core/parallel_for.hpp"

namespace strata {

void ListShares::assign(SegmentLists& lists, const TileLayout& layout, std::size_t begin, std::size_t end,
                        std::vector<ListShare> shares) {
  lists_ = &lists, begin_ = begin, end_ = end, shares_ = std::move(shares);
  lists.layout = layout;
  const std::size_t n = layout.pixel_count();
  size_buffer(lists.offsets, n + 1, "the per-pixel list offsets of " + frame_name(layout.width(), layout.height()));
  std::fill(lists.offsets.begin(), lists.offsets.begin() + static_cast<std::ptrdiff_t>(begin) + 1, 0);
  uint64_t sum = 0;
  for (std::size_t l = begin; l < end; ++l) {
    for (const ListShare& s : shares_) sum += s.offsets[l - begin + 1] - s.offsets[l - begin];
    lists.offsets[l + 1] = sum;
  }
  std::fill(lists.offsets.begin() + static_cast<std::ptrdiff_t>(end) + 1, lists.offsets.end(), sum);
  // Kept from frame to frame: growing leaves room, since successive frames of an orbit differ a little and
  // each reallocation faults every page in again.
  if (sum > lists.segments.capacity()) {
    const uint64_t want = sum + sum / 16;
    allocating("the segment lists of " + frame_name(layout.width(), layout.height()) + " (" + std::to_string(sum) + " segments)",
               want * sizeof(Segment), [&] { lists.segments.reserve(want); });
  }
  lists.segments.resize(sum);
}

void ListShares::gather(uint64_t first, uint64_t count, Segment* out) const {
  // Chunks of segments, each finding its own first list: a chunk may start or end inside a list.
  constexpr uint64_t kGrain = uint64_t{1} << 15;
  parallel_for(count, threads_, kGrain, [&](std::size_t b, std::size_t e) { gather_serial(first + b, e - b, out + b); });
}

void ListShares::gather_list(std::size_t list, Segment* out) const {
  if (list < begin_ || list >= end_) return;  // another compositor's list: empty here
  const std::size_t k = list - begin_;
  for (const ListShare& s : shares_) {
    const uint64_t n = s.offsets[k + 1] - s.offsets[k];
    std::memcpy(out, s.segments + (s.offsets[k] - s.offsets[0]), n * sizeof(Segment));
    out += n;
  }
}

void ListShares::gather_serial(uint64_t first, uint64_t count, Segment* out) const {
  const uint64_t* offsets = lists_->offsets.data();
  const uint64_t last = first + count;
  // The list holding segment `first`: the last one that starts at or before it.
  std::size_t l = static_cast<std::size_t>(std::upper_bound(offsets + begin_, offsets + end_ + 1, first) - offsets) - 1;
  for (uint64_t at = offsets[l]; at < last && l < end_; ++l) {
    const std::size_t k = l - begin_;
    for (const ListShare& s : shares_) {
      const uint64_t n = s.offsets[k + 1] - s.offsets[k];
      const uint64_t lo = std::max(at, first), hi = std::min(at + n, last);
      if (lo < hi) std::memcpy(out + (lo - first), s.segments + (s.offsets[k] - s.offsets[0]) + (lo - at), (hi - lo) * sizeof(Segment));
      at += n;
    }
  }
}

}  // namespace strata
