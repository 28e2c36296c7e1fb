// The whole single-process path on the default scene and the shared real meshes.
#include <gtest/gtest.h>

#include <fstream>

#include "core/image.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/pipeline/run_record.hpp"
#include "tests/scratch_dir.hpp"
#include "tests/vulkan_fixture.hpp"

namespace strata {
namespace {

const std::filesystem::path kSource = STRATA_SOURCE_DIR;
const std::filesystem::path kData = STRATA_TEST_DATA_DIR;

class VulkanPipeline : public testing_support::VulkanTest {};

TEST_F(VulkanPipeline, DefaultSceneRendersThroughVulkanAndWritesItsRunRecord) {
  const Scene scene = load_scene(kSource / "configs/default.toml", {"image.width=96", "image.height=80"});
  Pipeline pipeline(scene, &testing_support::vulkan());
  const FrameResult f = pipeline.render();
  ASSERT_EQ(f.image.width, 96);
  ASSERT_EQ(f.image.height, 80);
  EXPECT_GT(f.stats.covered_pixels, 96u * 80 / 4);
  EXPECT_EQ(f.stats.inversions, 0u);
  double alpha_max = 0.0;
  for (const auto& p : f.image.pixels) {
    for (int c = 0; c < 4; ++c) ASSERT_TRUE(p[c] >= 0.0f && p[c] <= 1.0f);
    for (int c = 0; c < 3; ++c) ASSERT_LE(p[c], p.a + 1e-6f) << "premultiplied colour cannot exceed alpha";
    alpha_max = std::max(alpha_max, double(p.a));
  }
  EXPECT_GT(alpha_max, 0.5);

  const testing_support::ScratchDir dir;
  write_run_outputs(dir / "frame", f.image, pipeline.scene().background, pipeline.run_record(f));
  EXPECT_TRUE(std::filesystem::exists(dir / "frame.png"));
  const Image back = read_exr(dir / "frame.exr");
  ASSERT_EQ(back.pixels.size(), f.image.pixels.size());
  for (std::size_t i = 0; i < back.pixels.size(); ++i) ASSERT_EQ(back.pixels[i], f.image.pixels[i]) << "EXR must be float32";
  std::ifstream in(dir / "frame.json");
  const nlohmann::json rec = nlohmann::json::parse(in);
  for (const char* k : {"scene", "modules", "stats", "phases", "warmup_s", "provenance"}) EXPECT_TRUE(rec.contains(k)) << k;
  for (const char* k : {"project", "upload", "sort", "composite", "assemble"}) EXPECT_TRUE(rec["phases"].contains(k)) << k;
  EXPECT_EQ(rec["phases"].size(), 5u);
  for (const char* k : {"tets", "segments", "covered_pixels", "longest_list", "inversions"}) EXPECT_TRUE(rec["stats"].contains(k));
  EXPECT_EQ(rec["modules"]["sorter"]["name"], "bitonic");
  EXPECT_EQ(rec["modules"]["sorter"]["params"]["on_overflow"], "error");  // defaults are written too
  EXPECT_EQ(rec["modules"]["compositor"]["name"], "sampled");
  EXPECT_GT(rec["modules"]["sorter"]["report"]["passes"].get<int>(), 0);
  EXPECT_GT(rec["modules"]["sorter"]["report"]["device_seconds"].get<double>(), 0.0);
  EXPECT_GT(rec["modules"]["compositor"]["report"]["device_seconds"].get<double>(), 0.0);
  EXPECT_FALSE(rec["modules"]["sorter"]["bypassed"].get<bool>());
  EXPECT_GT(rec["phases"]["sort"].get<double>(), 0.0);
  EXPECT_FALSE(rec["provenance"]["vulkan_device"].is_null());
  EXPECT_EQ(rec["scene"]["image"]["width"], 96);
}

// Two modules of one name each keep their parameters and report; a bypassed sorter says so, reports nothing.
TEST(Pipeline, RunRecordKeepsEachModulesReportUnderItsRole) {
  const std::vector<std::string> sets = {"image.width=40", "image.height=32", "render.projector=scalar", "render.sorter.name=cpu",
                                         "render.sorter.threads=1", "render.compositor.name=cpu", "render.compositor.threads=2"};
  Pipeline pipeline(load_scene(kSource / "configs/default.toml", sets));
  const FrameResult f = pipeline.render(0);
  const nlohmann::json rec = pipeline.run_record(f);
  const auto& m = rec["modules"];
  EXPECT_EQ(m["sorter"]["name"], "cpu");
  EXPECT_EQ(m["compositor"]["name"], "cpu");
  EXPECT_EQ(m["sorter"]["params"]["threads"], 1);
  EXPECT_EQ(m["compositor"]["params"]["threads"], 2);
  EXPECT_TRUE(m["sorter"]["params"].contains("shift_budget")) << "the sorter's own parameters, defaults included";
  EXPECT_TRUE(m["compositor"]["params"].contains("method")) << "the compositor's own parameters, defaults included";
  EXPECT_EQ(m["sorter"]["report"]["inversions"].get<std::size_t>(), f.stats.inversions);
  EXPECT_TRUE(m["sorter"]["report"]["exact"].get<bool>());
  EXPECT_FALSE(m["compositor"]["report"].contains("inversions")) << "the compositor's report is its own";
  EXPECT_TRUE(m["projector"]["report"].contains("segments"));
  EXPECT_EQ(m["projector"]["report"]["segments"].get<std::size_t>(), f.stats.segments);
  for (const char* k : {"cpu", "scalar"}) EXPECT_FALSE(rec.contains(k)) << "reports live in their module's entry";

  Pipeline fused(load_scene(kSource / "configs/default.toml", {"image.width=40", "image.height=32", "render.compositor.name=cpu",
                                                                  "render.compositor.fused=true", "render.sorter=cpu"}));
  const nlohmann::json frec = fused.run_record(fused.render(0));
  EXPECT_TRUE(frec["modules"]["sorter"]["bypassed"].get<bool>());
  EXPECT_FALSE(frec["modules"]["sorter"].contains("report")) << "a sorter that did not run reports nothing";
  EXPECT_TRUE(frec["modules"]["compositor"].contains("report"));
}

// A scene that names no module gets auto's picks, each recorded with its reason (a named module has none):
// this CPU's projector and the fused exact CPU path, the sorter bypassed; its image is the truth's
// (the reference compositor on the same lists) to DESIGN.md's 1e-6.
TEST(Pipeline, AutoModulesAreRecordedWithTheirReasons) {
  const std::string text = "[mesh]\ngenerate = \"lattice\"\ncells = 6\n[image]\nwidth = 40\nheight = 32\n";
  Pipeline pipeline(parse_scene(toml::parse(text), "."));
  const FrameResult f = pipeline.render(0);
  const nlohmann::json rec = pipeline.run_record(f);
  const auto& m = rec["modules"];
  for (const char* kind : {"projector", "sorter", "compositor"}) EXPECT_TRUE(m[kind].contains("auto")) << kind;
  EXPECT_EQ(m["projector"]["name"], pipeline.scene().projector.name);
  EXPECT_EQ(m["compositor"]["name"], "cpu");
  EXPECT_EQ(m["compositor"]["params"]["fused"], true);
  EXPECT_TRUE(m["sorter"]["bypassed"].get<bool>());
  Pipeline truth(parse_scene(toml::parse(text + "[render]\ncompositor = \"reference\"\nsorter = \"cpu\"\n"), "."));
  const FrameResult t = truth.render(0);
  EXPECT_FALSE(truth.run_record(t)["modules"]["compositor"].contains("auto"));
  EXPECT_LE(compare_images(t.image, f.image).max_abs, 1e-6);
}

TEST(Pipeline, PngIsTheImageOverTheBackground) {
  Image img(2, 1);
  img.at(0, 0) = {0.25f, 0.0f, 0.5f, 0.5f};
  img.at(1, 0) = {0.0f, 0.0f, 0.0f, 0.0f};
  const auto rgb = to_rgb8(img, {1.0, 0.5, 0.0});
  // 0.25 + 0.5·1 = 0.75 → 191; 0 + 0.5·0.5 = 0.25 → 64; 0.5 + 0 → 128; empty pixel shows the background.
  EXPECT_EQ(rgb[0], 191);
  EXPECT_EQ(rgb[1], 64);
  EXPECT_EQ(rgb[2], 128);
  EXPECT_EQ(rgb[3], 255);
  EXPECT_EQ(rgb[4], 128);
  EXPECT_EQ(rgb[5], 0);
}

TEST(Pipeline, CompareFiguresAreTheDesignOnes) {
  Image a(2, 1), b(2, 1);
  b.at(0, 0) = {0.1f, 0.0f, 0.0f, 0.0f};
  const Accuracy acc = compare_images(a, b);
  EXPECT_NEAR(acc.max_abs, 0.1, 1e-7);
  EXPECT_NEAR(acc.rmse, std::sqrt(0.01 / 8.0), 1e-7);
  EXPECT_NEAR(acc.psnr, -20.0 * std::log10(std::sqrt(0.01 / 8.0)), 1e-4);
  EXPECT_DOUBLE_EQ(acc.share_off_8bit, 0.5);
  EXPECT_FALSE(std::isfinite(compare_images(a, a).psnr));
}

class SharedMeshes : public testing::TestWithParam<std::string> {};

TEST_P(SharedMeshes, LoadAndRender) {
  toml::table t = toml::parse("[image]\nwidth = 48\nheight = 40\n[render]\ntiles = [2, 2]\nwarmup = 0\n");
  t.insert("mesh", toml::table{{"path", (kData / GetParam()).string()}});
  Pipeline pipeline(parse_scene(std::move(t), "."));
  EXPECT_GT(pipeline.mesh_stats().tetrahedra, 1000u);
  const FrameResult f = pipeline.render();
  // The fitted camera sees the whole mesh; even the thin aneurysm vessel covers a few per cent.
  EXPECT_GT(f.stats.covered_pixels, 48u * 40 / 20);
  EXPECT_GT(f.stats.longest_list, 1u);
  double alpha = 0.0;
  for (const auto& p : f.image.pixels) alpha += p.a;
  EXPECT_GT(alpha, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Data, SharedMeshes, testing::Values("elbow.vtk", "aneurysm.vtk", "pulley.vtk", "as1_assembly.vtk"),
                         [](const auto& info) { return info.param.substr(0, info.param.find('.')); });

TEST(Pipeline, SharedMeshStatsAreTheProvenanceOnes) {
  MeshReadOptions o;
  const Mesh elbow = read_mesh(kData / "elbow.vtk", o);
  EXPECT_EQ(compute_stats(elbow).tetrahedra, 8161u);
  EXPECT_EQ(compute_stats(elbow).points, 1823u);
  const MeshStats as1 = compute_stats(read_mesh(kData / "as1_assembly.vtk", o));
  EXPECT_EQ(as1.tetrahedra, 78706u);
  EXPECT_EQ(as1.components, 18u);
  EXPECT_NEAR(as1.scalar_max, 50.48, 0.01);
}

}  // namespace
}  // namespace strata
