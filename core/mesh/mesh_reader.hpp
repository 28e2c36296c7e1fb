#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace strata {

struct MeshReadOptions {
  // Name of the point or cell array to render. Empty: the first point array, else the first cell array.
  std::string scalar;
};

// What a reader found in a file, for `strata info` and for error messages.
struct MeshFileInfo {
  std::string format;               // e.g. "VTK legacy 4.2 BINARY"
  std::vector<std::string> arrays;  // every data array, e.g. "laplace (point, 1 component)"
  std::vector<std::string> notes;   // conversions applied, e.g. "vector array 'v' rendered as magnitude"
};

// Reads any supported mesh file (format chosen by extension, else by content) and validates it.
Mesh read_mesh(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info = nullptr);

// VTK legacy UNSTRUCTURED_GRID (ASCII or big-endian BINARY; classic CELLS or 5.1 OFFSETS/CONNECTIVITY).
// Not validated: read_mesh() does that for every format.
Mesh read_vtk_legacy(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info);

// VTK XML UnstructuredGrid (.vtu): ascii, base64 binary (inline), raw appended, zlib-compressed, as
// ParaView writes. Hexahedra, wedges and pyramids split conformingly; quadratic tetrahedra keep their
// corners.
Mesh read_vtu(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info);

// Gmsh .msh 2.2 and 4.1, ASCII or binary: tetrahedra (and hexahedra, prisms, pyramids split, second-order
// tetrahedra by their corners); the scalar from a $NodeData (or $ElementData) view chosen by name.
Mesh read_gmsh(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info);

// TetGen .node/.ele pair (either path given): the scalar is a node attribute (`attr0`, `attr1`, ...).
Mesh read_tetgen(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info);

// VTU with the scalar as point or cell data, raw appended binary data.
void write_vtu(const std::filesystem::path& path, const Mesh& mesh);

enum class VtkEncoding { ascii, binary };
enum class VtkLayout { classic, offsets };  // version 4.2 CELLS lists, or version 5.1 OFFSETS/CONNECTIVITY

// Writes `mesh` as VTK legacy UNSTRUCTURED_GRID with its scalar as POINT_DATA or CELL_DATA SCALARS.
void write_vtk_legacy(const std::filesystem::path& path, const Mesh& mesh, VtkEncoding encoding,
                      VtkLayout layout = VtkLayout::classic);

}  // namespace strata
