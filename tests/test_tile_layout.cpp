#include <gtest/gtest.h>

#include <set>

#include "core/segment_lists.hpp"
#include "core/tile_layout.hpp"

namespace strata {
namespace {

TEST(TileLayout, EveryRunOfPTilesIsAPermutation) {
  for (int p : {1, 2, 3, 5}) {
    const TileLayout l(100, 70, 7, 4, p, 42);
    std::vector<int> per(p, 0);
    for (int start = 0; start < l.tile_count(); start += p) {
      std::set<int> seen;
      for (int k = start; k < std::min(start + p, l.tile_count()); ++k) {
        ASSERT_GE(l.owner(k), 0);
        ASSERT_LT(l.owner(k), p);
        seen.insert(l.owner(k));
        ++per[l.owner(k)];
      }
      EXPECT_EQ(seen.size(), static_cast<std::size_t>(std::min(p, l.tile_count() - start)));
    }
    // Every tile owned by exactly one compositor.
    std::size_t total = 0;
    for (int c = 0; c < p; ++c) total += l.tiles_of(c).size();
    EXPECT_EQ(total, static_cast<std::size_t>(l.tile_count()));
  }
}

TEST(TileLayout, SameSeedSameLayoutOtherSeedOther) {
  const TileLayout a(64, 64, 8, 8, 4, 9), b(64, 64, 8, 8, 4, 9), c(64, 64, 8, 8, 4, 10);
  bool differs = false;
  for (int t = 0; t < a.tile_count(); ++t) {
    EXPECT_EQ(a.owner(t), b.owner(t));
    differs |= a.owner(t) != c.owner(t);
  }
  EXPECT_TRUE(differs);
}

TEST(TileLayout, ListOrderIsABijectionWithContiguousTiles) {
  const TileLayout l(37, 23, 5, 3);
  std::vector<int> hit(l.pixel_count(), 0);
  for (int y = 0; y < l.height(); ++y)
    for (int x = 0; x < l.width(); ++x) {
      const std::size_t k = l.list_index(x, y);
      ASSERT_LT(k, l.pixel_count());
      ++hit[k];
      const int t = l.tile_of(x, y);
      EXPECT_GE(k, l.tile_begin(t));
      EXPECT_LT(k, l.tile_end(t));
      const TileRect r = l.tile(t);
      EXPECT_TRUE(x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1);
    }
  for (int h : hit) EXPECT_EQ(h, 1);
  // Sizes differ by at most one pixel when the counts do not divide the image.
  for (int t = 0; t < l.tile_count(); ++t) {
    EXPECT_TRUE(l.tile(t).width() == 7 || l.tile(t).width() == 8);
    EXPECT_TRUE(l.tile(t).height() == 7 || l.tile(t).height() == 8);
  }
}

// Lists are stored owner by owner: compositor c's tiles, in tile order, fill [group_begin(c), group_end(c)),
// each tile row-major inside; with one compositor that is row-major over tiles. The expected start of
// every tile is summed here from the tile sizes and owners alone.
TEST(TileLayout, ListsAreGroupedByOwner) {
  for (int p : {1, 2, 3, 7}) {
    const TileLayout l(53, 31, 5, 4, p, 3);
    std::size_t next = 0;
    std::vector<std::size_t> begin(l.tile_count());
    for (int c = 0; c < p; ++c) {
      EXPECT_EQ(l.group_begin(c), next);
      for (int t = 0; t < l.tile_count(); ++t)
        if (l.owner(t) == c) begin[t] = next, next += l.tile(t).pixels();
      EXPECT_EQ(l.group_end(c), next);
    }
    EXPECT_EQ(next, l.pixel_count());
    std::size_t rows = 0;
    for (int k = 0; k < l.tile_count(); ++k) {
      const int t = l.tile_in_order(k);
      EXPECT_EQ(l.tile_begin(t), begin[t]);
      EXPECT_EQ(l.tile_end(t), begin[t] + l.tile(t).pixels());
      // Its rows follow one another in rows(), each at its place in list order.
      EXPECT_EQ(l.tile_first_row(t), rows);
      for (int y = l.tile(t).y0; y < l.tile(t).y1; ++y, ++rows) {
        const TileRow& r = l.rows()[rows];
        EXPECT_EQ(r.tile, t);
        EXPECT_EQ(r.y, y);
        EXPECT_EQ(r.list_begin, begin[t] + static_cast<std::size_t>(y - l.tile(t).y0) * l.tile(t).width());
      }
    }
    EXPECT_EQ(rows, l.rows().size());
    for (int y = 0; y < l.height(); ++y)
      for (int x = 0; x < l.width(); ++x) {
        const TileRect r = l.tile(l.tile_of(x, y));
        const std::size_t k = begin[l.tile_of(x, y)] + static_cast<std::size_t>(y - r.y0) * r.width() + (x - r.x0);
        ASSERT_EQ(l.list_index(x, y), k);
        ASSERT_EQ(l.pixel_of(k), std::make_pair(x, y));
      }
    if (p == 1) {
      for (int t = 0; t < l.tile_count(); ++t) EXPECT_EQ(l.tile_in_order(t), t);
    }
  }
}

TEST(TileLayout, RefusesBadCounts) {
  EXPECT_THROW(TileLayout(10, 10, 0, 1), std::exception);
  EXPECT_THROW(TileLayout(10, 10, 11, 1), std::exception);
  EXPECT_THROW(TileLayout(10, 10, 2, 2, 0), std::exception);
}

// The threaded allocate (chunks of 2^16 lists summed apart, then offset) against a running sum, over
// several chunks and a ragged last one, reusing a spare larger or smaller than the new frame.
TEST(SegmentLists, ThreadedAllocateGivesTheRunningSums) {
  const TileLayout layout(700, 300, 3, 2);
  std::vector<uint32_t> counts(layout.pixel_count());
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = static_cast<uint32_t>(i * 2654435761u) >> 27;
  std::vector<uint64_t> expected(counts.size() + 1, 0);
  for (std::size_t i = 0; i < counts.size(); ++i) expected[i + 1] = expected[i] + counts[i];
  for (int threads : {1, 2, 3}) {
    for (std::size_t spare_size : {std::size_t{0}, std::size_t{10}, std::size_t{5000000}}) {
      SegmentLists spare;
      spare.offsets.assign(spare_size, 7);
      spare.segments.resize(spare_size);
      SegmentLists lists;
      lists.allocate(layout, counts, std::move(spare), threads);
      EXPECT_EQ(lists.offsets, expected) << threads << " threads";
      EXPECT_EQ(lists.segments.size(), expected.back());
    }
  }
  SegmentLists lists;
  EXPECT_THROW(lists.allocate(layout, std::span<const uint32_t>(counts).first(10), SegmentLists{}, 2), std::exception);
}

}  // namespace
}  // namespace strata

#include "core/batch.hpp"
#include "core/error.hpp"

namespace strata {
namespace {

TEST(Batches, CoverEveryRowOnceWithinTheLimit) {
  // One compositor, and three (lists grouped by owner, so tiles are not in index order).
  for (int p : {1, 3}) {
    const TileLayout layout(30, 20, 3, 2, p, 4);
    std::vector<uint32_t> counts(layout.pixel_count());
    for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = static_cast<uint32_t>((i * 7) % 13);
    SegmentLists lists;
    lists.allocate(layout, counts);
    for (uint64_t limit : {uint64_t{200}, uint64_t{1000}, uint64_t{5000}, UINT64_MAX}) {
      const auto batches = plan_batches(lists, limit);
      std::size_t next_list = 0, rows = 0;
      for (const Batch& b : batches) {
        EXPECT_EQ(b.list_begin, next_list);
        EXPECT_LE(b.segment_count(), limit);
        EXPECT_EQ(b.segment_begin, lists.offsets[b.list_begin]);
        EXPECT_EQ(b.segment_end, lists.offsets[b.list_end]);
        // The batch's rows are its lists, one after another.
        std::size_t at = b.list_begin;
        for (const TileRow& r : b.rows) {
          EXPECT_EQ(r.list_begin, at);
          at += static_cast<std::size_t>(r.width);
        }
        EXPECT_EQ(at, b.list_end);
        next_list = b.list_end;
        rows += b.rows.size();
      }
      EXPECT_EQ(next_list, lists.list_count());
      EXPECT_EQ(rows, layout.rows().size());
      if (limit == UINT64_MAX) {
        EXPECT_EQ(batches.size(), 1u);
      }
    }
  }
  const TileLayout layout(30, 20, 3, 2);
  std::vector<uint32_t> counts(layout.pixel_count());
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = static_cast<uint32_t>((i * 7) % 13);
  SegmentLists lists;
  lists.allocate(layout, counts);
  // One tile row of 10 lists holds up to 120 segments: a limit below that cannot be met.
  EXPECT_THROW(plan_batches(lists, 50), Error);
}

// Batches planned from each row's first segment alone (a frame whose list sizes stayed on the device) are
// those planned from every list's offset, with no host lists; the rows' starts summed here from the counts.
TEST(Batches, FromTheRowsStartsAreThoseFromTheOffsets) {
  for (int p : {1, 3}) {
    const TileLayout layout(30, 20, 3, 2, p, 4);
    std::vector<uint32_t> counts(layout.pixel_count());
    for (std::size_t i = 0; i < counts.size(); ++i) counts[i] = static_cast<uint32_t>((i * 11) % 17);
    SegmentLists lists;
    lists.allocate(layout, counts);
    std::vector<uint64_t> starts;
    uint64_t total = 0;
    for (const TileRow& r : layout.rows()) {
      starts.push_back(total);
      for (int x = 0; x < r.width; ++x) total += counts[r.list_begin + static_cast<std::size_t>(x)];
    }
    starts.push_back(total);
    for (uint64_t limit : {uint64_t{200}, uint64_t{1000}, uint64_t{5000}, UINT64_MAX}) {
      const auto from_offsets = plan_batches(lists, limit), from_rows = plan_batches(layout, starts, limit);
      ASSERT_EQ(from_offsets.size(), from_rows.size()) << "limit " << limit;
      for (std::size_t k = 0; k < from_rows.size(); ++k) {
        const Batch &a = from_offsets[k], &b = from_rows[k];
        EXPECT_EQ(b.lists, nullptr);
        EXPECT_EQ(a.rows.data() - lists.layout.rows().data(), b.rows.data() - layout.rows().data());
        EXPECT_EQ(a.rows.size(), b.rows.size());
        EXPECT_EQ(a.list_begin, b.list_begin);
        EXPECT_EQ(a.list_end, b.list_end);
        EXPECT_EQ(a.segment_begin, b.segment_begin);
        EXPECT_EQ(a.segment_end, b.segment_end);
      }
    }
    EXPECT_THROW(plan_batches(layout, std::span(starts).first(starts.size() - 1), 1000), Error);
  }
}

}  // namespace
}  // namespace strata

#include <cmath>
#include <limits>

#include "core/pipeline/image_stage.hpp"

namespace strata {
namespace {

// A frame's image is assembled in the memory of an image handed back (Pipeline::recycle), so every pixel
// must be written: none of an image full of NaN survives, and each pixel is its list's colour by
// list_index, for tilings that do and do not divide the image, with several compositors' owners.
TEST(AssembleImage, WritesEveryPixelOfAReusedImage) {
  struct Case {
    int width, height, tiles_x, tiles_y, compositors;
  };
  for (const Case c : {Case{37, 23, 4, 3, 1}, Case{64, 64, 1, 1, 1}, Case{10, 7, 3, 5, 2}, Case{33, 17, 5, 2, 3}}) {
    const TileLayout layout(c.width, c.height, c.tiles_x, c.tiles_y, c.compositors, 7);
    std::vector<glm::vec4> rgba(layout.pixel_count());
    for (std::size_t k = 0; k < rgba.size(); ++k) rgba[k] = glm::vec4(float(k), 1.0f, 2.0f, 3.0f);
    Image reused(c.width, c.height);
    for (glm::vec4& p : reused.pixels) p = glm::vec4(std::numeric_limits<float>::quiet_NaN());
    assemble_image(layout, rgba, reused);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) EXPECT_EQ(reused.at(x, y).x, float(layout.list_index(x, y))) << x << ", " << y;
    // An image whose pixels were moved away keeps its size but has no memory: it gets fresh pixels.
    Image husk = std::move(reused);
    assemble_image(layout, rgba, reused);
    EXPECT_EQ(reused.pixels, husk.pixels);
  }
}

}  // namespace
}  // namespace strata
