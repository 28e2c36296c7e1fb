#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/list_gather.hpp"
#include "core/segment_lists.hpp"

namespace strata {

// One projection rank's share of a compositor's lists as it arrived: the sender's offsets of those lists
// (list count + 1 values, as they lie in the sender's lists) and their segments, contiguous.
struct ListShare {
  const uint64_t* offsets = nullptr;
  const Segment* segments = nullptr;
};

// A compositor's lists [begin, end) held as N shares: a list is its N sub-lists in share (rank) order, as
// the exchange used to rebuild it. assign() gives the frame's lists their offsets; gather() copies
// segments out of the shares where the image stage first reads them.
class ListShares final : public ListGather {
 public:
  // `lists`: every offset (the lists outside [begin, end) empty) and the segment array sized to the total,
  // its memory reused and its contents left to gather(). The shares must outlive the gathering.
  void assign(SegmentLists& lists, const TileLayout& layout, std::size_t begin, std::size_t end, std::vector<ListShare> shares);
  // Threads a gather call spreads over (0: all cores).
  void set_threads(int threads) { threads_ = threads; }

  void gather(uint64_t first, uint64_t count, Segment* out) const override;
  void gather_list(std::size_t list, Segment* out) const override;

 private:
  void gather_serial(uint64_t first, uint64_t count, Segment* out) const;

  const SegmentLists* lists_ = nullptr;
  std::size_t begin_ = 0, end_ = 0;
  std::vector<ListShare> shares_;
  int threads_ = 1;
};

}  // namespace strata
