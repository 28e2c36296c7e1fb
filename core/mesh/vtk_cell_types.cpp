#include "core/mesh/vtk_cell_types.hpp"

#include <utility>

namespace strata::vtk {

namespace {

constexpr std::pair<int, std::string_view> kCellTypeNames[] = {
    {0, "VTK_EMPTY_CELL"},
    {1, "VTK_VERTEX"},
    {2, "VTK_POLY_VERTEX"},
    {3, "VTK_LINE"},
    {4, "VTK_POLY_LINE"},
    {5, "VTK_TRIANGLE"},
    {6, "VTK_TRIANGLE_STRIP"},
    {7, "VTK_POLYGON"},
    {8, "VTK_PIXEL"},
    {9, "VTK_QUAD"},
    {10, "VTK_TETRA"},
    {11, "VTK_VOXEL"},
    {12, "VTK_HEXAHEDRON"},
    {13, "VTK_WEDGE"},
    {14, "VTK_PYRAMID"},
    {15, "VTK_PENTAGONAL_PRISM"},
    {16, "VTK_HEXAGONAL_PRISM"},
    {21, "VTK_QUADRATIC_EDGE"},
    {22, "VTK_QUADRATIC_TRIANGLE"},
    {23, "VTK_QUADRATIC_QUAD"},
    {24, "VTK_QUADRATIC_TETRA"},
    {25, "VTK_QUADRATIC_HEXAHEDRON"},
    {26, "VTK_QUADRATIC_WEDGE"},
    {27, "VTK_QUADRATIC_PYRAMID"},
    {28, "VTK_BIQUADRATIC_QUAD"},
    {29, "VTK_TRIQUADRATIC_HEXAHEDRON"},
    {30, "VTK_QUADRATIC_LINEAR_QUAD"},
    {31, "VTK_QUADRATIC_LINEAR_WEDGE"},
    {32, "VTK_BIQUADRATIC_QUADRATIC_WEDGE"},
    {33, "VTK_BIQUADRATIC_QUADRATIC_HEXAHEDRON"},
    {34, "VTK_BIQUADRATIC_TRIANGLE"},
    {35, "VTK_CUBIC_LINE"},
    {36, "VTK_QUADRATIC_POLYGON"},
    {37, "VTK_TRIQUADRATIC_PYRAMID"},
    {41, "VTK_CONVEX_POINT_SET"},
    {42, "VTK_POLYHEDRON"},
    {68, "VTK_LAGRANGE_CURVE"},
    {69, "VTK_LAGRANGE_TRIANGLE"},
    {70, "VTK_LAGRANGE_QUADRILATERAL"},
    {71, "VTK_LAGRANGE_TETRAHEDRON"},
    {72, "VTK_LAGRANGE_HEXAHEDRON"},
    {73, "VTK_LAGRANGE_WEDGE"},
    {74, "VTK_LAGRANGE_PYRAMID"},
    {75, "VTK_BEZIER_CURVE"},
    {76, "VTK_BEZIER_TRIANGLE"},
    {77, "VTK_BEZIER_QUADRILATERAL"},
    {78, "VTK_BEZIER_TETRAHEDRON"},
    {79, "VTK_BEZIER_HEXAHEDRON"},
    {80, "VTK_BEZIER_WEDGE"},
    {81, "VTK_BEZIER_PYRAMID"},
};

}  // namespace

const VolumeCell* find_volume_cell(std::int64_t type) {
  for (const VolumeCell& c : kVolumeCells)
    if (c.type == type) return &c;
  return nullptr;
}

std::string cell_type_label(std::int64_t type) {
  std::string label = "type " + std::to_string(type);
  for (const auto& [id, name] : kCellTypeNames)
    if (id == type) return label + " (" + std::string(name) + ")";
  return label;
}

}  // namespace strata::vtk
