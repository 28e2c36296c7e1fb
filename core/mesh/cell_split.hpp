#pragma once
// Cells other than tetrahedra, split into tetrahedra conformingly: every quadrilateral face is cut along
// the diagonal through its vertex of lowest global index, so the two cells sharing a face cut it the
// same way (after Dompierre et al., "How to subdivide pyramids, prisms and hexahedra into tetrahedra",
// 1999). Vertex orders are VTK's (hexahedron 0-3 bottom, 4-7 top; wedge 0-2 and 3-5; pyramid base 0-3,
// apex 4); Gmsh readers map theirs first.
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace strata {

enum class CellShape { tetrahedron, pyramid, wedge, hexahedron };

// Appends the tetrahedra of one cell (`v`: its global vertex indices, 4, 5, 6 or 8 of them) to `out`.
// A hexahedron whose faces' diagonals admit no split into tetrahedra on its own vertices gets one new
// vertex at its centre: its index is appended to `positions`, and `scalars` (point data, or empty) gets
// the mean of the corners. Orientation is not fixed here (validate_mesh re-orients).
void split_cell(CellShape shape, std::span<const uint32_t> v, std::vector<glm::uvec4>& out, std::vector<glm::vec3>& positions,
                std::vector<float>* point_scalars);

// How many tetrahedra a cell of this shape can become at most (for sizing before reading).
int max_tetrahedra(CellShape shape);

// How many vertices a cell of this shape has: 4, 5, 6 or 8.
int corner_count(CellShape shape);

}  // namespace strata
