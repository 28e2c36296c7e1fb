// The reference projector: the paper's per-tetrahedron projection (§4.1) written plainly. Each cell's
// covered pixels are those inside the faces of one orientation (which tile its projection), tested pixel
// by pixel against exact edge functions; the ray through a covered pixel meets one face of each
// orientation, whose planes give the exit and entry.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/projector.hpp"
#include "projectors/cell_projector.hpp"
#include "projectors/coverage.hpp"

namespace strata {
namespace {

struct Fragment {
  double z, s;
};

template <class Emit>
void project_cell(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
                  std::size_t c, const Clip& clip, const Emit& emit) {
  const glm::uvec4 t = mesh.tets[c];
  std::array<glm::dvec3, 4> p;  // screen x, y (pixels) and depth
  std::array<SnappedPoint, 4> q;
  std::array<double, 4> s;
  cell_values(mesh, screen, c, p, s);
  double xmin = p[0].x, xmax = p[0].x, ymin = p[0].y, ymax = p[0].y;
  for (int k = 1; k < 4; ++k) {
    xmin = std::min(xmin, p[k].x), xmax = std::max(xmax, p[k].x);
    ymin = std::min(ymin, p[k].y), ymax = std::max(ymax, p[k].y);
  }
  // Reject cells whose box misses every pixel centre before snapping anything.
  if (xmax < 0.0 || ymax < 0.0 || xmin > camera.width || ymin > camera.height) return;
  check_screen_range(c, xmin, xmax, ymin, ymax);
  for (int k = 0; k < 4; ++k) q[k] = screen.snapped[t[k]];

  // Faces split by the sign of their snapped area; a face seen edge-on covers nothing.
  struct Face {
    std::array<int, 3> v;
    int orientation;
  };
  std::array<Face, 4> positive, negative;
  int npos = 0, nneg = 0;
  for (const auto& f : kFaces) {
    const __int128 a = orient2d(q[f[0]], q[f[1]], q[f[2]]);
    if (a > 0) positive[npos++] = {f, 1};
    if (a < 0) negative[nneg++] = {f, -1};
  }
  if (npos == 0) return;

  auto covers = [&](const Face& f, SnappedPoint centre) {
    for (int e = 0; e < 3; ++e) {
      int a = f.v[e], b = f.v[(e + 1) % 3];
      int orientation = f.orientation;
      if (t[a] > t[b]) std::swap(a, b), orientation = -orientation;
      if (!inside_edge(q[a], q[b], centre, orientation)) return false;
    }
    return true;
  };
  // Depth and scalar on the face's plane at the exact (unsnapped) pixel centre.
  auto interpolate = [&](const Face& f, double x, double y) {
    const glm::dvec3 &a = p[f.v[0]], &b = p[f.v[1]], &d = p[f.v[2]];
    const double area = (b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x);
    const double wb = ((x - a.x) * (d.y - a.y) - (y - a.y) * (d.x - a.x)) / area;
    const double wd = ((b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x)) / area;
    const double wa = 1.0 - wb - wd;
    return Fragment{wa * a.z + wb * b.z + wd * d.z, wa * s[f.v[0]] + wb * s[f.v[1]] + wd * s[f.v[2]]};
  };
  const double zlo = std::min({p[0].z, p[1].z, p[2].z, p[3].z}), zhi = std::max({p[0].z, p[1].z, p[2].z, p[3].z});
  const double slo = std::min({s[0], s[1], s[2], s[3]}), shi = std::max({s[0], s[1], s[2], s[3]});
  int64_t qx0 = q[0].x, qx1 = q[0].x, qy0 = q[0].y, qy1 = q[0].y;
  for (int k = 1; k < 4; ++k) {
    qx0 = std::min(qx0, q[k].x), qx1 = std::max(qx1, q[k].x);
    qy0 = std::min(qy0, q[k].y), qy1 = std::max(qy1, q[k].y);
  }
  const PixelSpan xs = centres_within(qx0, qx1, camera.width), ys = centres_within(qy0, qy1, camera.height);
  for (int j = std::max(ys.first, clip.y0); j <= std::min(ys.last, clip.y1); ++j) {
    for (int i = std::max(xs.first, clip.x0); i <= std::min(xs.last, clip.x1); ++i) {
      const SnappedPoint centre{pixel_centre(i), pixel_centre(j)};
      const Face* fp = nullptr;
      for (int k = 0; k < npos && !fp; ++k)
        if (covers(positive[k], centre)) fp = &positive[k];
      if (!fp) continue;
      const Face* fn = nullptr;
      for (int k = 0; k < nneg && !fn; ++k)
        if (covers(negative[k], centre)) fn = &negative[k];
      if (!fn) continue;  // impossible with exact arithmetic: both orientations tile the projection
      const Fragment a = interpolate(*fp, i + 0.5, j + 0.5);
      const Fragment b = interpolate(*fn, i + 0.5, j + 0.5);
      // The centre may lie a snap (< 1e-7 pixel) outside the faces whose planes give its values; the
      // clamp keeps even a face seen almost edge-on from reaching beyond the cell.
      Fragment back = a.z >= b.z ? a : b;
      Fragment front = a.z >= b.z ? b : a;
      back.z = std::clamp(back.z, zlo, zhi), front.z = std::clamp(front.z, zlo, zhi);
      back.s = std::clamp(back.s, slo, shi), front.s = std::clamp(front.s, slo, shi);
      emit(lists.list(i, j), make_segment(back.z, front.z, front.s, back.s));
    }
  }
}

// The cell driver's kernel interface around project_cell; the reference needs neither the list map's
// shortcuts nor a fill buffer.
struct ScalarKernel {
  template <class Emit>
  static void project(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
                      FillBuffer&, std::size_t c, const Clip& clip, const Emit& emit) {
    project_cell(mesh, screen, camera, lists, c, clip, emit);
  }
};

[[maybe_unused]] const bool registered = ProjectorRegistry::instance().add(
    {"scalar",
     "reference projector: plain C++, pixel by pixel against exact edge functions (top-left rule)",
     projector_params(), [](const ModuleEnv& env) { return std::make_unique<CellProjector<ScalarKernel>>(env.params); }});

}  // namespace
}  // namespace strata
