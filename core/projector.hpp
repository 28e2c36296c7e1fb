#pragma once
#include <nlohmann/json.hpp>

#include "camera.hpp"
#include "mesh.hpp"
#include "registry.hpp"
#include "segment_lists.hpp"

namespace strata {

// Turns a mesh into per-pixel ray-segment lists (the paper's object-space stage): one segment per
// covered pixel per cell, in incoming (cell) order within each list, lists grouped by tile.
class Projector {
 public:
  static constexpr const char* kind = "projector";
  virtual ~Projector() = default;
  virtual SegmentLists project(const Mesh& mesh, const Camera& camera, const TileLayout& layout) = 0;
  // Module-specific figures for the run record (e.g. threads used).
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
};

using ProjectorRegistry = Registry<Projector>;

}  // namespace strata
