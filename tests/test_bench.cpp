// The benchmark harness itself: matrix expansion, accuracy figures, resuming, bad matrices.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "bench/bench_matrix.hpp"
#include "bench/bench_runner.hpp"
#include "core/error.hpp"
#include "core/image.hpp"
#include "tests/scratch_dir.hpp"

namespace strata {
namespace {

namespace fs = std::filesystem;
using testing_support::ScratchDir;
const fs::path kSource = STRATA_SOURCE_DIR;

// Each test writes into its own folder: ctest runs them at once, in separate processes.
fs::path write_matrix(const ScratchDir& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / "scene.toml") << "[mesh]\ngenerate = \"lattice\"\ncells = 3\n[image]\nwidth = 20\nheight = 16\n";
  std::ofstream(dir / name) << text;
  return dir / name;
}

const char* kMatrix = R"(
repetitions = 2
warmup = 0
keep_images = true
[[scenes]]
name = "a"
file = "scene.toml"
[[scenes]]
name = "b"
file = "scene.toml"
set = ["image.width=24"]
[[methods]]
name = "cpu sampled"
set = ["render.sorter=cpu", "render.compositor=sampled"]
[[methods]]
name = "cpu exact"
set = ["render.compositor=cpu"]
[[sweeps]]
name = "Ns"
set = ["render.compositor=sampled"]
key = "render.compositor.samples"
values = [1, 2, 4]
scenes = ["b"]
)";

TEST(BenchMatrix, ExpandsScenesTimesMethodsAndSweeps) {
  const ScratchDir dir;
  const bench::Matrix m = bench::load_matrix(write_matrix(dir, "m.toml", kMatrix));
  EXPECT_EQ(m.repetitions, 2);
  ASSERT_EQ(m.runs.size(), 2u * 2 + 3);
  EXPECT_EQ(m.runs[0].id, "a | cpu sampled");
  EXPECT_EQ(m.runs[3].id, "b | cpu exact");
  EXPECT_EQ(m.runs[6].id, "b | Ns = 4");
  EXPECT_EQ(m.runs[6].group, "Ns");
  EXPECT_EQ(m.runs[6].value, "4");
  // Scene sets first, then the method's, then the swept key.
  EXPECT_EQ(m.runs[6].sets, (std::vector<std::string>{"image.width=24", "render.compositor=sampled", "render.compositor.samples=4"}));
}

TEST(BenchMatrix, BadMatricesAreClearErrors) {
  const ScratchDir dir;
  auto error_of = [&](const std::string& text) {
    try {
      bench::load_matrix(write_matrix(dir, "bad.toml", text));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_THAT(error_of("repetitions = 2\n"), testing::HasSubstr("at least one [[scenes]]"));
  EXPECT_THAT(error_of("repetiton = 2\n"), testing::HasSubstr("unknown key 'repetiton'"));
  EXPECT_THAT(error_of("[[scenes]]\nname = \"a\"\nfile = \"scene.toml\"\n"), testing::HasSubstr("no runs"));
  EXPECT_THAT(error_of("[[scenes]]\nname = \"a\"\nfile = \"scene.toml\"\n[[sweeps]]\nname = \"x\"\nkey = \"k\"\n"),
              testing::HasSubstr("sweeps[0].values"));
  EXPECT_THAT(error_of("[[scenes]]\nname = \"a\"\nfile = \"s.toml\"\n[[methods]]\nname = \"m\"\nscenes = [\"z\"]\n"),
              testing::HasSubstr("'z', which is not a scene"));
  EXPECT_THAT(error_of("[[scenes]]\nname = \"a\"\nfile = \"s.toml\"\n[[methods]]\nname = \"m\"\n[[methods]]\nname = \"m\"\n"),
              testing::HasSubstr("same run 'a | m'"));
  EXPECT_THAT(error_of("[[scenes]\n"), testing::HasSubstr("bad.toml:1"));
  EXPECT_THAT(error_of("[[scenes]]\nname = \"a\"\nfile = \"s.toml\"\norbit = 400\n[[methods]]\nname = \"m\"\n"),
              testing::HasSubstr("scenes[0].orbit must be a number of degrees in -360..360"));
}

// A moving view: the frames before the last turn the camera, the last (the one scored) is the scene's own
// view, so an exact method's image is the truth's (rendered from the scene's view) to 1e-6; had the camera
// stayed turned, the lattice would be seen from 10° away.
TEST(BenchRunner, AnOrbitingSceneIsScoredOnItsOwnView) {
  const ScratchDir dir;
  const bench::Matrix m = bench::load_matrix(write_matrix(dir, "orbit.toml", R"(
repetitions = 2
warmup = 1
[[scenes]]
name = "a"
file = "scene.toml"
orbit = 10.0
[[methods]]
name = "cpu fused exact"
set = ["render.compositor.name=cpu", "render.compositor.fused=true"]
)"));
  ASSERT_EQ(m.runs.size(), 1u);
  EXPECT_EQ(m.runs[0].orbit, 10.0);
  bench::BenchOptions o;
  o.out = dir / "out";
  o.progress = false;
  bench::run_bench(m, o);
  const nlohmann::json r = nlohmann::json::parse(std::ifstream(o.out / "results.json"));
  ASSERT_EQ(r["runs"].size(), 1u);
  const auto& run = r["runs"][0];
  ASSERT_EQ(run["status"], "ok") << run.dump();
  EXPECT_EQ(run["orbit"], 10.0);
  EXPECT_EQ(run["repetitions"], 2);
  EXPECT_LE(run["accuracy"]["max_abs"].get<double>(), 1e-6);
  const nlohmann::json scene = nlohmann::json::parse(std::ifstream(o.out / "scenes" / "a" / "scene.json"));
  EXPECT_EQ(scene["orbit"], 10.0);
}

TEST(BenchRunner, AccuracyMatchesCompareAndAResumedRunSkipsWhatIsDone) {
  const ScratchDir dir;
  const bench::Matrix m = bench::load_matrix(write_matrix(dir, "m.toml", kMatrix));
  const fs::path out = dir / "out";
  bench::BenchOptions o;
  o.out = out;
  o.progress = false;
  o.only = "cpu";  // leave the sampled sweep for later
  bench::run_bench(m, o);
  nlohmann::json r = nlohmann::json::parse(std::ifstream(out / "results.json"));
  ASSERT_EQ(r["runs"].size(), 4u);
  for (const auto& run : r["runs"]) {
    ASSERT_EQ(run["status"], "ok") << run.dump();
    const Image truth = read_exr(out / "scenes" / run["scene"].get<std::string>() / "truth.exr");
    const Accuracy a = compare_images(truth, read_exr(out / run["image"].get<std::string>()));
    EXPECT_DOUBLE_EQ(run["accuracy"]["rmse"].get<double>(), a.rmse);
    EXPECT_DOUBLE_EQ(run["accuracy"]["max_abs"].get<double>(), a.max_abs);
    EXPECT_EQ(run["repetitions"], 2);
    EXPECT_GT(run["stats"]["segments"].get<int>(), 0);
    EXPECT_TRUE(run["provenance"].contains("scene_hash"));
  }
  // Mark the finished entries, resume with everything: only the sweep runs, the marks survive.
  for (auto& run : r["runs"]) run["mark"] = true;
  std::ofstream(out / "results.json") << r.dump();
  o.only.clear();
  bench::run_bench(m, o);
  r = nlohmann::json::parse(std::ifstream(out / "results.json"));
  ASSERT_EQ(r["runs"].size(), 7u);
  int marked = 0;
  for (const auto& run : r["runs"]) marked += run.contains("mark");
  EXPECT_EQ(marked, 4);
  std::ifstream csv(out / "results.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 8);
}

TEST(BenchRunner, AFailingMethodIsRecordedNotFatal) {
  const ScratchDir dir;
  const bench::Matrix m = bench::load_matrix(write_matrix(dir, "fail.toml", R"(
repetitions = 1
warmup = 0
[[scenes]]
name = "deep"
file = "scene.toml"
[[methods]]
name = "bitonic D=2"
set = ["render.sorter.name=bitonic", "render.sorter.max_list=2", "render.compositor=sampled"]
)"));
  const fs::path out = dir / "out_fail";
  bench::BenchOptions o;
  o.out = out;
  o.progress = false;
  bench::run_bench(m, o);
  const nlohmann::json r = nlohmann::json::parse(std::ifstream(out / "results.json"));
  ASSERT_EQ(r["runs"].size(), 1u);
  EXPECT_EQ(r["runs"][0]["status"], "failed");
  EXPECT_THAT(r["runs"][0]["error"].get<std::string>(), testing::HasSubstr("max_list = 2"));
}

}  // namespace
}  // namespace strata
