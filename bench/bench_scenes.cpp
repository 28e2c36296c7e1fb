#include "bench/bench_scenes.hpp"

#include <map>

#include "core/mesh/mesh_source.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/projector.hpp"

namespace strata::bench {

namespace {
const std::string kSource = STRATA_SOURCE_DIR;

std::string lattice(int cells) {
  return "[mesh]\ngenerate = \"lattice\"\ncells = " + std::to_string(cells) +
         "\nfield = \"blobs\"\n[image]\nwidth = 256\nheight = 256\n[camera]\ndirection = [-2.6, 1.8, -2.0]\nup = [0, 0, 1]\n"
         "[render]\ntiles = [4, 4]\n";
}

std::string mesh_file(const std::string& file) {
  return "[mesh]\npath = \"" + kSource + "/tests/data/" + file + "\"\n[image]\nwidth = 512\nheight = 512\n[render]\ntiles = [4, 4]\n";
}
}  // namespace

std::vector<BenchScene> sorter_scenes() {
  std::vector<BenchScene> s;
  for (int cells : {8, 16, 32, 48}) s.push_back({"lattice" + std::to_string(cells), lattice(cells)});
  s.push_back({"default", "__default__"});
  // The same lists emitted in back-to-front centroid order (HAVS), the k-buffer's intended input.
  s.push_back({"default_centroid", "__default_centroid__"});
  s.push_back({"pulley", mesh_file("pulley.vtk")});
  s.push_back({"as1_assembly", mesh_file("as1_assembly.vtk")});
  // The matrix's deep scenes, where bitonic refuses the lists (longer than D) and the long-list methods pay.
  s.push_back({"deep5k", "@configs/deep.toml"});
  s.push_back({"deep50k", "@configs/deep.toml|mesh.cells=[2, 2, 16700]|image.width=8|image.height=8"});
  return s;
}

const ProjectedScene& projected_scene(const BenchScene& bs) {
  static std::map<std::string, ProjectedScene> cache;
  auto it = cache.find(bs.name);
  if (it != cache.end()) return it->second;
  const bool is_default = bs.toml.rfind("__default", 0) == 0;
  Scene scene;
  if (is_default) {
    scene = load_scene(kSource + "/configs/default.toml", {"render.sorter=cpu"});
  } else if (bs.toml.rfind('@', 0) == 0) {
    // "@file|key=value|...": a scene file of the repository with overrides.
    std::vector<std::string> parts;
    for (std::size_t a = 1, b; a <= bs.toml.size(); a = b + 1) {
      b = bs.toml.find('|', a);
      if (b == std::string::npos) b = bs.toml.size();
      parts.push_back(bs.toml.substr(a, b - a));
    }
    scene = load_scene(kSource + "/" + parts[0], std::vector<std::string>(parts.begin() + 1, parts.end()));
  } else {
    scene = parse_scene(toml::parse(bs.toml), ".");
  }
  const Mesh mesh = load_mesh(scene.mesh);
  const MeshStats stats = compute_stats(mesh);
  const Camera camera = make_camera(scene.camera, scene.width, scene.height, stats);
  const TileLayout layout(scene.width, scene.height, scene.tiles_x, scene.tiles_y);
  toml::table params;
  if (bs.toml == "__default_centroid__") params.insert("order", "centroid");
  auto projector = create_module<Projector>("scalar", params, "bench", nullptr);
  ProjectedScene projected{projector->project(mesh, camera, layout), scene_transfer_function(scene, stats)};
  return cache.emplace(bs.name, std::move(projected)).first->second;
}

}  // namespace strata::bench
