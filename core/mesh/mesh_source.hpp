#pragma once
#include <filesystem>
#include <string>

#include "core/mesh/lattice_generator.hpp"
#include "core/mesh/mesh_reader.hpp"

namespace strata {

// Where a scene's mesh comes from: a file, or a generator with its options.
struct MeshSource {
  std::filesystem::path path;  // absolute; empty when generated
  std::string generate;        // generator name ("lattice"), empty when read from a file
  std::string scalar;          // array to render; empty: the first
  LatticeOptions lattice;
};

// The scene's mesh, read from its file or generated, validated either way.
Mesh load_mesh(const MeshSource& source, MeshFileInfo* info = nullptr);

}  // namespace strata
