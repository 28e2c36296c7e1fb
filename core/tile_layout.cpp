#include "core/tile_layout.hpp"

#include <algorithm>
#include <numeric>
#include <random>
#include <string>

#include "core/error.hpp"

namespace strata {

TileLayout::TileLayout(int width, int height, int tiles_x, int tiles_y, int compositors, uint64_t seed)
    : width_(width), height_(height), tiles_x_(tiles_x), tiles_y_(tiles_y), compositors_(compositors), seed_(seed) {
  if (width <= 0 || height <= 0) throw Error("image size must be positive");
  if (tiles_x < 1 || tiles_x > width || tiles_y < 1 || tiles_y > height)
    throw Error("render.tiles = [" + std::to_string(tiles_x) + ", " + std::to_string(tiles_y) +
                "] must lie between [1, 1] and the image size [" + std::to_string(width) + ", " +
                std::to_string(height) + "]");
  if (compositors < 1) throw Error("the number of compositors must be at least 1");
  auto edges = [](int n, int size) {
    std::vector<int> e(n + 1);
    for (int k = 0; k <= n; ++k) e[k] = static_cast<int>(static_cast<int64_t>(k) * size / n);
    return e;
  };
  x_edges_ = edges(tiles_x, width);
  y_edges_ = edges(tiles_y, height);
  tile_col_.resize(width);
  tile_row_.resize(height);
  for (int t = 0; t < tiles_x; ++t) std::fill(tile_col_.begin() + x_edges_[t], tile_col_.begin() + x_edges_[t + 1], t);
  for (int t = 0; t < tiles_y; ++t) std::fill(tile_row_.begin() + y_edges_[t], tile_row_.begin() + y_edges_[t + 1], t);

  const int n = tile_count();
  // std::shuffle's algorithm is unspecified across standard libraries; a hand-written Fisher–Yates on
  // mt19937_64 (whose output is specified) makes the same seed give the same layout everywhere.
  owner_.resize(n);
  std::mt19937_64 rng(seed);
  std::vector<int> perm(compositors);
  for (int start = 0; start < n; start += compositors) {
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = compositors - 1; i > 0; --i) {
      const int j = static_cast<int>(rng() % static_cast<uint64_t>(i + 1));
      std::swap(perm[i], perm[j]);
    }
    for (int k = 0; k < compositors && start + k < n; ++k) owner_[start + k] = perm[k];
  }

  order_begin_ = {0};
  group_begin_.assign(compositors + 1, 0);
  for (int c = 0; c < compositors; ++c) {
    group_begin_[c] = order_begin_.back();
    for (int t = 0; t < n; ++t)
      if (owner_[t] == c) {
        order_.push_back(t);
        order_begin_.push_back(order_begin_.back() + tile(t).pixels());
      }
  }
  group_begin_[compositors] = order_begin_.back();
  tile_begin_.resize(n);
  for (int k = 0; k < n; ++k) tile_begin_[order_[k]] = order_begin_[k];
  tile_first_row_.resize(n);
  for (int t : order_) {
    tile_first_row_[t] = rows_.size();
    const TileRect r = tile(t);
    for (int y = r.y0; y < r.y1; ++y)
      rows_.push_back({t, y, tile_begin_[t] + static_cast<std::size_t>(y - r.y0) * r.width(), r.width()});
  }
}

TileRect TileLayout::tile(int t) const {
  const int tx = t % tiles_x_, ty = t / tiles_x_;
  return {x_edges_[tx], y_edges_[ty], x_edges_[tx + 1], y_edges_[ty + 1]};
}

std::vector<int> TileLayout::tiles_of(int compositor) const {
  std::vector<int> out;
  for (int t = 0; t < tile_count(); ++t)
    if (owner_[t] == compositor) out.push_back(t);
  return out;
}

std::pair<int, int> TileLayout::pixel_of(std::size_t list) const {
  const int k = static_cast<int>(std::upper_bound(order_begin_.begin(), order_begin_.end(), list) - order_begin_.begin()) - 1;
  const int t = order_[k];
  const TileRect r = tile(t);
  const std::size_t local = list - tile_begin_[t];
  return {r.x0 + static_cast<int>(local % r.width()), r.y0 + static_cast<int>(local / r.width())};
}

std::size_t TileLayout::list_index(int x, int y) const {
  const int t = tile_of(x, y);
  const TileRect r = tile(t);
  return tile_begin_[t] + static_cast<std::size_t>(y - r.y0) * r.width() + (x - r.x0);
}

}  // namespace strata
