#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/scene.hpp"

namespace strata {

// How the mesh is split between projection ranks (the paper's arbitrary partition, §3): contiguous runs
// of cells, cells dealt at random (seeded), or slabs along x (of cubes for a lattice, of centroids for a
// file). A part may be non-convex, holed or disconnected.
enum class Partition { contiguous, random, spatial };

Partition parse_partition(const std::string& name);
const char* to_string(Partition p);

// Part `index` of `parts`. A generated lattice generates only that part; a file is read whole by each rank
// and cut (the file's memory is released before rendering).
Mesh load_mesh_part(const MeshSource& source, Partition partition, int index, int parts, uint64_t seed,
                    MeshFileInfo* info = nullptr);

// The cells `cells` of `mesh` (in that order) with just the points they use, renumbered.
Mesh extract_cells(const Mesh& mesh, const std::vector<uint32_t>& cells);

}  // namespace strata
