#pragma once
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace strata {

struct TileRect {
  int x0, y0, x1, y1;  // pixel bounds, half-open
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  std::size_t pixels() const { return static_cast<std::size_t>(width()) * height(); }
};

// One scanline of one tile: the unit the paper's bitonic sort works on (§4.3).
struct TileRow {
  int tile, y;
  std::size_t list_begin;  // first list of the row, in list order
  int width;
};

// The paper's nW×nH image tiling (§3) dealt to P compositors: tiles are scanned row by row, and each run
// of P tiles is given a seeded random permutation of 0..P−1. It also fixes the order in which per-pixel
// lists are stored: owner by owner (compositor 0's tiles, then compositor 1's, ...), each owner's tiles
// row-major over tiles, row-major inside a tile. So a tile's lists are contiguous, and so are all the lists
// one compositor owns: a projection rank's share for it is one range of its lists, sent as it lies (with
// one compositor the order is plain row-major over tiles). Tile edges are at floor(k·W/nW), so sizes
// differ by at most one pixel when nW ∤ W.
class TileLayout {
 public:
  TileLayout() = default;
  // Throws Error when the counts are not in 1..W (1..H).
  TileLayout(int width, int height, int tiles_x, int tiles_y, int compositors = 1, uint64_t seed = 1);

  int width() const { return width_; }
  int height() const { return height_; }
  int tiles_x() const { return tiles_x_; }
  int tiles_y() const { return tiles_y_; }
  int tile_count() const { return tiles_x_ * tiles_y_; }
  int compositors() const { return compositors_; }
  uint64_t seed() const { return seed_; }
  std::size_t pixel_count() const { return static_cast<std::size_t>(width_) * height_; }

  TileRect tile(int t) const;
  int owner(int t) const { return owner_[t]; }
  std::vector<int> tiles_of(int compositor) const;
  // Index of tile t's first pixel in list order.
  std::size_t tile_begin(int t) const { return tile_begin_[t]; }
  std::size_t tile_end(int t) const { return tile_begin_[t] + tile(t).pixels(); }
  // The k-th tile in list order.
  int tile_in_order(int k) const { return order_[k]; }
  // The lists compositor c owns: [group_begin(c), group_end(c)) in list order.
  std::size_t group_begin(int c) const { return group_begin_[c]; }
  std::size_t group_end(int c) const { return group_begin_[c + 1]; }
  // Position of pixel (x, y) in list order.
  std::size_t list_index(int x, int y) const;
  int tile_of(int x, int y) const { return tile_row_[y] * tiles_x_ + tile_col_[x]; }
  // Pixel (x, y) of the list at position `list` in list order.
  std::pair<int, int> pixel_of(std::size_t list) const;
  // Every tile row, in list order (tile by tile, top to bottom).
  const std::vector<TileRow>& rows() const { return rows_; }
  // Index in rows() of tile t's first row (its rows follow it, tile(t).height() of them).
  std::size_t tile_first_row(int t) const { return tile_first_row_[t]; }

 private:
  int width_ = 0, height_ = 0, tiles_x_ = 1, tiles_y_ = 1, compositors_ = 1;
  uint64_t seed_ = 1;
  std::vector<int> x_edges_, y_edges_;   // tiles_x + 1, tiles_y + 1 pixel edges
  std::vector<int> tile_col_, tile_row_;  // per pixel column / row
  std::vector<int> owner_;
  std::vector<int> order_;                // tiles in list order
  std::vector<std::size_t> tile_begin_;   // per tile
  std::vector<std::size_t> order_begin_;  // tile_count + 1: the first list of the k-th tile in list order
  std::vector<std::size_t> group_begin_;  // compositors + 1
  std::vector<TileRow> rows_;
  std::vector<std::size_t> tile_first_row_;  // per tile
};

}  // namespace strata
