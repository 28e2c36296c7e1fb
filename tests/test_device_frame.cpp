// The whole frame on the device (ImageStage::run_on_device): with the `vulkan` projector, a device sorter
// and a device compositor, the image, the statistics and the inversions equal those of the same sorter
// and compositor fed by the `scalar` projector on the host (lists uploaded), within 1e-5; the run record
// says the lists stayed on the device, and after the first frame only the sorts' class lists and the
// camera cross to the device (the offsets are scanned there) and only the counts (or the rows' sums alone,
// where no module reads a list's size on the host) and the colours come back.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/config.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/vulkan/device_memory.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

using testing_support::vulkan;
const std::string kData = STRATA_TEST_DATA_DIR;

struct Rendered {
  FrameResult frame;
  nlohmann::json record;
};

Rendered render(const std::string& text, const std::vector<std::string>& sets, MemoryMode mode = MemoryMode::mapped) {
  toml::table t = toml::parse(text);
  for (const auto& s : sets) apply_override(t, s);
  Pipeline p(parse_scene(std::move(t), "."), &vulkan(mode));
  FrameResult f = p.render(1);
  nlohmann::json rec = p.run_record(f);
  return {std::move(f), std::move(rec)};
}

double max_difference(const Image& a, const Image& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.pixels.size(); ++k)
    for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(double(a.pixels[k][c]) - double(b.pixels[k][c])));
  return d;
}

const std::string kImage = "[image]\nwidth = 48\nheight = 40\n[render]\ntiles = [2, 2]\n";
std::vector<std::string> scenes() {
  return {"[mesh]\ngenerate = \"lattice\"\ncells = 9\nfield = \"marschner_lobb\"\n" + kImage,
          "[mesh]\npath = \"" + kData + "/elbow.vtk\"\n" + kImage};
}

class DeviceFrame : public testing_support::VulkanTest {};

TEST_F(DeviceFrame, SameImageAndStatisticsAsTheHostProjectedFrame) {
  for (const std::string sorter : {"bitonic", "chunked_bitonic", "radix", "bucketed", "kbuffer"})
    for (const std::string compositor : {"exact", "sampled"})
      for (const std::string& scene : scenes()) {
        SCOPED_TRACE(sorter + " + " + compositor + ": " + scene.substr(0, 40));
        std::vector<std::string> modules = {"render.sorter.name=\"" + sorter + "\"", "render.compositor.name=\"" + compositor + "\""};
        if (sorter == "bucketed") modules.push_back("render.sorter.placement=\"device\"");
        auto with = [&](const char* projector) {
          std::vector<std::string> s = modules;
          s.push_back(std::string("render.projector.name=\"") + projector + "\"");
          return s;
        };
        const Rendered host = render(scene, with("scalar")), device = render(scene, with("vulkan"));
        EXPECT_EQ(device.record["work"]["lists"].get<std::string>().rfind("on the device", 0), 0u) << device.record["work"]["lists"];
        EXPECT_FALSE(host.record["work"].contains("lists"));
        EXPECT_EQ(device.record["modules"]["projector"]["runs_on"], "device");
        EXPECT_EQ(host.record["modules"]["projector"]["runs_on"], "host");
        EXPECT_LE(max_difference(host.frame.image, device.frame.image), 1e-5);
        EXPECT_EQ(host.frame.stats.segments, device.frame.stats.segments);
        EXPECT_EQ(host.frame.stats.covered_pixels, device.frame.stats.covered_pixels);
        EXPECT_EQ(host.frame.stats.longest_list, device.frame.stats.longest_list);
        // The k-buffer leaves some lists out of order; the device's count of them must be the host's.
        EXPECT_EQ(host.frame.stats.inversions, device.frame.stats.inversions);
        EXPECT_GT(host.frame.stats.segments, 0u);
        // Only the k-buffer reads the order its lists arrive in; the exact sorters get them as filled.
        const auto& projection = device.record["modules"]["projector"]["report"];
        EXPECT_EQ(projection["batches_in_visiting_order"].get<uint64_t>() > 0, sorter == "kbuffer");
        EXPECT_EQ(projection["batches_in_arrival_order"].get<uint64_t>() > 0, sorter != "kbuffer");
      }
}

// An exact sorter's result is the one visibility order of the values, so lists left in the order the
// device filled them (on these scenes not the visiting order, lavapipe's included: a k-buffer fed them
// counted other inversions when tried) give every exact sorter the image of lists in visiting order, bit for bit, in both memory modes; and
// they spare the rank sort and gather, and the cells' sort by depth that `order = "centroid"` asks for.
// Truncating bitonic keeps a window of what arrived: visiting order.
TEST_F(DeviceFrame, ListsLeftAsFilledGiveEveryExactSorterTheVisitingOrdersImage) {
  const std::vector<std::vector<std::string>> sorters = {
      {"render.sorter.name=\"bitonic\""},
      {"render.sorter.name=\"chunked_bitonic\"", "render.sorter.chunk=8"},
      {"render.sorter.name=\"radix\""},
      {"render.sorter.name=\"radix\"", "render.sorter.chunk=4"},
      {"render.sorter.name=\"bucketed\"", "render.sorter.placement=\"device\""},
      {"render.sorter.name=\"radix\"", "render.projector.order=\"centroid\""}};
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged})
    for (const auto& sorter : sorters)
      for (const std::string& scene : scenes()) {
        SCOPED_TRACE(std::string(to_string(mode)) + " " + sorter.back() + ": " + scene.substr(0, 40));
        std::vector<std::string> set = {"render.projector.name=\"vulkan\"", "render.compositor.name=\"exact\""};
        set.insert(set.end(), sorter.begin(), sorter.end());
        std::vector<std::string> visiting = set;
        visiting.push_back("render.projector.list_order=\"visiting\"");
        const Rendered filled = render(scene, set, mode), ordered = render(scene, visiting, mode);
        ASSERT_EQ(filled.frame.image.pixels.size(), ordered.frame.image.pixels.size());
        for (std::size_t k = 0; k < filled.frame.image.pixels.size(); ++k)
          ASSERT_EQ(filled.frame.image.pixels[k], ordered.frame.image.pixels[k]) << "pixel " << k;
        const auto& spared = filled.record["modules"]["projector"]["report"];
        const auto& kept = ordered.record["modules"]["projector"]["report"];
        EXPECT_EQ(spared["batches_in_visiting_order"].get<uint64_t>(), 0u);
        EXPECT_GT(spared["batches_in_arrival_order"].get<uint64_t>(), 0u);
        EXPECT_EQ(spared["device_seconds_by_pass"]["rank_sort"].get<double>(), 0.0);
        EXPECT_EQ(spared["device_seconds_by_pass"]["gather"].get<double>(), 0.0);
        // The cells are sorted by depth only for a visiting order that is kept.
        const bool centroid = sorter.back().find("centroid") != std::string::npos;
        EXPECT_FALSE(spared["cells_sorted_by_depth"].get<bool>());
        EXPECT_EQ(kept["cells_sorted_by_depth"].get<bool>(), centroid);
        EXPECT_GT(kept["batches_in_visiting_order"].get<uint64_t>(), 0u);
        EXPECT_EQ(kept["batches_in_arrival_order"].get<uint64_t>(), 0u);
        EXPECT_EQ(filled.frame.stats.segments, ordered.frame.stats.segments);
        EXPECT_EQ(filled.frame.stats.inversions, 0u);
      }
  const Rendered truncating = render(scenes()[0], {"render.projector.name=\"vulkan\"", "render.compositor.name=\"exact\"",
                                                   "render.sorter.name=\"bitonic\"", "render.sorter.max_list=8",
                                                   "render.sorter.on_overflow=\"truncate\""});
  EXPECT_GT(truncating.record["modules"]["sorter"]["report"]["dropped_segments"].get<uint64_t>(), 0u);
  EXPECT_EQ(truncating.record["modules"]["projector"]["report"]["batches_in_arrival_order"].get<uint64_t>(), 0u);
}

TEST_F(DeviceFrame, KBufferInversionsAreCountedOnTheDevice) {
  // k = 1 on a view along a diagonal leaves many lists out of order: the count is not trivially 0.
  const std::string scene = scenes()[0] + "[camera]\ndirection = [1, 0.7, 0.4]\n";
  const std::vector<std::string> kbuf = {"render.sorter.name=\"kbuffer\"", "render.sorter.k=1", "render.compositor.name=\"exact\""};
  auto with = [&](const char* projector) {
    std::vector<std::string> s = kbuf;
    s.push_back(std::string("render.projector.name=\"") + projector + "\"");
    return s;
  };
  const Rendered host = render(scene, with("scalar")), device = render(scene, with("vulkan"));
  EXPECT_GT(host.frame.stats.inversions, 0u);
  EXPECT_EQ(host.frame.stats.inversions, device.frame.stats.inversions);
}

TEST_F(DeviceFrame, OnlyOffsetsAndColoursCrossAfterTheFirstFrame) {
  // The segmented sort with its classes, and radix and chunked_bitonic with chunks short enough that
  // lists are merged: each builds every table from the offsets on the device.
  const std::vector<std::vector<std::string>> sorters = {
      {"render.sorter.name=\"bucketed\"", "render.sorter.placement=\"device\""},
      {"render.sorter.name=\"bucketed\"", "render.sorter.placement=\"device\"", "render.sorter.workgroup_max=4"},
      {"render.sorter.name=\"radix\"", "render.sorter.chunk=4"},
      {"render.sorter.name=\"chunked_bitonic\"", "render.sorter.chunk=4"}};
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged})
    for (const auto& sorter : sorters) {
      SCOPED_TRACE(std::string(to_string(mode)) + " " + sorter[0] + (sorter.size() > 2 ? " " + sorter[2] : ""));
      std::vector<std::string> set = {"render.projector.name=\"vulkan\"", "render.compositor.name=\"exact\""};
      set.insert(set.end(), sorter.begin(), sorter.end());
      const Rendered r = render(scenes()[0], set, mode);
      const auto& work = r.record["work"]["phases"];
      const uint64_t pixels = 48 * 40, segments = r.frame.stats.segments;
      uint64_t to_device = 0, to_host = 0;
      for (const char* phase : {"project", "upload", "sort", "composite"}) {
        to_device += work[phase]["host_to_device_bytes"].get<uint64_t>();
        to_host += work[phase]["device_to_host_bytes"].get<uint64_t>();
      }
      EXPECT_EQ(work["upload"]["host_to_device_bytes"].get<uint64_t>(), 0u);
      EXPECT_EQ(work["composite"]["device_to_host_bytes"].get<uint64_t>(), pixels * sizeof(glm::vec4));
      // No segment, no offset (the device scans its counts) and no sort table (the sorts build theirs from
      // the offsets there): to the device only the camera and the list map (a word a row and a column), the
      // lists the thread class hands back (two words each, the rank sort's and the sorter's; for those
      // longer than a chunk, 16 B more for the merge), the transfer function and the compositor's table of
      // lists past its window (a word each at most).
      const auto& report = r.record["modules"]["sorter"]["report"];
      const uint64_t handed_on_rank =
          r.record["modules"]["projector"]["report"]["rank_sort"]["handed_on_by_thread_class"].get<uint64_t>();
      const uint64_t handed_on_sort = report.contains("classes") ? report["classes"]["handed_on_by_thread_class"].get<uint64_t>() : 0;
      // A hand-back goes up as its chunks (two words each) and, longer than a chunk, a 16 B merge entry.
      uint64_t per_hand_back = 0;
      if (report.contains("classes")) {
        const auto& bounds = report["classes"]["bounds"];
        const uint64_t workgroup = bounds["workgroup"].get<uint64_t>(), chunk = workgroup >= 2 ? workgroup : 1024;
        per_hand_back = 2 * sizeof(uint32_t) * ((bounds["thread"].get<uint64_t>() + chunk - 1) / chunk) + 16;
      }
      EXPECT_LE(work["sort"]["host_to_device_bytes"].get<uint64_t>(), handed_on_sort * per_hand_back);
      if (!report.contains("classes")) {
        EXPECT_GT(report["merge_passes"].get<uint64_t>(), 0u) << "nothing merged";
      } else if (sorter.size() > 2) {
        EXPECT_GT(report["classes"]["lists_per_class"]["global"].get<uint64_t>(), 0u) << "nothing merged";
      }
      EXPECT_LE(work["project"]["host_to_device_bytes"].get<uint64_t>(),
                (48 + 40) * 2 * sizeof(uint32_t) + 1024 + handed_on_rank * 2 * sizeof(uint32_t));
      EXPECT_LE(work["composite"]["host_to_device_bytes"].get<uint64_t>(), pixels * sizeof(uint32_t) + 1024);
      // Back: each list's count, the hand-backs, the plans' totals and each pixel's colour.
      EXPECT_LE(to_host, pixels * (sizeof(uint32_t) + sizeof(glm::vec4)) + (handed_on_rank + handed_on_sort) * 2 * sizeof(uint32_t) + 4096);
      EXPECT_LT(to_device + to_host, segments * sizeof(Segment) / 2) << "fewer bytes crossed than half the segments' size";
    }
}

// A frame whose modules all work out the lists' sizes on the device (radix and bucketed count their tables
// there, the rank sort of lists put in visiting order too, the compositors look for lists longer than their
// window only where the frame's longest is) brings back only the rows' sums, 4 B a row, not a list's count
// each: and yet it is the host-projected frame's image, statistics and batches, bit for bit, in one batch and
// in many, in both memory modes. bucketed measuring its bounds on a frame's own lists reads them on the
// host in that frame alone, and bitonic where lists pass its D; the record says which a frame was.
TEST_F(DeviceFrame, ListSizesStayOnTheDeviceWhereNoModuleReadsThem) {
  struct Config {
    std::vector<std::string> set;
    bool sizes_read;
  };
  const std::string given_bounds = "render.sorter.thread_max=16", subgroup = "render.sorter.subgroup_max=64";
  const std::vector<Config> configs = {
      {{"render.sorter.name=\"radix\"", "render.compositor.name=\"exact\""}, false},
      {{"render.sorter.name=\"radix\"", "render.sorter.chunk=4", "render.compositor.name=\"sampled\""}, false},
      {{"render.sorter.name=\"radix\"", "render.compositor.name=\"preintegrated\"", "render.batch_segments=3000"}, false},
      {{"render.sorter.name=\"radix\"", "render.compositor.name=\"exact\"", "render.projector.list_order=\"visiting\""}, false},
      {{"render.sorter.name=\"bucketed\"", "render.sorter.placement=\"device\"", "render.compositor.name=\"exact\"", given_bounds,
        subgroup, "render.sorter.workgroup_max=4", "render.batch_segments=3000"},
       false},
      // Its bounds measured on the warm-up frame's own lists, which that frame read on the host.
      {{"render.sorter.name=\"bucketed\"", "render.sorter.placement=\"device\"", "render.compositor.name=\"exact\""}, false},
      // Every list within the k-buffer's window here; its k of 1 leaves lists out of order, the inversions
      // counted as on the host.
      {{"render.sorter.name=\"kbuffer\"", "render.sorter.k=1", "render.compositor.name=\"exact\""}, false},
      {{"render.sorter.name=\"chunked_bitonic\"", "render.compositor.name=\"exact\""}, false},
      {{"render.sorter.name=\"chunked_bitonic\"", "render.sorter.chunk=8", "render.compositor.name=\"sampled\"",
        "render.batch_segments=3000"},
       false},
      // The paper's network: each scanline's longest counted on the device, in one batch and many; lists
      // past its D (max_list), truncated, are found on the host.
      {{"render.sorter.name=\"bitonic\"", "render.compositor.name=\"exact\""}, false},
      {{"render.sorter.name=\"bitonic\"", "render.compositor.name=\"sampled\"", "render.batch_segments=3000"}, false},
      {{"render.sorter.name=\"bitonic\"", "render.sorter.max_list=8", "render.sorter.on_overflow=\"truncate\"",
        "render.compositor.name=\"exact\""},
       true}};
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged})
    for (const Config& config : configs)
      for (const std::string& scene : scenes()) {
        std::string name;
        for (const std::string& s : config.set) name += s + " ";
        SCOPED_TRACE(std::string(to_string(mode)) + " " + name + ": " + scene.substr(0, 40));
        std::vector<std::string> device_set = config.set, host_set;
        for (const std::string& s : config.set)
          if (s.rfind("render.projector.", 0) != 0) host_set.push_back(s);  // the vulkan projector's own
        device_set.push_back("render.projector.name=\"vulkan\"");
        host_set.push_back("render.projector.name=\"scalar\"");
        const Rendered device = render(scene, device_set, mode), host = render(scene, host_set, mode);
        const auto& projection = device.record["modules"]["projector"]["report"];
        EXPECT_EQ(projection["list_sizes_downloaded"].get<bool>(), config.sizes_read);
        const std::string lists = device.record["work"]["lists"].get<std::string>();
        EXPECT_NE(lists.find(config.sizes_read ? "the list sizes came back" : "only the rows' sizes came back"), std::string::npos) << lists;
        ASSERT_EQ(host.frame.image.pixels.size(), device.frame.image.pixels.size());
        for (std::size_t k = 0; k < host.frame.image.pixels.size(); ++k)
          ASSERT_EQ(host.frame.image.pixels[k], device.frame.image.pixels[k]) << "pixel " << k;
        EXPECT_EQ(host.frame.stats.segments, device.frame.stats.segments);
        EXPECT_EQ(host.frame.stats.covered_pixels, device.frame.stats.covered_pixels);
        EXPECT_EQ(host.frame.stats.longest_list, device.frame.stats.longest_list);
        EXPECT_EQ(host.frame.stats.inversions, device.frame.stats.inversions);
        EXPECT_EQ(host.frame.batches, device.frame.batches);
        if (name.find("batch_segments") != std::string::npos) {
          EXPECT_GT(device.frame.batches, 2u);
        }
        // Back in the projection: the rows' sums and longest lists and three words (the image's rows, two
        // tiles a row), the large-cell blocks' header, a word a binned batch, the rank sort's loads and totals
        // where lists are put in visiting order; where read on the host, every list's count besides.
        const uint64_t pixels = 48 * 40, rows = 40 * 2;
        const uint64_t back = device.record["work"]["phases"]["project"]["device_to_host_bytes"].get<uint64_t>();
        const uint64_t shape_bytes = (2 * rows + 3) * sizeof(uint32_t) + 2 * sizeof(uint32_t) +
                                     projection["batches_binned"].get<uint64_t>() * sizeof(uint32_t);
        const uint64_t counts = config.sizes_read ? pixels * sizeof(uint32_t) : 0;
        // Nor do the sorts bring back a word a list: only their tables' totals and hand-backs.
        if (!config.sizes_read) {
          EXPECT_LT(device.record["work"]["phases"]["sort"]["device_to_host_bytes"].get<uint64_t>(), pixels * sizeof(uint32_t) / 4);
        }
        if (projection["batches_in_visiting_order"].get<uint64_t>() == 0) {
          EXPECT_EQ(back, shape_bytes + counts);
        } else {
          EXPECT_GT(back, shape_bytes + counts);
          EXPECT_LT(back, shape_bytes + counts + 1024);
        }
      }
}

// A frame cut into batches of a few tile rows fills each batch from the cells whose pixel box meets it
// (project_bin.comp: a box a tile, the last one spanning the rest of a batch of many tiles), so the fills
// run far fewer cells than the mesh has times the batches; and yet every
// list is the host projector's, in its order: the k-buffer (which reads that order, incoming and centroid)
// gives the host-projected frame's image and inversions bit for bit, as the exact sorters (fed lists as
// filled) do, in both memory modes.
TEST_F(DeviceFrame, BatchesOfAFewTileRowsRunOnlyTheirCellsAndGiveTheHostProjectedImage) {
  const std::vector<std::vector<std::string>> configs = {{"render.sorter.name=\"bitonic\""},
                                                         {"render.sorter.name=\"kbuffer\""},
                                                         {"render.sorter.name=\"kbuffer\"", "render.projector.order=\"centroid\""},
                                                         {"render.sorter.name=\"radix\"", "render.projector.order=\"centroid\""},
                                                         // Batches of more tiles than a bin takes boxes.
                                                         {"render.sorter.name=\"radix\"", "render.tiles=[8, 8]"}};
  // Beside the two test scenes, a coarse lattice whose cells are all large, filled block by block (never
  // binned: every batch's block pass runs them).
  std::vector<std::string> with_blocks = scenes();
  with_blocks.push_back("[mesh]\ngenerate = \"lattice\"\ncells = 3\nfield = \"marschner_lobb\"\n"
                        "[image]\nwidth = 140\nheight = 112\n[render]\ntiles = [2, 2]\n");
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged})
    for (const std::string& scene : with_blocks)
      for (const auto& config : configs) {
        SCOPED_TRACE(config.back() + ", " + to_string(mode) + ": " + scene.substr(0, 40));
        std::vector<std::string> host_sets = config, cut_sets = config;
        host_sets.push_back("render.compositor.name=\"exact\"");
        cut_sets.push_back("render.compositor.name=\"exact\"");
        cut_sets.push_back("render.batch_segments=3000");
        // The scalar projector's order parameter is the same as the vulkan projector's.
        host_sets.push_back("render.projector.name=\"scalar\"");
        cut_sets.push_back("render.projector.name=\"vulkan\"");
        const Rendered host = render(scene, host_sets, mode), cut = render(scene, cut_sets, mode);
        ASSERT_GT(cut.frame.batches, 2u);
        EXPECT_EQ(max_difference(host.frame.image, cut.frame.image), 0.0);
        EXPECT_EQ(host.frame.stats.segments, cut.frame.stats.segments);
        EXPECT_EQ(host.frame.stats.inversions, cut.frame.stats.inversions);
        const auto& projection = cut.record["modules"]["projector"]["report"];
        EXPECT_EQ(projection["batches_binned"].get<uint64_t>(), cut.frame.batches);
        EXPECT_GT(projection["device_seconds_by_pass"]["bin"].get<double>(), 0.0);
        // What the bins held: a few times fewer cells than every cell once a batch, and each cell at least once.
        const uint64_t cells = cut.record["stats"]["tets"].get<uint64_t>(), filled = projection["cells_filled"].get<uint64_t>();
        if (&scene == &with_blocks.back()) {
          EXPECT_GT(projection["large_cell_blocks"].get<uint64_t>(), cells);
          EXPECT_EQ(filled, 0u);
        } else {
          EXPECT_LT(filled, cells * cut.frame.batches / 2);
          EXPECT_GT(filled, cells / 4);
        }
      }
}

// The boxes a frame bins by are that frame's: after the camera moves, a frame in batches is the host
// projector's frame from the new camera (the k-buffer, which reads the lists' order, bit for bit).
TEST_F(DeviceFrame, ABinnedFrameAfterTheCameraMovesIsTheHostFrameFromThere) {
  for (const MemoryMode mode : {MemoryMode::mapped, MemoryMode::staged}) {
    SCOPED_TRACE(to_string(mode));
    auto pipeline = [&](const char* projector) {
      toml::table t = toml::parse(scenes()[0]);
      for (const std::string& set : {std::string("render.sorter.name=\"kbuffer\""), std::string("render.compositor.name=\"exact\""),
                                     std::string("render.batch_segments=3000"), std::string("render.projector.name=\"") + projector + "\""})
        apply_override(t, set);
      return std::make_unique<Pipeline>(parse_scene(std::move(t), "."), &vulkan(mode));
    };
    CameraConfig moved;
    moved.direction = {0.4, -1.0, -0.3};
    const auto cut = pipeline("vulkan"), host = pipeline("scalar");
    const FrameResult before = cut->render(0);
    cut->set_camera(moved), host->set_camera(moved);
    const FrameResult after = cut->render(0), expected = host->render(0);
    ASSERT_GT(after.batches, 2u);
    EXPECT_GT(max_difference(before.image, after.image), 0.01);
    EXPECT_EQ(max_difference(expected.image, after.image), 0.0);
    EXPECT_EQ(expected.stats.segments, after.stats.segments);
    EXPECT_EQ(expected.stats.inversions, after.stats.inversions);
  }
}

// 640 × 480 = 307,200 lists in one batch: more chunk sums (4,800) than one invocation scans, so the offset
// scan takes two levels; small batches (render.batch_segments) of the same frame scan in one.
TEST_F(DeviceFrame, OffsetsOfAQuarterMillionListsAreScannedInTwoLevels) {
  const std::string scene = "[mesh]\ngenerate = \"lattice\"\ncells = 3\nfield = \"marschner_lobb\"\n"
                            "[image]\nwidth = 640\nheight = 480\n[render]\ntiles = [2, 2]\n";
  const std::vector<std::string> m = {"render.sorter.name=\"bitonic\"", "render.compositor.name=\"exact\""};
  auto with = [&](const char* projector, const char* extra) {
    std::vector<std::string> s = m;
    s.push_back(std::string("render.projector.name=\"") + projector + "\"");
    if (*extra) s.push_back(extra);
    return s;
  };
  const Rendered host = render(scene, with("scalar", "")), whole = render(scene, with("vulkan", "")),
                 cut = render(scene, with("vulkan", "render.batch_segments=200000"));
  EXPECT_EQ(whole.frame.batches, 1u);
  EXPECT_GT(cut.frame.batches, 1u);
  EXPECT_GT(host.frame.stats.covered_pixels, 100000u);
  for (const Rendered* r : {&whole, &cut}) {
    EXPECT_EQ(r->frame.stats.segments, host.frame.stats.segments);
    EXPECT_EQ(r->frame.stats.longest_list, host.frame.stats.longest_list);
    EXPECT_LE(max_difference(host.frame.image, r->frame.image), 1e-5);
  }
}

TEST_F(DeviceFrame, AHostSorterGetsTheListsDownloadedAndTheRecordSaysSo) {
  const Rendered r = render(scenes()[0], {"render.projector.name=\"vulkan\"", "render.sorter.name=\"cpu\"",
                                          "render.compositor.name=\"exact\""});
  EXPECT_EQ(r.record["work"]["lists"].get<std::string>().rfind("downloaded", 0), 0u) << r.record["work"]["lists"];
  EXPECT_NE(r.record["work"]["lists"].get<std::string>().find("sorter"), std::string::npos);
}

}  // namespace
}  // namespace strata
