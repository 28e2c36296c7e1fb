#include "core/distributed/tile_exchange.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <csignal>

#include "core/error.hpp"
#include "core/memory.hpp"

namespace strata {

namespace {

constexpr int kOffsetsTag = 1, kSegmentsTag = 2;
// Between tests of unfinished transfers: short against a frame, long enough that an idle exchange thread
// costs the rank's own threads nothing to speak of.
constexpr auto kPoll = std::chrono::milliseconds(1);

// A kept buffer to n elements; growing leaves room, since successive frames of an orbit differ a little
// and each reallocation faults every page in again.
template <class Vector>
void grow(Vector& v, std::size_t n, const std::string& what) {
  if (n > v.capacity()) {
    const std::size_t want = n + n / 16;
    allocating(what, static_cast<uint64_t>(want) * sizeof(typename Vector::value_type), [&] { v.reserve(want); });
  }
  v.resize(n);
}

}  // namespace

TileExchange::TileExchange(const TileLayout& layout, const Options& options, std::function<double()> clock,
                           std::function<void(const std::string&)> fail)
    : layout_(layout), o_(options), clock_(std::move(clock)), fail_(std::move(fail)) {
  if (o_.part_segments == 0 || o_.part_segments > static_cast<uint64_t>(INT_MAX))
    throw Error("parallel.part_segments must lie in 1..2^31-1");
  if (static_cast<uint64_t>(layout.pixel_count()) >= static_cast<uint64_t>(INT_MAX))
    throw Error("an image of 2^31 pixels or more cannot be exchanged (one MPI count per share's offsets)");
  transfer_.assign(static_cast<std::size_t>(o_.frames), {0.0, 0.0});
  // Its own communicator, so that nothing else the ranks say to one another can match its messages.
  MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
  MPI_Type_contiguous(4, MPI_FLOAT, &segment_type_);
  MPI_Type_commit(&segment_type_);
  const bool projector = o_.rank < o_.projectors;
  if (!projector)
    for (Slot& s : slots_) s.offsets.resize(o_.projectors), s.segments.resize(o_.projectors), s.shares.set_threads(o_.gather_threads);
  thread_ = std::thread([this, projector] {
    try {
      projector ? project_side() : composite_side();
    } catch (const std::exception& e) {
      fail_(e.what());
    }
  });
}

TileExchange::~TileExchange() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
  MPI_Type_free(&segment_type_);
  MPI_Comm_free(&comm_);
}

void TileExchange::drive(std::vector<MPI_Request>& requests, int first_part) {
  for (;;) {
    if (o_.die_mid_exchange && first_part >= 0) {
      int done = 0;
      MPI_Test(&requests[first_part], &done, MPI_STATUS_IGNORE);
      if (done) std::raise(SIGKILL);
    }
    int done = 0;
    MPI_Testall(static_cast<int>(requests.size()), requests.data(), &done, MPI_STATUSES_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(kPoll);
  }
}

void TileExchange::send(int f, SegmentLists&& lists) {
  {
    std::lock_guard lock(mutex_);
    sending_ = std::move(lists);
    to_send_ = f;
  }
  changed_.notify_all();
}

SegmentLists TileExchange::sent(int f) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return sent_ >= f; });
  return std::move(sending_);
}

void TileExchange::project_side() {
  for (;;) {
    int f = -1;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return stop_ || to_send_ >= 0; });
      if (to_send_ < 0) return;
      f = to_send_;
    }
    // Only this thread touches sending_ until sent_ says f is done.
    const SegmentLists& lists = sending_;
    const double start = clock_();
    std::vector<MPI_Request> requests;
    int first_part = -1;
    for (int c = 0; c < o_.compositors; ++c) {
      const int dest = o_.projectors + c;
      const std::size_t b = layout_.group_begin(c), e = layout_.group_end(c);
      requests.emplace_back();
      MPI_Isend(lists.offsets.data() + b, static_cast<int>(e - b + 1), MPI_UINT64_T, dest, kOffsetsTag, comm_, &requests.back());
      for (uint64_t at = lists.offsets[b]; at < lists.offsets[e]; at += o_.part_segments) {
        const uint64_t n = std::min(o_.part_segments, lists.offsets[e] - at);
        if (first_part < 0) first_part = static_cast<int>(requests.size());
        requests.emplace_back();
        MPI_Isend(lists.segments.data() + at, static_cast<int>(n), segment_type_, dest, kSegmentsTag, comm_, &requests.back());
      }
    }
    drive(requests, first_part);
    transfer_[f] = {clock_() - start, clock_()};
    {
      std::lock_guard lock(mutex_);
      to_send_ = -1;
      sent_ = f;
    }
    changed_.notify_all();
  }
}

void TileExchange::composite_side() {
  const int c = o_.rank - o_.projectors;
  const std::size_t pixels = pixels_of(c);
  for (int f = 0; f < o_.frames; ++f) {
    Slot& slot = slots_[f % 2];
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return stop_ || !slot.busy; });
      if (stop_) return;
    }
    const double start = clock_();
    std::vector<MPI_Request> requests(o_.projectors);
    for (int p = 0; p < o_.projectors; ++p) {
      grow(slot.offsets[p], pixels + 1, "the list offsets of a received share");
      MPI_Irecv(slot.offsets[p].data(), static_cast<int>(pixels + 1), MPI_UINT64_T, p, kOffsetsTag, comm_, &requests[p]);
    }
    drive(requests, -1);
    requests.clear();
    int first_part = -1;
    for (int p = 0; p < o_.projectors; ++p) {
      const uint64_t n = slot.offsets[p].back() - slot.offsets[p].front();
      grow(slot.segments[p], n,
           "a received share of " + std::to_string(n) + " segments (" + format_bytes(n * sizeof(Segment)) + ")");
      for (uint64_t at = 0; at < n; at += o_.part_segments) {
        if (first_part < 0) first_part = static_cast<int>(requests.size());
        requests.emplace_back();
        MPI_Irecv(slot.segments[p].data() + at, static_cast<int>(std::min(o_.part_segments, n - at)), segment_type_, p, kSegmentsTag,
                  comm_, &requests.back());
      }
    }
    drive(requests, first_part);
    transfer_[f] = {clock_() - start, clock_()};
    {
      std::lock_guard lock(mutex_);
      slot.frame = f;
      slot.busy = true;
    }
    changed_.notify_all();
  }
}

void TileExchange::wait_received(int f) {
  Slot& slot = slots_[f % 2];
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return slot.busy && slot.frame == f; });
}

const ListGather& TileExchange::shares(int f, SegmentLists& lists) {
  Slot& slot = slots_[f % 2];
  const int c = o_.rank - o_.projectors;
  std::vector<ListShare> shares(o_.projectors);
  for (int p = 0; p < o_.projectors; ++p) shares[p] = {slot.offsets[p].data(), slot.segments[p].data()};
  slot.shares.assign(lists, layout_, layout_.group_begin(c), layout_.group_end(c), std::move(shares));
  return slot.shares;
}

void TileExchange::release(int f) {
  {
    std::lock_guard lock(mutex_);
    slots_[f % 2].busy = false;
  }
  changed_.notify_all();
}

}  // namespace strata
