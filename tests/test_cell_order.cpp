// The centroid visiting order (a threaded LSD radix sort of the cells' centroid depths) against
// std::stable_sort of the same depths: back to front, ties in mesh order, whatever the thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "core/mesh/mesh_source.hpp"
#include "core/pipeline/pipeline.hpp"
#include "projectors/cell_order.hpp"

namespace strata {
namespace {

TEST(CellOrder, CentroidIsAStableSortBackToFront) {
  // 384,000 cells: several of the sort's chunks. Looking down an axis of an unjittered lattice, whole
  // layers of cells share a depth, so the ties are many; the jittered one has nearly none.
  struct Case {
    const char* text;
    bool many_ties;
  };
  for (const auto& [text, many_ties] :
       {Case{"[mesh]\ngenerate = \"lattice\"\ncells = 40\n[camera]\ndirection = [0, 0, -1]\nup = [0, 1, 0]\n", true},
        Case{"[mesh]\ngenerate = \"lattice\"\ncells = 40\njitter = 0.2\nseed = 2\n[camera]\ndirection = [0.4, -0.7, -0.6]\n", false}}) {
    const Scene scene = parse_scene(toml::parse(std::string(text) + "[image]\nwidth = 64\nheight = 64\n"), ".");
    const Mesh mesh = load_mesh(scene.mesh);
    const Camera camera = make_camera(scene.camera, scene.width, scene.height, compute_stats(mesh));
    std::vector<float> depth(mesh.tets.size());
    for (std::size_t c = 0; c < depth.size(); ++c) {
      glm::dvec3 centroid(0.0);
      for (int k = 0; k < 4; ++k) centroid += glm::dvec3(mesh.positions[mesh.tets[c][k]]);
      depth[c] = static_cast<float>(camera.depth(0.25 * centroid));
    }
    std::vector<uint32_t> expected(depth.size());
    std::iota(expected.begin(), expected.end(), 0u);
    std::stable_sort(expected.begin(), expected.end(), [&](uint32_t a, uint32_t b) { return depth[a] > depth[b]; });
    std::size_t ties = 0;
    for (std::size_t i = 1; i < expected.size(); ++i) ties += depth[expected[i]] == depth[expected[i - 1]];
    if (many_ties) {
      EXPECT_GT(ties, depth.size() / 2);
    }
    for (int threads : {1, 2, 3}) EXPECT_EQ(cell_order(mesh, camera, CellOrder::centroid, threads), expected) << text << threads;
    EXPECT_TRUE(cell_order(mesh, camera, CellOrder::incoming, 2).empty());
  }
}

}  // namespace
}  // namespace strata
