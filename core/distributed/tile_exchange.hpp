#pragma once
#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <mpi.h>

#include "core/buffer_allocator.hpp"
#include "core/list_shares.hpp"
#include "core/segment.hpp"
#include "core/segment_lists.hpp"
#include "core/tile_layout.hpp"

namespace strata {

// The paper's redistribution (§3) with no copy of its own, overlapped with the frames either side. The
// layout stores each compositor's lists contiguously, so a projection rank sends a compositor its share as
// it lies in the projected lists: their offsets, then their segments in parts of at most `part_segments`
// (one MPI count says at most 2^31 of anything). A compositor keeps the N shares as they arrived, and
// ListShares gathers each list's N sub-lists where the image stage first reads it. An exchange thread per
// rank posts the non-blocking transfers and drives them (OpenMPI moves data only inside MPI calls, and
// its waits spin), so a projection rank projects frame f + 1 while frame f travels, and a compositor
// receives frame f + 1 while it composites frame f. Buffers are double-buffered and kept from frame to
// frame. Ranks 0..projectors−1 project, the next `compositors` ranks composite; every rank constructs it.
class TileExchange {
 public:
  struct Options {
    int projectors = 1, compositors = 1, rank = 0, frames = 1;
    uint64_t part_segments = uint64_t{1} << 26;
    int gather_threads = 1;
    // Testing (parallel.fail_stage = "exchange"): this rank kills itself once its first part has gone.
    bool die_mid_exchange = false;
  };
  // `clock`: the run's seconds, for the transfer times. `fail`: stops the run with an error (it does not
  // return); the exchange thread calls it for what it cannot do.
  TileExchange(const TileLayout& layout, const Options& options, std::function<double()> clock,
               std::function<void(const std::string&)> fail);
  ~TileExchange();
  TileExchange(const TileExchange&) = delete;
  TileExchange& operator=(const TileExchange&) = delete;

  // A projection rank: frame f's lists to every compositor. The lists are the exchange's until sent(f).
  void send(int f, SegmentLists&& lists);
  // Waits until frame f's sends are done, and gives its lists back.
  SegmentLists sent(int f);

  // A compositor: waits until frame f's shares have arrived.
  void wait_received(int f);
  // Then `lists` takes frame f's offsets and size, its segments to be gathered from the returned shares,
  // which stay until release(f).
  const ListGather& shares(int f, SegmentLists& lists);
  void release(int f);

  // Frame f on the exchange thread, once sent(f) or wait_received(f) has returned: seconds from posting
  // its first transfer to completing its last, and when that was (the clock's time).
  double transfer_seconds(int f) const { return transfer_[f][0]; }
  double transfer_end(int f) const { return transfer_[f][1]; }

 private:
  std::size_t pixels_of(int compositor) const { return layout_.group_end(compositor) - layout_.group_begin(compositor); }
  // A compositor's receive buffers for one frame parity.
  struct Slot {
    std::vector<std::vector<uint64_t, BufferAllocator<uint64_t>>> offsets;
    std::vector<std::vector<Segment, BufferAllocator<Segment>>> segments;
    ListShares shares;
    int frame = -1;  // the frame it holds, once received
    bool busy = false;
  };

  void project_side();
  void composite_side();
  // Tests the requests until all are done, sleeping between tests; `first_part`: the request whose
  // completion kills this rank under die_mid_exchange (−1: none).
  void drive(std::vector<MPI_Request>& requests, int first_part);

  const TileLayout& layout_;
  Options o_;
  std::function<double()> clock_;
  std::function<void(const std::string&)> fail_;
  MPI_Comm comm_ = MPI_COMM_NULL;
  MPI_Datatype segment_type_;
  std::vector<std::array<double, 2>> transfer_;

  std::mutex mutex_;
  std::condition_variable changed_;
  bool stop_ = false;
  // Projection rank: the frame handed over and not yet sent (−1: none), its lists, the last frame sent.
  int to_send_ = -1, sent_ = -1;
  SegmentLists sending_;
  // Compositor: two frames' buffers.
  std::array<Slot, 2> slots_;
  std::thread thread_;
};

}  // namespace strata
