#include <gtest/gtest.h>

#include <iterator>
#include <string>
#include <utility>

#include "core/mesh/scalar_choice.hpp"
#include "core/mesh/vtk_cell_types.hpp"

namespace strata {
namespace {

MeshReadOptions asking_for(std::string name) {
  MeshReadOptions o;
  o.scalar = std::move(name);
  return o;
}

TEST(ScalarChoice, FirstPointArrayElseFirstCellArray) {
  ScalarChoice c{MeshReadOptions{}};
  EXPECT_FALSE(c.made());
  EXPECT_TRUE(c.offer("c1", ScalarLocation::cell));
  EXPECT_TRUE(c.made());
  EXPECT_FALSE(c.offer("c2", ScalarLocation::cell));
  EXPECT_TRUE(c.offer("p1", ScalarLocation::point));
  EXPECT_FALSE(c.offer("p2", ScalarLocation::point));
  EXPECT_FALSE(c.offer("c3", ScalarLocation::cell));
}

TEST(ScalarChoice, NameAskedForRulesOutTheRest) {
  ScalarChoice c{asking_for("t")};
  EXPECT_FALSE(c.offer("p", ScalarLocation::point));
  EXPECT_FALSE(c.made());
  EXPECT_TRUE(c.offer("t", ScalarLocation::cell));
  // A point array of that name after a cell array of it still outranks it.
  EXPECT_TRUE(c.offer("t", ScalarLocation::point));
  EXPECT_FALSE(c.offer("t", ScalarLocation::point));
}

TEST(ScalarChoice, ExactArrayOnly) {
  ScalarChoice c{"t", ScalarLocation::cell};
  EXPECT_FALSE(c.offer("t", ScalarLocation::point));
  EXPECT_FALSE(c.offer("u", ScalarLocation::cell));
  EXPECT_TRUE(c.offer("t", ScalarLocation::cell));
  EXPECT_FALSE(c.offer("t", ScalarLocation::cell));

  // An unnamed array is matched by its (empty) name, not taken as "any name".
  ScalarChoice unnamed{"", ScalarLocation::point};
  EXPECT_FALSE(unnamed.offer("p", ScalarLocation::point));
  EXPECT_TRUE(unnamed.offer("", ScalarLocation::point));
}

// The readers count and report cells by these indices and map corners through the table.
TEST(VtkCellTypes, VolumeCellTable) {
  EXPECT_EQ(vtk::kVolumeCells[vtk::kTetra].type, 10);
  EXPECT_EQ(vtk::kVolumeCells[vtk::kQuadraticTetra].type, 24);
  EXPECT_EQ(vtk::kVolumeCells[vtk::kVoxel].type, 11);
  for (std::size_t k = 0; k < std::size(vtk::kVolumeCells); ++k) {
    const vtk::VolumeCell& cell = vtk::kVolumeCells[k];
    EXPECT_EQ(vtk::find_volume_cell(cell.type), &cell);
    EXPECT_EQ(cell.shape != CellShape::tetrahedron, k >= vtk::kVoxel) << cell.name;
    const int corners = corner_count(cell.shape);
    EXPECT_EQ(cell.points, k == vtk::kQuadraticTetra ? 10u : static_cast<std::uint64_t>(corners)) << cell.name;
    unsigned seen = 0;
    for (int i = 0; i < corners; ++i) seen |= 1u << cell.corners[i];
    EXPECT_EQ(seen, (1u << corners) - 1) << cell.name << ": corners are not a permutation of 0.." << corners - 1;
  }
  for (int type : {0, 1, 3, 5, 9, 25, 42, 99, -1}) EXPECT_EQ(vtk::find_volume_cell(type), nullptr) << type;
}

TEST(VtkCellTypes, Labels) {
  EXPECT_EQ(vtk::cell_type_label(12), "type 12 (VTK_HEXAHEDRON)");
  EXPECT_EQ(vtk::cell_type_label(81), "type 81 (VTK_BEZIER_PYRAMID)");
  EXPECT_EQ(vtk::cell_type_label(99), "type 99");
  EXPECT_EQ(vtk::cell_type_label(-1), "type -1");
}

}  // namespace
}  // namespace strata
