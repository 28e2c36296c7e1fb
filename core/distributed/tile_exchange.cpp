#include "core/distributed/tile_exchange.hpp"

#include <algorithm>
#include <climits>

#include "core/error.hpp"

namespace strata {

TileExchange::TileExchange(const TileLayout& layout, int projectors, int compositors)
    : layout_(layout), projectors_(projectors), compositors_(compositors), world_(projectors + compositors) {
  tiles_of_.resize(compositors);
  for (int c = 0; c < compositors; ++c) tiles_of_[c] = layout.tiles_of(c);
  MPI_Type_contiguous(4, MPI_FLOAT, &segment_type_);
  MPI_Type_commit(&segment_type_);
}

TileExchange::~TileExchange() { MPI_Type_free(&segment_type_); }

std::size_t TileExchange::pixels_of(int compositor) const {
  std::size_t n = 0;
  for (int t : tiles_of_[compositor]) n += layout_.tile(t).pixels();
  return n;
}

void TileExchange::pack(const SegmentLists& lists) {
  send_counts_.assign(world_, 0), send_segs_.assign(world_, 0);
  send_count_displ_.assign(world_, 0), send_seg_displ_.assign(world_, 0);
  count_buf_.clear(), seg_buf_.clear();
  for (int c = 0; c < compositors_; ++c) {
    const int dest = projectors_ + c;
    send_count_displ_[dest] = static_cast<int>(count_buf_.size());
    send_seg_displ_[dest] = static_cast<int>(seg_buf_.size());
    for (int t : tiles_of_[c]) {
      for (std::size_t k = layout_.tile_begin(t); k < layout_.tile_end(t); ++k)
        count_buf_.push_back(static_cast<uint32_t>(lists.list_size(k)));
      const uint64_t a = lists.offsets[layout_.tile_begin(t)], b = lists.offsets[layout_.tile_end(t)];
      if (seg_buf_.size() + (b - a) > static_cast<std::size_t>(INT_MAX))
        throw Error("a compositor's share of one projection rank exceeds 2^31 segments; use more compositors or ranks");
      seg_buf_.insert(seg_buf_.end(), lists.segments.begin() + a, lists.segments.begin() + b);
    }
    send_counts_[dest] = static_cast<int>(count_buf_.size()) - send_count_displ_[dest];
    send_segs_[dest] = static_cast<int>(seg_buf_.size()) - send_seg_displ_[dest];
  }
}

void TileExchange::exchange(int compositor) {
  // A rank that packed nothing (a compositor) sends nothing.
  send_counts_.resize(world_, 0), send_segs_.resize(world_, 0);
  send_count_displ_.resize(world_, 0), send_seg_displ_.resize(world_, 0);
  recv_counts_.assign(world_, 0), recv_count_displ_.assign(world_, 0);
  recv_segs_.assign(world_, 0), recv_seg_displ_.assign(world_, 0);
  if (compositor >= 0)
    for (int p = 0; p < projectors_; ++p) recv_counts_[p] = static_cast<int>(pixels_of(compositor));
  for (int r = 1; r < world_; ++r) recv_count_displ_[r] = recv_count_displ_[r - 1] + recv_counts_[r - 1];
  counts_in_.assign(static_cast<std::size_t>(recv_count_displ_.back() + recv_counts_.back()), 0);
  MPI_Alltoallv(count_buf_.data(), send_counts_.data(), send_count_displ_.data(), MPI_UINT32_T, counts_in_.data(),
                recv_counts_.data(), recv_count_displ_.data(), MPI_UINT32_T, MPI_COMM_WORLD);
  for (int r = 0; r < world_; ++r) {
    uint64_t n = 0;
    for (int k = 0; k < recv_counts_[r]; ++k) n += counts_in_[recv_count_displ_[r] + k];
    if (n > static_cast<uint64_t>(INT_MAX)) throw Error("a projection rank's share exceeds 2^31 segments");
    recv_segs_[r] = static_cast<int>(n);
    if (r > 0) recv_seg_displ_[r] = recv_seg_displ_[r - 1] + recv_segs_[r - 1];
  }
  segs_in_.resize(static_cast<std::size_t>(recv_seg_displ_.back()) + recv_segs_.back());
  MPI_Alltoallv(seg_buf_.data(), send_segs_.data(), send_seg_displ_.data(), segment_type_, segs_in_.data(), recv_segs_.data(),
                recv_seg_displ_.data(), segment_type_, MPI_COMM_WORLD);
  count_buf_ = {};
  seg_buf_ = {};
}

SegmentLists TileExchange::build(int compositor) {
  std::vector<uint32_t> totals(layout_.pixel_count(), 0);
  for (int p = 0; p < projectors_; ++p) {
    std::size_t k = recv_count_displ_[p];
    for (int t : tiles_of_[compositor])
      for (std::size_t list = layout_.tile_begin(t); list < layout_.tile_end(t); ++list) totals[list] += counts_in_[k++];
  }
  SegmentLists lists;
  lists.allocate(layout_, totals);
  std::vector<uint64_t> cursor(lists.offsets.begin(), lists.offsets.end() - 1);
  for (int p = 0; p < projectors_; ++p) {
    std::size_t k = recv_count_displ_[p];
    const Segment* in = segs_in_.data() + recv_seg_displ_[p];
    for (int t : tiles_of_[compositor])
      for (std::size_t list = layout_.tile_begin(t); list < layout_.tile_end(t); ++list) {
        const uint32_t n = counts_in_[k++];
        std::copy(in, in + n, lists.segments.begin() + cursor[list]);
        cursor[list] += n;
        in += n;
      }
  }
  segs_in_ = {};
  return lists;
}

}  // namespace strata
