#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "mesh.hpp"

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

// The field alone, at a world point of the box (for tests and for the generator).
double lattice_field(const LatticeOptions& options, const glm::dvec3& p);

}  // namespace strata
