#include "projectors/coverage.hpp"

#include <algorithm>
#include <string>

#include "core/error.hpp"

namespace strata {

void check_screen_range(std::size_t cell, double xmin, double xmax, double ymin, double ymax) {
  if (std::max({-xmin, xmax, -ymin, ymax}) > kMaxScreenCoordinate) throw_far_cell(cell);
}

void throw_far_cell(std::size_t cell) {
  throw Error("cell " + std::to_string(cell) + " projects more than 2^30 pixels away from the image centre; "
              "the camera height is too small for this mesh");
}

}  // namespace strata
