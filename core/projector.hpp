#pragma once
#include <nlohmann/json.hpp>

#include "core/camera.hpp"
#include "core/mesh/mesh.hpp"
#include "core/registry.hpp"
#include "core/segment_lists.hpp"

namespace strata {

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

 protected:
  SegmentLists spare_;
};

using ProjectorRegistry = Registry<Projector>;

}  // namespace strata
