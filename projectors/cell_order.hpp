#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/mesh/mesh.hpp"

namespace strata {

// The order in which a projector visits cells. "incoming": as stored in the mesh. "centroid": back to
// front by centroid depth for this view, as HAVS orders cells, so that each pixel's list arrives nearly
// in visibility order (what makes a k-buffer viable). Ties keep mesh order, so the order is a function
// of the mesh and the camera alone.
enum class CellOrder { incoming, centroid };

CellOrder parse_cell_order(const std::string& name);
const char* to_string(CellOrder order);

// Cell indices in visiting order (for `incoming`, empty: visit 0..n−1), found on `threads` threads (0: all
// cores); the order does not depend on the thread count.
std::vector<uint32_t> cell_order(const Mesh& mesh, const Camera& camera, CellOrder order, int threads);
// Bytes per cell the centroid sort holds besides its result while it runs (a frame's peak counts them).
constexpr std::size_t kCellOrderScratchBytes = 2 * sizeof(uint64_t);

}  // namespace strata
