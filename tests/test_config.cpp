// Scene files and --set: every mistake a clear error that names it.
#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <fstream>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/scene.hpp"
#include "tests/scratch_dir.hpp"

namespace strata {
namespace {

using testing::HasSubstr;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

toml::table lattice_scene(const std::string& extra = "") {
  return toml::parse("[mesh]\ngenerate = \"lattice\"\ncells = 2\n[image]\nwidth = 16\nheight = 12\n" + extra);
}

// What `auto` should pick on this CPU, from its features alone: the ranking of core/auto_modules.cpp.
std::string expected_projector() {
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq")) return "halfspace8";
  if (__builtin_cpu_supports("avx2")) return "avx2";
  if (__builtin_cpu_supports("sse4.1")) return "sse";
  return "scalar";
}

TEST(Scene, DefaultsWithoutRenderTable) {
  const Scene s = parse_scene(lattice_scene(), ".");
  EXPECT_EQ(std::string(RenderDefaults::projector), "auto");
  // auto comes back resolved: this CPU's projector and the fused exact CPU path, each with its reason.
  EXPECT_EQ(s.projector.name, expected_projector());
  EXPECT_THAT(s.projector.auto_reason, HasSubstr("projectors-cpu.md"));
  EXPECT_EQ(s.compositor.name, "cpu");
  EXPECT_EQ(s.compositor.params["method"].value_or(std::string()), "exact");
  EXPECT_EQ(s.compositor.params["fused"].value_or(false), true);
  EXPECT_EQ(s.sorter.name, "cpu");
  EXPECT_FALSE(s.sorter.auto_reason.empty());
  EXPECT_EQ(s.width, 16);
  EXPECT_EQ(s.height, 12);
  EXPECT_EQ(s.warmup, 1);
  EXPECT_EQ(s.mesh.lattice.cells[2], 2);
}

// A scene that names a sorter keeps it: auto's compositor is then the unfused one, which runs after it.
// Parameters given beside auto go to its pick, over the pick's own; a named module has no reason.
TEST(Scene, AutoKeepsWhatTheSceneNames) {
  const Scene s = parse_scene(lattice_scene("[render]\nsorter = \"bitonic\"\nprojector = { name = \"auto\", threads = 1 }\n"
                                            "compositor = { method = \"sampled\" }\n"), ".");
  EXPECT_EQ(s.sorter.name, "bitonic");
  EXPECT_TRUE(s.sorter.auto_reason.empty());
  EXPECT_EQ(s.projector.name, expected_projector());
  EXPECT_EQ(s.projector.params["threads"].value_or(int64_t{0}), 1);
  EXPECT_EQ(s.compositor.name, "cpu");
  EXPECT_EQ(s.compositor.params["method"].value_or(std::string()), "sampled");
  EXPECT_FALSE(s.compositor.params.contains("fused"));
  const Scene named = parse_scene(lattice_scene("[render]\nprojector = \"scalar\"\ncompositor = \"reference\"\n"), ".");
  EXPECT_EQ(named.projector.name, "scalar");
  EXPECT_TRUE(named.projector.auto_reason.empty());
  EXPECT_EQ(named.compositor.name, "reference");
  EXPECT_EQ(named.sorter.name, "cpu");
  EXPECT_THAT(named.sorter.auto_reason, HasSubstr("cpu"));
}

TEST(Scene, UnknownKeyListsTheValidOnes) {
  const std::string e = error_of([] { parse_scene(lattice_scene("widht = 3\n"), "."); });
  EXPECT_THAT(e, HasSubstr("widht"));
  EXPECT_THAT(e, HasSubstr("[image]"));
  EXPECT_THAT(e, HasSubstr("width, height, background"));
  EXPECT_THAT(error_of([] { parse_scene(lattice_scene("[camrea]\n"), "."); }), HasSubstr("camrea"));
}

TEST(Scene, WrongTypeNamesTheKey) {
  EXPECT_THAT(error_of([] { parse_scene(toml::parse("[mesh]\ngenerate = \"lattice\"\n[image]\nwidth = \"big\"\n"), "."); }),
              HasSubstr("image.width must be an integer"));
  EXPECT_THAT(error_of([] { parse_scene(lattice_scene("[camera]\ndirection = [1, 2]\n"), "."); }),
              HasSubstr("camera.direction must be an array of 3 numbers"));
  EXPECT_THAT(error_of([] { parse_scene(lattice_scene("[transfer_function]\npoints = [[0, 1, 1, 1]]\n"), "."); }),
              HasSubstr("transfer_function.points[0]"));
}

TEST(Scene, UnknownModuleAndParameterAreClear) {
  const Scene s = parse_scene(lattice_scene("[render]\nsorter = \"bogosort\"\n"), ".");
  const std::string e = error_of([&] { Pipeline p(s); });
  EXPECT_THAT(e, HasSubstr("unknown sorter 'bogosort'"));
  EXPECT_THAT(e, HasSubstr("cpu"));
  const Scene t = parse_scene(lattice_scene("[render]\nsorter = { name = \"cpu\", thread = 2 }\n"), ".");
  const std::string f = error_of([&] { Pipeline p(t); });
  EXPECT_THAT(f, HasSubstr("render.sorter (cpu): unknown parameter 'thread' (valid: threads, window_rank, insertion_limit, shift_budget, long_lists)"));
  const Scene u = parse_scene(lattice_scene("[render]\nsorter = { name = \"cpu\", threads = \"two\" }\n"), ".");
  EXPECT_THAT(error_of([&] { Pipeline p(u); }), HasSubstr("parameter 'threads' must be a integer"));
}

TEST(Scene, SetOverridesAndAddsKeys) {
  toml::table t = lattice_scene();
  apply_override(t, "image.width=1024");
  apply_override(t, "render.compositor.name=reference");
  apply_override(t, "render.sorter=cpu");
  apply_override(t, "render.sorter.threads=3");
  apply_override(t, "camera.direction=[1, 0, 0.5]");
  apply_override(t, "image.background=[0.1, 0.2, 0.3]");
  const Scene s = parse_scene(std::move(t), ".");
  EXPECT_EQ(s.width, 1024);
  EXPECT_EQ(s.compositor.name, "reference");
  EXPECT_EQ(s.sorter.name, "cpu");
  EXPECT_EQ(s.sorter.params["threads"].value<int64_t>(), 3);
  EXPECT_DOUBLE_EQ(s.camera.direction.z, 0.5);
  EXPECT_DOUBLE_EQ(s.background.y, 0.2);
  EXPECT_THAT(error_of([] {
                toml::table x;
                apply_override(x, "novalue");
              }),
              HasSubstr("expected key=value"));
}

TEST(Scene, MeshPathsAreRelativeToTheSceneFileOrTheShell) {
  const testing_support::ScratchDir dir;
  {
    std::ofstream f(dir / "s.toml");
    f << "[mesh]\npath = \"meshes/a.vtk\"\n";
  }
  EXPECT_EQ(load_scene(dir / "s.toml").mesh.path, dir / "meshes/a.vtk");
  const Scene s = load_scene(dir / "s.toml", {"mesh.path=b.vtk"});
  EXPECT_EQ(s.mesh.path, std::filesystem::current_path() / "b.vtk");
  // A file given on the command line replaces a generator and its keys.
  {
    std::ofstream f(dir / "g.toml");
    f << "[mesh]\ngenerate = \"lattice\"\ncells = 3\n";
  }
  EXPECT_EQ(load_scene(dir / "g.toml", {"mesh.path=c.vtk"}).mesh.path, std::filesystem::current_path() / "c.vtk");
}

TEST(Scene, SyntaxErrorNamesFileAndLine) {
  const testing_support::ScratchDir dir;
  const auto file = dir / "strata_bad_scene.toml";
  {
    std::ofstream f(file);
    f << "[mesh]\ngenerate = \"lattice\"\n[image\nwidth = 3\n";
  }
  const std::string e = error_of([&] { load_scene(file); });
  EXPECT_THAT(e, HasSubstr("strata_bad_scene.toml:3"));
}

TEST(Scene, BadValuesAreRefused) {
  EXPECT_THAT(error_of([] { parse_scene(lattice_scene("[render]\ntiles = [0, 2]\n"), "."); }), HasSubstr("render.tiles"));
  EXPECT_THAT(error_of([] { parse_scene(toml::parse("[mesh]\ngenerate = \"cube\"\n"), "."); }),
              HasSubstr("mesh.generate = \"cube\" is unknown"));
  EXPECT_THAT(error_of([] { parse_scene(toml::parse("[image]\nwidth = 3\n"), "."); }), HasSubstr("[mesh] needs"));
  const Scene s = parse_scene(lattice_scene("[transfer_function]\npoints = [[0.5, 0, 0, 0, 1], [0.2, 1, 1, 1, 1]]\n"), ".");
  EXPECT_THAT(error_of([&] { Pipeline p(s); }), HasSubstr("sorted by s"));
  const Scene c = parse_scene(lattice_scene("[camera]\ndirection = [0, 0, 1]\nup = [0, 0, 2]\n"), ".");
  EXPECT_THAT(error_of([&] { Pipeline p(c); }), HasSubstr("parallel"));
}

}  // namespace
}  // namespace strata
