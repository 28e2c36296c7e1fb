#pragma once
// The scenes the benchmarks share: each projected once, its lists kept for every method to sort.
#include <string>
#include <vector>

#include "core/segment_lists.hpp"
#include "core/transfer_function.hpp"

namespace strata::bench {

struct BenchScene {
  std::string name;
  std::string toml;  // scene text (mesh paths absolute), or "@file|key=value|..." for a scene file of the repository
};

// Lattices of rising depth complexity, the default scene, the shared real meshes and the deep scenes.
std::vector<BenchScene> sorter_scenes();

struct ProjectedScene {
  SegmentLists lists;  // from the reference projector, in emission order
  TransferFunction tf;  // the scene's own
};

// The scene projected once, cached per scene name for the process.
const ProjectedScene& projected_scene(const BenchScene& scene);
inline const SegmentLists& scene_lists(const BenchScene& scene) { return projected_scene(scene).lists; }

}  // namespace strata::bench
