#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <mpi.h>

#include "core/segment.hpp"
#include "core/segment_lists.hpp"
#include "core/tile_layout.hpp"

namespace strata {

// The paper's redistribution (§3): every projection rank sends each compositor the lists of the tiles the
// layout deals it; each compositor rebuilds its tiles' lists, a pixel's list being the N projection ranks'
// lists in rank order, so that its lists (and so its image) equal the single process's. Ranks
// 0..projectors−1 project, the next `compositors` ranks composite. One frame at a time: pack, exchange,
// build.
class TileExchange {
 public:
  TileExchange(const TileLayout& layout, int projectors, int compositors);
  ~TileExchange();
  TileExchange(const TileExchange&) = delete;
  TileExchange& operator=(const TileExchange&) = delete;

  // A projection rank: its frame's lists, copied compositor by compositor into the send buffers. Throws
  // Error when one compositor's share exceeds what one MPI count can say (2^31 segments).
  void pack(const SegmentLists& lists);
  // Every rank together: counts per pixel, then the segments. `compositor`: this rank's compositor index,
  // or −1. Throws Error when a received share exceeds 2^31 segments.
  void exchange(int compositor);
  // Compositor `compositor`: the received shares as its tiles' lists (the other tiles' lists empty).
  SegmentLists build(int compositor);

  const std::vector<int>& tiles_of(int compositor) const { return tiles_of_[compositor]; }
  std::size_t pixels_of(int compositor) const;

 private:
  const TileLayout& layout_;
  int projectors_, compositors_, world_;
  std::vector<std::vector<int>> tiles_of_;
  MPI_Datatype segment_type_;
  // Per world rank: counts (lists, segments) and displacements of what goes out and what came in.
  std::vector<int> send_counts_, send_count_displ_, send_segs_, send_seg_displ_;
  std::vector<int> recv_counts_, recv_count_displ_, recv_segs_, recv_seg_displ_;
  std::vector<uint32_t> count_buf_, counts_in_;
  std::vector<Segment> seg_buf_, segs_in_;
};

}  // namespace strata
