#pragma once
// The scenes the benchmarks share: each projected once, its lists kept for every method to sort.
#include <string>
#include <vector>

#include "segment_lists.hpp"

namespace strata::bench {

struct BenchScene {
  std::string name;
  std::string toml;  // scene text; mesh paths absolute
};

// Lattices of rising depth complexity, the default scene, and the shared real meshes.
std::vector<BenchScene> sorter_scenes();

// The scene's lists from the reference projector, cached per scene name for the process.
const SegmentLists& scene_lists(const BenchScene& scene);

}  // namespace strata::bench
