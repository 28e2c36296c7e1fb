#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "core/mesh/mesh.hpp"

namespace strata {

// The built-in scene: n³ cubes over a box, 6 tetrahedra each (Kuhn's split along the main diagonal, the
// same in every cube, so neighbouring cubes share faces split the same way: a conforming mesh).
struct LatticeOptions {
  std::array<int, 3> cells{16, 16, 16};
  glm::dvec3 box_min{-1.0}, box_max{1.0};
  std::string field = "blobs";    // blobs | marschner_lobb | ramp | constant
  std::string variant = "solid";  // solid | hole (spherical void) | split (two disconnected halves)
  double jitter = 0.0;            // interior vertices moved by up to this fraction of a cell, seeded
  uint64_t seed = 1;
};

Mesh generate_lattice(const LatticeOptions& options);

// Which cells of the full lattice a part keeps: called with the cell's index among the full lattice's
// cells (in generation order) and its cube's (i, j, k).
using LatticeCellFilter = std::function<bool(uint64_t cell, int i, int j, int k)>;

// Only the cells `keep` accepts, with just the points they use (renumbered in first-use order). Parts
// of one lattice share point positions and scalars bit for bit, whoever generates them.
Mesh generate_lattice(const LatticeOptions& options, const LatticeCellFilter& keep);

// The number of cells the full lattice has (after its variant removes some).
uint64_t lattice_cell_count(const LatticeOptions& options);

// The field alone, at a world point of the box (for tests and for the generator).
double lattice_field(const LatticeOptions& options, const glm::dvec3& p);

}  // namespace strata
