#pragma once
#include <nlohmann/json.hpp>

#include "core/camera.hpp"
#include "core/mesh/mesh.hpp"
#include "core/registry.hpp"
#include "core/segment_lists.hpp"

namespace strata {

struct Batch;
class DeviceLists;

// What the device counted of a frame, without its lists' sizes: each of the layout's rows' first segment
// (rows() order, then the total), which batches are planned from, each row's longest list, and the run
// record's statistics.
struct DeviceFrameShape {
  std::vector<uint64_t> row_starts;
  std::vector<uint32_t> row_longest;
  ListStats stats;
};

// A projector whose lists can stay on the Vulkan device (the `vulkan` projector), for a frame sorted and
// composited there: the frame counted first, then each batch's segments written straight into the
// device lists the sorter and compositor read, so that no segment crosses to the host, and no list size
// unless a module reads them.
class DeviceProjection {
 public:
  virtual ~DeviceProjection() = default;
  // The frame's projection starts here: its lists counted on the device. Where `arrival_order_read` is
  // false (the sorter's reads_arrival_order()), the frame's lists may come in whatever order the device
  // writes them, if the projector is set to spare that work. Kept (its memory reused) until the next count().
  virtual const DeviceFrameShape& count(const Mesh& mesh, const Camera& camera, const TileLayout& layout, bool arrival_order_read) = 0;
  // Segments per list, in list order (the layout's), of the frame count() began, brought to the host
  // (once a frame); kept like count()'s.
  virtual const std::vector<uint32_t>& list_sizes() = 0;
  // The batch's offsets and segments into `out` (reserved for the batch, nothing written: the offsets
  // come from the counts on the device), for the frame count() last began; each list in incoming order as
  // project() would give them, unless count() was told the order is not read. The batch's host lists, where
  // it has them, hold offsets only.
  virtual void fill(const Batch& batch, DeviceLists& out) = 0;
  // The most segments a batch may hold, leaving room for the projector's own buffers beside `out`'s.
  virtual uint64_t max_batch_segments() const = 0;
};

// Turns a mesh into per-pixel ray-segment lists (the paper's object-space stage): one segment per
// covered pixel per cell, in incoming (cell) order within each list, lists grouped by tile.
class Projector {
 public:
  static constexpr const char* kind = "projector";
  virtual ~Projector() = default;
  virtual SegmentLists project(const Mesh& mesh, const Camera& camera, const TileLayout& layout) = 0;
  // Hands a frame's lists back once they are no longer needed: the next frame reuses their memory rather
  // than faulting in fresh pages, which on a virtual machine costs as much as writing the segments.
  virtual void recycle(SegmentLists&& lists) { spare_ = std::move(lists); }
  // Module-specific figures for the run record (e.g. threads used).
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
  // Where the projector can keep its lists on the device; null for a CPU projector.
  virtual DeviceProjection* on_device() { return nullptr; }

 protected:
  SegmentLists spare_;
};

using ProjectorRegistry = Registry<Projector>;

}  // namespace strata
