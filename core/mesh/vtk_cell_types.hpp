#pragma once
// VTK's cell types (vtkCellType.h) as both VTK readers take them: the volume cells they draw, and the
// name of every type for the messages that refuse the rest.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/mesh/cell_split.hpp"

namespace strata::vtk {

struct VolumeCell {
  int type;
  std::uint64_t points;  // as stored
  CellShape shape;
  std::string_view name, plural_name;
  std::array<int, 8> corners;  // stored position of each corner, in VTK's hexahedron/wedge/pyramid order
};

// The cell types drawn as tetrahedra: plain and quadratic tetrahedra (the latter by their corners), and
// from kVoxel on the linear cells that are split.
inline constexpr VolumeCell kVolumeCells[] = {
    {10, 4, CellShape::tetrahedron, "tetrahedron", "tetrahedra", {0, 1, 2, 3}},
    {24, 10, CellShape::tetrahedron, "quadratic tetrahedron", "quadratic tetrahedra", {0, 1, 2, 3}},
    // A voxel's faces are axis-aligned and its vertices numbered row by row.
    {11, 8, CellShape::hexahedron, "voxel", "voxels", {0, 1, 3, 2, 4, 5, 7, 6}},
    {12, 8, CellShape::hexahedron, "hexahedron", "hexahedra", {0, 1, 2, 3, 4, 5, 6, 7}},
    {13, 6, CellShape::wedge, "wedge", "wedges", {0, 1, 2, 3, 4, 5}},
    {14, 5, CellShape::pyramid, "pyramid", "pyramids", {0, 1, 2, 3, 4}},
};
inline constexpr std::size_t kTetra = 0, kQuadraticTetra = 1, kVoxel = 2;  // indices into kVolumeCells

// kVolumeCells as the messages refusing another type list them.
inline constexpr std::string_view kVolumeCellList =
    "tetrahedra (10, 24), voxels (11), hexahedra (12), wedges (13) and pyramids (14)";

// The entry of kVolumeCells for `type`, or none.
const VolumeCell* find_volume_cell(std::int64_t type);

// "type 12 (VTK_HEXAHEDRON)"; "type 99" for a number VTK gives no name.
std::string cell_type_label(std::int64_t type);

}  // namespace strata::vtk
