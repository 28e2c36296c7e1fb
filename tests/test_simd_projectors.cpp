// Every projector but `scalar` against the `scalar` reference on every kind of test scene: the same
// segments at every pixel, in the same order, each value within a few float ulps of the scene's scale.
// And every projector, `scalar` too: the same bits whatever the thread count, and centroid order the same
// segments in another order.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <functional>
#include <cstring>

#include "core/mesh/mesh_source.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/projector.hpp"
#include "tests/projector_support.hpp"
#include "tests/registered.hpp"

namespace strata {
namespace {

const std::filesystem::path kData = STRATA_TEST_DATA_DIR;

struct Case {
  std::string name, toml;
};

std::vector<Case> cases() {
  const std::string img = "[image]\nwidth = 72\nheight = 56\n";
  return {
      {"lattice", "[mesh]\ngenerate = \"lattice\"\ncells = 7\nfield = \"marschner_lobb\"\n" + img},
      {"hole_jitter", "[mesh]\ngenerate = \"lattice\"\ncells = 8\nvariant = \"hole\"\njitter = 0.24\nseed = 3\n" + img},
      {"split", "[mesh]\ngenerate = \"lattice\"\ncells = 6\nvariant = \"split\"\n" + img},
      {"axis_aligned", "[mesh]\ngenerate = \"lattice\"\ncells = 4\n[image]\nwidth = 16\nheight = 16\n[camera]\ndirection = [0, 0, -1]\n"
                       "up = [0, 1, 0]\ntarget = [-0.0625, 0.0625, 0]\nheight = 2.0\n"},
      // Zoomed on a corner: most cells lie partly or wholly outside the viewport.
      {"partly_outside", "[mesh]\ngenerate = \"lattice\"\ncells = 10\n" + img + "[camera]\ntarget = [0.8, 0.7, 0.9]\nheight = 0.9\n"},
      // The image plane far behind the mesh: every depth negative.
      {"negative_depth", "[mesh]\ngenerate = \"lattice\"\ncells = 5\n" + img +
                             "[camera]\ntarget = [30, -20, 25]\ndirection = [-1.5, 1.0, -1.25]\nheight = 3.6\n"},
      // A fine lattice in a small image: most cells smaller than a pixel.
      {"subpixel", "[mesh]\ngenerate = \"lattice\"\ncells = 40\n[image]\nwidth = 24\nheight = 20\n"},
      // Flattened cells: slivers.
      {"slivers", "[mesh]\ngenerate = \"lattice\"\ncells = [6, 6, 30]\nbox = [[-1, -1, -0.02], [1, 1, 0.02]]\njitter = 0.2\n" + img +
                      "[camera]\ndirection = [0.3, 0.9, -0.2]\n"},
      // Cells of about a hundred pixels: most are too large for the halfspace projector's 64-bit edge
      // values and go to the span rasteriser, a few stay with it (checked when the case was chosen).
      {"large_cells", "[mesh]\ngenerate = \"lattice\"\ncells = 2\njitter = 0.2\nseed = 5\n[image]\nwidth = 300\nheight = 281\n"},
      {"elbow", "[mesh]\npath = \"" + (kData / "elbow.vtk").string() + "\"\n" + img},
      {"pulley", "[mesh]\npath = \"" + (kData / "pulley.vtk").string() + "\"\n[image]\nwidth = 96\nheight = 96\n"},
  };
}

struct Projected {
  SegmentLists lists;
  double z_scale = 0.0, s_scale = 0.0;
};

Projected project(const Case& c, const std::string& projector, const std::string& params = "",
                  MemoryMode mode = MemoryMode::mapped, const std::function<void(Mesh&)>& edit = {}) {
  const Scene scene = parse_scene(toml::parse(c.toml + "[render]\ntiles = [3, 2]\n"), ".");
  Mesh mesh = load_mesh(scene.mesh);
  if (edit) edit(mesh);
  const MeshStats stats = compute_stats(mesh);
  const Camera cam = make_camera(scene.camera, scene.width, scene.height, stats);
  auto p = make_test_projector(projector, toml::parse(params), mode);
  Projected out{p->project(mesh, cam, TileLayout(scene.width, scene.height, 3, 2))};
  for (const auto& v : mesh.positions) out.z_scale = std::max(out.z_scale, std::abs(cam.depth(glm::dvec3(v))));
  out.z_scale += stats.max_edge;
  out.s_scale = std::max(std::abs(stats.scalar_min), std::abs(stats.scalar_max)) + (stats.scalar_max - stats.scalar_min);
  return out;
}

class ProjectorTest : public RegisteredProjectorTest {};

class AgainstScalar : public ProjectorTest {};

TEST_P(AgainstScalar, SameSegmentsAsTheReferenceOnEveryScene) {
  for (const MemoryMode mode : projector_memory_modes(GetParam()))
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name + " in " + to_string(mode) + " memory");
    const Projected ref = project(c, "scalar"), got = project(c, GetParam(), "", mode);
    ASSERT_EQ(ref.lists.segments.size(), got.lists.segments.size());
    ASSERT_EQ(ref.lists.offsets, got.lists.offsets) << "every pixel must get exactly the reference's segments";
    const double zt = 4 * FLT_EPSILON * ref.z_scale, st = 4 * FLT_EPSILON * ref.s_scale;
    for (std::size_t k = 0; k < ref.lists.segments.size(); ++k) {
      const Segment &a = ref.lists.segments[k], &b = got.lists.segments[k];
      ASSERT_NEAR(a.z_back, b.z_back, zt) << "segment " << k;
      ASSERT_NEAR(a.length, b.length, zt) << "segment " << k;
      ASSERT_NEAR(a.s_front, b.s_front, st) << "segment " << k;
      ASSERT_NEAR(a.s_back, b.s_back, st) << "segment " << k;
    }
    EXPECT_GT(ref.lists.segments.size(), 0u);
  }
}

// Scalars far below the least normal float (1.2e-38), so that segments carry subnormal values, which
// Vulkan lets a device flush to zero where the host rounds them. The vulkan projector interpolates in double
// as `scalar` does and must give its bits here too. (sse and avx2 interpolate in float and lose up to
// 1.4e-5 of such a field's scale, beyond their usual 4 ulps: float arithmetic among subnormals.)
TEST(VulkanProjector, SubnormalScalarsHaveTheReferencesBits) {
  auto tiny = [](Mesh& m) {
    for (float& s : m.scalars) s *= 1e-40f;
  };
  for (const MemoryMode mode : projector_memory_modes("vulkan")) {
    SCOPED_TRACE(std::string(to_string(mode)) + " memory");
    const Projected ref = project(cases()[0], "scalar", "", MemoryMode::mapped, tiny),
                    got = project(cases()[0], "vulkan", "", mode, tiny);
    ASSERT_EQ(ref.lists.offsets, got.lists.offsets);
    std::size_t subnormal = 0;
    for (std::size_t k = 0; k < ref.lists.segments.size(); ++k) {
      const Segment &a = ref.lists.segments[k], &b = got.lists.segments[k];
      subnormal += std::fpclassify(a.s_front) == FP_SUBNORMAL;
      ASSERT_EQ(std::memcmp(&a, &b, sizeof(Segment)), 0)
          << "segment " << k << ": s " << a.s_front << ", " << a.s_back << " against " << b.s_front << ", " << b.s_back;
    }
    EXPECT_GT(subnormal, ref.lists.segments.size() / 2);
  }
}

// What the vulkan projector counts of a frame on the device (DeviceProjection::count), against `scalar`'s
// lists: each row's first segment and longest list, the segments, covered pixels and longest list; and the list sizes it
// brings back on demand are the reference's.
TEST(VulkanProjector, FrameShapeCountedOnTheDeviceIsTheReferencesLists) {
  for (const MemoryMode mode : projector_memory_modes("vulkan"))
    for (const Case& c : cases()) {
      SCOPED_TRACE(c.name + " in " + to_string(mode) + " memory");
      const Projected ref = project(c, "scalar");
      const Scene scene = parse_scene(toml::parse(c.toml), ".");
      const Mesh mesh = load_mesh(scene.mesh);
      const Camera cam = make_camera(scene.camera, scene.width, scene.height, compute_stats(mesh));
      const TileLayout layout(scene.width, scene.height, 3, 2);
      auto p = make_test_projector("vulkan", toml::table{}, mode);
      DeviceProjection& device = *p->on_device();
      const DeviceFrameShape& shape = device.count(mesh, cam, layout, false);
      const auto& rows = layout.rows();
      ASSERT_EQ(shape.row_starts.size(), rows.size() + 1);
      for (std::size_t r = 0; r < rows.size(); ++r) ASSERT_EQ(shape.row_starts[r], ref.lists.offsets[rows[r].list_begin]) << "row " << r;
      EXPECT_EQ(shape.row_starts.back(), ref.lists.segment_total());
      ASSERT_EQ(shape.row_longest.size(), rows.size());
      for (std::size_t r = 0; r < rows.size(); ++r) {
        std::size_t longest = 0;
        for (int x = 0; x < rows[r].width; ++x) longest = std::max(longest, ref.lists.list_size(rows[r].list_begin + std::size_t(x)));
        ASSERT_EQ(shape.row_longest[r], longest) << "row " << r;
      }
      const ListStats want = list_stats(ref.lists);
      EXPECT_EQ(shape.stats.segments, want.segments);
      EXPECT_EQ(shape.stats.covered_pixels, want.covered_pixels);
      EXPECT_EQ(shape.stats.longest_list, want.longest_list);
      EXPECT_GT(want.longest_list, 1u);
      const std::vector<uint32_t>& sizes = device.list_sizes();
      ASSERT_EQ(sizes.size(), ref.lists.list_count());
      for (std::size_t i = 0; i < sizes.size(); ++i) ASSERT_EQ(sizes[i], ref.lists.list_size(i)) << "list " << i;
      EXPECT_TRUE(p->report()["list_sizes_downloaded"].get<bool>());
    }
}

class AnyProjector : public ProjectorTest {};

TEST_P(AnyProjector, ThreadCountDoesNotChangeABit) {
  for (const Case& c : {cases()[1], cases()[8], cases()[9]}) {
    SCOPED_TRACE(c.name);
    const Projected one = project(c, GetParam(), "threads = 1");
    for (int t : {2, 3, 8}) {
      const Projected many = project(c, GetParam(), "threads = " + std::to_string(t));
      ASSERT_EQ(one.lists.offsets, many.lists.offsets) << t << " threads";
      EXPECT_EQ(std::memcmp(one.lists.segments.data(), many.lists.segments.data(), one.lists.segments.size() * sizeof(Segment)), 0)
          << t << " threads";
    }
  }
}

TEST_P(AnyProjector, CentroidOrderIsTheSameSegmentsInAnotherOrder) {
  const Projected a = project(cases()[0], GetParam()), b = project(cases()[0], GetParam(), "order = \"centroid\"");
  ASSERT_EQ(a.lists.offsets, b.lists.offsets);
  SegmentLists x = a.lists, y = b.lists;
  for (std::size_t i = 0; i < x.list_count(); ++i) {
    auto l = x.list(i), m = y.list(i);
    std::sort(l.begin(), l.end(), visibility_before);
    std::sort(m.begin(), m.end(), visibility_before);
  }
  EXPECT_EQ(std::memcmp(x.segments.data(), y.segments.data(), x.segments.size() * sizeof(Segment)), 0);
  EXPECT_LT(count_inversions(b.lists), count_inversions(a.lists)) << "back-to-front cell order leaves lists more nearly sorted";
}

INSTANTIATE_TEST_SUITE_P(Registry, AgainstScalar, testing::ValuesIn(registered_names<Projector>({"scalar"})),
                         [](const auto& info) { return info.param; });
INSTANTIATE_TEST_SUITE_P(Registry, AnyProjector, testing::ValuesIn(registered_names<Projector>()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace strata
