#include "core/mesh/mesh_source.hpp"

#include "core/error.hpp"

namespace strata {

Mesh load_mesh(const MeshSource& source, MeshFileInfo* info) {
  if (!source.generate.empty()) {
    Mesh m = generate_lattice(source.lattice);
    validate_mesh(m, "generated lattice");
    if (info) {
      info->format = "generated lattice";
      info->arrays = {m.scalar_name + " (point, 1 component)"};
    }
    return m;
  }
  MeshReadOptions options;
  options.scalar = source.scalar;
  return read_mesh(source.path, options, info);
}

}  // namespace strata
