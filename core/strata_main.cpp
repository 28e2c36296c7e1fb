// The `strata` command: a thin front end over the pipeline and the module registries.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "bench_runner.hpp"
#include "compositor.hpp"
#include "distributed_pipeline.hpp"
#include "mpi_session.hpp"
#include "error.hpp"
#include "image.hpp"
#include "mesh_reader.hpp"
#include "pipeline.hpp"
#include "projector.hpp"
#include "run_record.hpp"
#include "scene.hpp"
#include "sorter.hpp"
#include "vulkan_context.hpp"

namespace {

using namespace strata;

void print_phases(const FrameResult& f) {
  const PhaseTimes& p = f.phases;
  std::printf("phases (s): project %.4f  upload %.4f  sort %.4f  composite %.4f  assemble %.4f  total %.4f\n", p.project,
              p.upload, p.sort, p.composite, p.assemble, p.total());
  std::printf("segments %zu  covered pixels %zu  longest list %zu  inversions %zu\n", f.stats.segments,
              f.stats.covered_pixels, f.stats.longest_list, f.stats.inversions);
}

int cmd_render(const std::string& scene_file, std::string prefix, std::vector<std::string> sets, const std::string& device,
               int projectors, int compositors, int argc, char** argv) {
  if (!device.empty()) sets.push_back("render.device=\"" + device + "\"");
  if (projectors > 0) sets.push_back("parallel.projectors=" + std::to_string(projectors));
  if (compositors > 0) sets.push_back("parallel.compositors=" + std::to_string(compositors));
  Scene scene = load_scene(scene_file, sets);
  if (prefix.empty()) prefix = "out/" + std::filesystem::path(scene_file).stem().string();
  if (scene.parallel.present || MpiSession::launched_by_mpirun()) {
    MpiSession mpi(&argc, &argv);
    return run_distributed(scene, prefix, mpi);
  }
  Pipeline pipeline(scene);
  std::printf("mesh: %zu tetrahedra, %zu points; image %dx%d, tiles %dx%d\n", pipeline.mesh_stats().tetrahedra,
              pipeline.mesh_stats().points, scene.width, scene.height, scene.tiles_x, scene.tiles_y);
  FrameResult frame = pipeline.render();
  print_phases(frame);
  write_run_outputs(prefix, pipeline, frame);
  std::printf("wrote %s.exr, %s.png, %s.json\n", prefix.c_str(), prefix.c_str(), prefix.c_str());
  return 0;
}

int cmd_compare(const std::string& a, const std::string& b) {
  const Accuracy acc = compare_images(read_exr(a), read_exr(b));
  std::cout << to_json(acc).dump(2) << "\n";
  return 0;
}

int cmd_info(const std::string& path, const std::string& scalar) {
  MeshFileInfo info;
  MeshReadOptions options;
  options.scalar = scalar;
  Mesh mesh = read_mesh(path, options, &info);
  const MeshStats s = compute_stats(mesh);
  std::printf("file: %s\nformat: %s\n", path.c_str(), info.format.c_str());
  std::printf("points: %zu\ntetrahedra: %zu\n", s.points, s.tetrahedra);
  for (const auto& a : info.arrays) std::printf("array: %s\n", a.c_str());
  std::printf("scalar: %s (%s), range %.9g .. %.9g\n", mesh.scalar_name.c_str(),
              mesh.scalar_location == ScalarLocation::point ? "point" : "cell", s.scalar_min, s.scalar_max);
  std::printf("bounds: [%.9g, %.9g, %.9g] .. [%.9g, %.9g, %.9g]\n", s.bounds_min.x, s.bounds_min.y, s.bounds_min.z,
              s.bounds_max.x, s.bounds_max.y, s.bounds_max.z);
  std::printf("max edge length: %.9g\nvolume: %.9g\nsmallest cell volume: %.9g\nconnected components: %zu\n", s.max_edge,
              s.total_volume, s.min_volume, s.components);
  for (const auto& n : info.notes) std::printf("note: %s\n", n.c_str());
  return 0;
}

// Any readable mesh to .vtu (VTK XML, raw appended) or .vtk (legacy binary 4.2), after the same reading,
// splitting and validation as a render, so the output is exactly what strata draws.
int cmd_convert(const std::string& in, const std::string& out, const std::string& scalar, bool ascii) {
  MeshFileInfo info;
  MeshReadOptions options;
  options.scalar = scalar;
  const Mesh mesh = read_mesh(in, options, &info);
  std::string ext = std::filesystem::path(out).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vtu") {
    if (ascii) throw Error("--ascii applies to .vtk output only (.vtu is written as raw appended binary)");
    write_vtu(out, mesh);
  } else if (ext == ".vtk") {
    write_vtk_legacy(out, mesh, ascii ? VtkEncoding::ascii : VtkEncoding::binary);
  } else {
    throw Error(out + ": unknown output format '" + ext + "' (write .vtu or .vtk)");
  }
  std::printf("%s (%s) -> %s: %zu points, %zu tetrahedra, scalar '%s' (%s)\n", in.c_str(), info.format.c_str(), out.c_str(),
              mesh.positions.size(), mesh.tets.size(), mesh.scalar_name.c_str(),
              mesh.scalar_location == ScalarLocation::point ? "point" : "cell");
  for (const auto& n : info.notes) std::printf("note: %s\n", n.c_str());
  return 0;
}

template <class Module>
void list_registry(const char* title, const char* default_name) {
  std::printf("%s:\n", title);
  for (const auto* e : Registry<Module>::instance().entries()) {
    std::printf("  %s%s — %s\n", e->name.c_str(), e->name == default_name ? " (default)" : "", e->description.c_str());
    for (const auto& p : e->params) {
      std::printf("      %-14s %-8s default %s", p.name.c_str(), type_name(p.default_value).c_str(),
                  to_string(p.default_value).c_str());
      if (!p.choices.empty()) {
        std::string c;
        for (const auto& x : p.choices) c += (c.empty() ? "" : " | ") + x;
        std::printf("  [%s]", c.c_str());
      }
      std::printf("  %s\n", p.help.c_str());
    }
  }
}

int cmd_list() {
  list_registry<Projector>("projectors (render.projector)", RenderDefaults::projector);
  list_registry<Sorter>("sorters (render.sorter)", RenderDefaults::sorter);
  list_registry<Compositor>("compositors (render.compositor)", RenderDefaults::compositor);
  std::printf(
      "\nchoose one in a scene as  [render] sorter = { name = \"cpu\", threads = 2 }\n"
      "or on the command line as  --set render.sorter.name=cpu --set render.sorter.threads=2\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"strata: a testbed for depth-sorting and compositing methods in tetrahedral volume rendering"};
  app.require_subcommand(1);

  std::string scene_file, prefix, device;
  int projectors = 0, compositors = 0;
  std::vector<std::string> sets;
  auto* render = app.add_subcommand("render", "render a scene; writes PREFIX.exr, PREFIX.png and PREFIX.json");
  render->add_option("scene", scene_file, "scene file (TOML)")->required();
  render->add_option("-o,--output", prefix, "output prefix (default: out/<scene name>)");
  render->add_option("--set", sets, "override a scene key, e.g. --set image.width=1024 --set render.sorter.name=cpu")
      ->type_name("KEY=VALUE");
  render->add_option("--device", device, "Vulkan device: auto (a discrete GPU first), an index, or part of its name")
      ->type_name("DEVICE");
  render->add_option("--projectors", projectors, "MPI: projection ranks N (run under mpirun -np N+P)");
  render->add_option("--compositors", compositors, "MPI: compositing ranks P");

  std::string image_a, image_b;
  auto* compare = app.add_subcommand("compare", "accuracy figures of B against A (the truth) as JSON");
  compare->add_option("truth", image_a, "reference EXR")->required();
  compare->add_option("test", image_b, "EXR to measure")->required();

  std::string mesh_file, scalar;
  auto* info = app.add_subcommand("info", "read a mesh file and print what it holds");
  info->add_option("mesh", mesh_file, "mesh file")->required();
  info->add_option("--scalar", scalar, "array to report (default: the first)");

  std::string convert_in, convert_out;
  bool convert_ascii = false;
  auto* convert = app.add_subcommand("convert", "convert a mesh (.vtk, .vtu, .msh, .node/.ele) to .vtu or .vtk");
  convert->add_option("input", convert_in, "mesh file")->required();
  convert->add_option("output", convert_out, "output file: .vtu or .vtk")->required();
  convert->add_option("--scalar", scalar, "array to keep (default: the first point array, else the first cell array)");
  convert->add_flag("--ascii", convert_ascii, "write legacy .vtk as ASCII (default binary)");

  auto* list = app.add_subcommand("list", "every registered module with its parameters and defaults");
  auto* devices = app.add_subcommand("devices", "the Vulkan devices this machine offers");

  std::string matrix_file;
  strata::bench::BenchOptions bench_options;
  std::string bench_out = bench_options.out.string();
  auto* bench = app.add_subcommand("bench", "run a benchmark matrix; results (JSON, CSV, maps) under -o");
  bench->add_option("matrix", matrix_file, "benchmark matrix (TOML)")->required();
  bench->add_option("-o,--output", bench_out, "results folder (default: out/bench)");
  bench->add_flag("--force", bench_options.force, "repeat entries already in the results");
  bench->add_flag("--retry-failed", bench_options.retry_failed, "repeat the entries that failed");
  bench->add_option("--only", bench_options.only, "run only entries whose id contains this text");

  CLI11_PARSE(app, argc, argv);
  try {
    if (render->parsed()) return cmd_render(scene_file, prefix, sets, device, projectors, compositors, argc, argv);
    if (compare->parsed()) return cmd_compare(image_a, image_b);
    if (info->parsed()) return cmd_info(mesh_file, scalar);
    if (list->parsed()) return cmd_list();
    if (convert->parsed()) return cmd_convert(convert_in, convert_out, scalar, convert_ascii);
    if (bench->parsed()) {
      bench_options.out = bench_out;
      strata::bench::run_bench(strata::bench::load_matrix(matrix_file), bench_options);
      return 0;
    }
    if (devices->parsed()) {
      const auto all = VulkanContext::list_devices();
      for (std::size_t i = 0; i < all.size(); ++i) std::printf("%zu: %s\n", i, all[i].c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata: error: %s\n", e.what());
    return 1;
  }
  return 1;
}
