#pragma once
// The cell driver every CPU projector module is: cells visited in the configured order, binned and
// projected count-then-fill by project_cells (projection_driver.hpp), one kernel call per cell and bin.
// A projector is a cell kernel plus one registration line.
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.hpp"
#include "core/mesh/mesh.hpp"
#include "core/module_params.hpp"
#include "core/projector.hpp"
#include "core/tile_layout.hpp"
#include "projectors/cell_order.hpp"
#include "projectors/projection_driver.hpp"

namespace strata {

// Per-thread scratch: the paper's buffer B of back fragments (z, s), with the front fragments (zf, sf) and
// the list of each pixel, packed: a cell's covered pixels row after row, so that the combining steps are
// full however short its rows are.
struct FillBuffer {
  std::vector<double> z, zf;
  std::vector<float> s, sf;
  std::vector<uint32_t> list;
  void reserve(std::size_t n) {
    if (z.size() < n) z.resize(n), zf.resize(n), s.resize(n), sf.resize(n), list.resize(n);
  }
};

// Row r's list index of pixel i is row_base[r·tiles_x + tile column of i] + i (lists are stored tile by
// tile, row-major within a tile).
struct ListMap {
  std::vector<int64_t> row_base;
  std::vector<int> tile_col, tile_x_end;
  int tiles_x = 1;

  explicit ListMap(const TileLayout& layout) : tiles_x(layout.tiles_x()) {
    tile_col.resize(layout.width());
    for (int i = 0; i < layout.width(); ++i) tile_col[i] = layout.tile_of(i, 0) % layout.tiles_x();
    tile_x_end.resize(tiles_x);
    for (int tx = 0; tx < tiles_x; ++tx) tile_x_end[tx] = layout.tile(tx).x1;
    row_base.resize(static_cast<std::size_t>(layout.height()) * tiles_x);
    for (int j = 0; j < layout.height(); ++j)
      for (int tx = 0; tx < tiles_x; ++tx) {
        const int t = layout.tile_of(0, j) / tiles_x * tiles_x + tx;
        const TileRect r = layout.tile(t);
        row_base[static_cast<std::size_t>(j) * tiles_x + tx] =
            static_cast<int64_t>(layout.tile_begin(t)) + static_cast<int64_t>(j - r.y0) * r.width() - r.x0;
      }
  }
  // One past the last pixel column of the tile holding column i.
  int tile_end(int i) const { return tile_x_end[tile_col[i]]; }
  std::size_t list(int i, int j) const {
    return static_cast<std::size_t>(row_base[static_cast<std::size_t>(j) * tiles_x + tile_col[i]] + i);
  }
};

// A projector module around a cell kernel: Kernel::project(mesh, screen, camera, lists, buffer, cell, clip,
// emit) rasterises one cell clipped to one bin; Kernel::lanes (pixels per step), where a kernel has
// lanes, goes into the run record.
template <class Kernel>
class CellProjector final : public Projector {
 public:
  explicit CellProjector(const ModuleParams& p) : settings_(p) {}

  SegmentLists project(const Mesh& mesh, const Camera& camera, const TileLayout& layout) override {
    const std::vector<uint32_t> order = cell_order(mesh, camera, settings_.order, settings_.threads);
    screen_positions(mesh, camera, settings_.threads, kept_.screen);
    const ScreenVertices& screen = kept_.screen;
    const ListMap lists(layout);
    return project_cells(mesh, screen, camera, order, layout, settings_.threads, settings_.bin, stats_, std::move(spare_), kept_,
                         [&](std::size_t c, const Clip& clip, const auto& emit) {
                           thread_local FillBuffer buffer;
                           Kernel::project(mesh, screen, camera, lists, buffer, c, clip, emit);
                         });
  }

  nlohmann::json report() const override {
    nlohmann::json j = stats_.to_json();
    j["order"] = to_string(settings_.order);
    if constexpr (requires { Kernel::lanes; }) j["lanes"] = Kernel::lanes;
    return j;
  }

 private:
  ProjectorSettings settings_;
  ProjectionStats stats_;
  ProjectionBuffers kept_;
};

}  // namespace strata
