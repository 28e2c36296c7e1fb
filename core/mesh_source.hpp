#pragma once
#include "mesh_reader.hpp"
#include "scene.hpp"

namespace strata {

// The scene's mesh, read from its file or generated, validated either way.
Mesh load_mesh(const MeshSource& source, MeshFileInfo* info = nullptr);

}  // namespace strata
