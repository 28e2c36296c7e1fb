// The reference projector against direct 3-D ray casting (tests/geometry_oracle.hpp).
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "core/error.hpp"
#include "core/mesh/lattice_generator.hpp"
#include "core/mesh/mesh.hpp"
#include "core/projector.hpp"
#include "tests/geometry_oracle.hpp"
#include "tests/projector_support.hpp"
#include "tests/registered.hpp"

namespace strata {
namespace {

SegmentLists project(const std::string& projector, const Mesh& mesh, const Camera& camera, int tiles = 1) {
  auto p = make_test_projector(projector);
  return p->project(mesh, camera, TileLayout(camera.width, camera.height, tiles, tiles));
}

// Rays a hundredth of a pixel away in four directions: where all five rays meet the same faces, the
// pixel is far from every projected edge, so the 1/256-pixel snap of the coverage rule cannot matter.
constexpr double kNudge = 0.01;
const glm::dvec2 kOffsets[5] = {{0, 0}, {kNudge, 0}, {-kNudge, 0}, {0, kNudge}, {0, -kNudge}};

glm::dvec3 ray_origin(const Camera& c, int i, int j, glm::dvec2 off) {
  return c.pixel_origin(i, j) + off.x * c.pixel_size() * c.right - off.y * c.pixel_size() * c.up;
}

Camera camera_looking(const glm::dvec3& dir, const glm::dvec3& up, const MeshStats& stats, int size,
                      std::optional<glm::dvec3> target = std::nullopt) {
  CameraConfig cfg;
  cfg.direction = dir;
  cfg.up = up;
  cfg.target = target;
  return make_camera(cfg, size, size, stats);
}

struct TetCase {
  std::array<glm::dvec3, 4> v;
  std::array<double, 4> s;
};

void check_single_tet(const std::string& projector, const TetCase& tc, const Camera& cam) {
  Mesh mesh;
  for (int k = 0; k < 4; ++k) mesh.positions.emplace_back(tc.v[k]), mesh.scalars.push_back(float(tc.s[k]));
  mesh.tets.emplace_back(0, 1, 2, 3);
  validate_mesh(mesh, "test tet");
  std::array<glm::dvec3, 4> v;
  std::array<double, 4> s;
  for (int k = 0; k < 4; ++k) v[k] = glm::dvec3(mesh.positions[mesh.tets[0][k]]), s[k] = mesh.scalars[mesh.tets[0][k]];
  double scale = 0.0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) scale = std::max(scale, glm::length(v[a] - v[b]));
  scale += std::abs(cam.depth(v[0]));

  const SegmentLists lists = project(projector, mesh, cam);
  int interior = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const auto list = lists.list(lists.layout.list_index(i, j));
      ASSERT_LE(list.size(), 1u) << "pixel " << i << "," << j << " counted twice";
      int hits = 0;
      for (const auto& off : kOffsets) hits += oracle::ray_tet(ray_origin(cam, i, j, off), cam.direction, v).has_value();
      if (hits == 0) {
        EXPECT_TRUE(list.empty()) << "pixel " << i << "," << j << " covered, but its ray misses the cell";
        continue;
      }
      if (hits < 5) continue;  // within 1/100 pixel of the silhouette
      ++interior;
      ASSERT_EQ(list.size(), 1u) << "pixel " << i << "," << j << " inside the cell is not covered";
      const auto hit = *oracle::ray_tet(ray_origin(cam, i, j, {0, 0}), cam.direction, v);
      const glm::dvec3 o = ray_origin(cam, i, j, {0, 0});
      const Segment& seg = list[0];
      // The ray starts on the image plane (depth 0), so depth along it is its parameter t.
      EXPECT_NEAR(seg.z_back, hit.t_out, 1e-5 * scale) << i << "," << j;
      EXPECT_NEAR(seg.length, hit.t_out - hit.t_in, 1e-5 * scale) << i << "," << j;
      const double srange = 1.0 + std::abs(tc.s[0]) + std::abs(tc.s[1]) + std::abs(tc.s[2]) + std::abs(tc.s[3]);
      EXPECT_NEAR(seg.s_front, oracle::barycentric_value(v, s, o + hit.t_in * cam.direction), 1e-5 * srange);
      EXPECT_NEAR(seg.s_back, oracle::barycentric_value(v, s, o + hit.t_out * cam.direction), 1e-5 * srange);
    }
  EXPECT_GT(interior, 20) << "the test tetrahedron should cover a good many pixels";
}

class EveryProjector : public RegisteredProjectorTest {};

TEST_P(EveryProjector, SingleTetMatchesRayCastingInManyOrientations) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    TetCase tc;
    for (auto& p : tc.v) p = {u(rng), u(rng), u(rng)};
    for (auto& x : tc.s) x = 3.0 * u(rng);
    if (std::abs(signed_volume(tc.v[0], tc.v[1], tc.v[2], tc.v[3])) < 0.02) continue;
    Mesh m;
    for (auto& p : tc.v) m.positions.emplace_back(p);
    const MeshStats stats = compute_stats(m);
    glm::dvec3 dir{u(rng), u(rng), u(rng)};
    if (trial == 0) dir = {0, 0, 1};  // looking straight along an axis
    if (trial == 1) dir = {1, 0, 0};
    // Trial 2 puts the image plane well behind the cell: every depth is negative, which is ordinary.
    std::optional<glm::dvec3> target;
    if (trial == 2) target = glm::dvec3(0.0) + 10.0 * glm::normalize(dir);
    const glm::dvec3 up = std::abs(glm::normalize(dir).z) > 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    SCOPED_TRACE("trial " + std::to_string(trial));
    check_single_tet(GetParam(), tc, camera_looking(dir, up, stats, 48, target));
  }
}

TEST_P(EveryProjector, NegativeDepthIsRendered) {
  Mesh m;
  m.positions = {{0, 0, -5}, {1, 0, -5}, {0, 1, -5}, {0, 0, -4}};
  m.scalars = {0, 1, 2, 3};
  m.tets = {{0, 1, 2, 3}};
  validate_mesh(m, "test");
  CameraConfig cfg;
  cfg.direction = {0, 0, 1};
  cfg.up = {0, 1, 0};
  cfg.target = glm::dvec3(0.3, 0.3, 0.0);
  cfg.height = 1.5;
  const Camera cam = make_camera(cfg, 32, 32, compute_stats(m));
  const SegmentLists lists = project(GetParam(), m, cam);
  ASSERT_GT(lists.segments.size(), 50u);
  for (const auto& s : lists.segments) EXPECT_LE(s.z_back, -4.0 + 1e-6);
}

// Per pixel, the lattice's segments sorted back to front, and what the oracle says about the solid.
struct LatticeCheck {
  Mesh mesh;
  LatticeOptions options;
};

// The solid of a lattice is the union of its kept cubes; its chord along a ray is the sum of the cubes'
// slab chords, and the pixel is regular when all five nudged rays cross the same cubes through the
// same faces.
struct Chord {
  double length = 0.0;
  std::vector<std::array<int, 3>> crossings;  // cube, entry side, exit side
};

Chord solid_chord(const LatticeOptions& o, const std::vector<bool>& kept, const glm::dvec3& origin, const glm::dvec3& d) {
  Chord c;
  const glm::dvec3 h = (o.box_max - o.box_min) / glm::dvec3(o.cells[0], o.cells[1], o.cells[2]);
  int id = 0;
  for (int k = 0; k < o.cells[2]; ++k)
    for (int j = 0; j < o.cells[1]; ++j)
      for (int i = 0; i < o.cells[0]; ++i, ++id) {
        if (!kept[id]) continue;
        const glm::dvec3 lo = o.box_min + glm::dvec3(i, j, k) * h;
        if (auto s = oracle::ray_box(origin, d, lo, lo + h)) {
          c.length += s->t_out - s->t_in;
          c.crossings.push_back({id, s->axis_in, s->axis_out});
        }
      }
  return c;
}

void check_lattice(const std::string& projector, const LatticeOptions& o, const Camera& cam) {
  Mesh mesh = generate_lattice(o);
  validate_mesh(mesh, "lattice");
  // Which cubes survived the variant: a cube is kept when any tetrahedron has its centroid inside it.
  const glm::dvec3 h = (o.box_max - o.box_min) / glm::dvec3(o.cells[0], o.cells[1], o.cells[2]);
  std::vector<bool> kept(static_cast<std::size_t>(o.cells[0]) * o.cells[1] * o.cells[2], false);
  for (const auto& t : mesh.tets) {
    glm::dvec3 c(0.0);
    for (int k = 0; k < 4; ++k) c += 0.25 * glm::dvec3(mesh.positions[t[k]]);
    const glm::ivec3 idx = glm::ivec3(glm::floor((c - o.box_min) / h));
    kept[(idx.z * o.cells[1] + idx.y) * o.cells[0] + idx.x] = true;
  }
  const double size = glm::length(o.box_max - o.box_min);
  const SegmentLists lists = project(projector, mesh, cam, 3);
  int regular = 0, covered = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      auto span = lists.list(lists.layout.list_index(i, j));
      std::vector<Segment> l(span.begin(), span.end());
      std::sort(l.begin(), l.end(), visibility_before);
      const Chord centre = solid_chord(o, kept, ray_origin(cam, i, j, {0, 0}), cam.direction);
      bool is_regular = true;
      for (int k = 1; k < 5; ++k)
        is_regular &= solid_chord(o, kept, ray_origin(cam, i, j, kOffsets[k]), cam.direction).crossings == centre.crossings;
      double sum = 0.0;
      for (const auto& s : l) sum += s.length;
      covered += !l.empty();
      // Never two segments over the same stretch of ray: each segment's front is at or behind the next one's back.
      for (std::size_t k = 1; k < l.size(); ++k)
        ASSERT_GE(l[k - 1].z_back - l[k - 1].length, l[k].z_back - 1e-5 * size) << "overlap at " << i << "," << j;
      if (!is_regular) continue;
      ++regular;
      ASSERT_NEAR(sum, centre.length, 1e-5 * size) << "pixel " << i << "," << j << " (" << l.size() << " segments)";
      if (o.variant == "solid" && !l.empty()) {
        // A convex solid: no gaps along the ray either.
        for (std::size_t k = 1; k < l.size(); ++k)
          ASSERT_NEAR(l[k - 1].z_back - l[k - 1].length, l[k].z_back, 1e-5 * size) << "gap at " << i << "," << j;
      }
    }
  EXPECT_GT(regular, cam.width * cam.height / 2);
  EXPECT_GT(covered, cam.width * cam.height / 8);
}

Camera oblique_camera(const LatticeOptions& o, int size) {
  Mesh box;
  box.positions = {glm::vec3(o.box_min), glm::vec3(o.box_max)};
  return camera_looking({0.37, -0.52, 0.77}, {0.1, 0.2, 1.0}, compute_stats(box), size);
}

TEST_P(EveryProjector, LatticeChordsAddUpWithoutCracksOrOverlaps) {
  LatticeOptions o;
  o.cells = {5, 4, 6};
  o.box_min = {-0.7, -1.0, -0.9};
  o.box_max = {1.1, 0.8, 1.0};
  check_lattice(GetParam(), o, oblique_camera(o, 80));
}

TEST_P(EveryProjector, LatticeWithHoleChordsAddUp) {
  LatticeOptions o;
  o.cells = {6, 6, 6};
  o.variant = "hole";
  check_lattice(GetParam(), o, oblique_camera(o, 80));
}

TEST_P(EveryProjector, SplitLatticeChordsAddUp) {
  LatticeOptions o;
  o.cells = {7, 5, 5};
  o.variant = "split";
  check_lattice(GetParam(), o, oblique_camera(o, 80));
}

TEST_P(EveryProjector, AxisAlignedLatticeHasNoCracksOnExactEdges) {
  // Looking straight down an axis, pixel centres fall exactly on projected edges and vertices: the
  // top-left rule must give each of them to exactly one cell of every column.
  LatticeOptions o;
  o.cells = {4, 4, 4};
  Mesh mesh = generate_lattice(o);
  validate_mesh(mesh, "lattice");
  CameraConfig cfg;
  cfg.direction = {0, 0, -1};
  cfg.up = {0, 1, 0};
  // 16 pixels over 4 cells with centres at −1 + k/8: every fourth centre on a cell edge or vertex,
  // and others on the cubes' face diagonals.
  cfg.target = glm::dvec3(-0.0625, 0.0625, 0.0);
  cfg.height = 2.0;
  const Camera cam = make_camera(cfg, 16, 16, compute_stats(mesh));
  const SegmentLists lists = project(GetParam(), mesh, cam);
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      double sum = 0.0;
      for (const auto& s : lists.list(lists.layout.list_index(i, j))) sum += s.length;
      const glm::dvec3 p = cam.pixel_origin(i, j);
      if (std::abs(p.x) < 1.0 && std::abs(p.y) < 1.0)
        EXPECT_NEAR(sum, 2.0, 1e-6) << "pixel " << i << "," << j << " at " << p.x << "," << p.y;
      else  // on the boundary of the box: in or out, but never half
        EXPECT_TRUE(std::abs(sum) < 1e-6 || std::abs(sum - 2.0) < 1e-6) << "pixel " << i << "," << j;
    }
}

TEST_P(EveryProjector, CellsBeyondExactRangeAreRejectedOrReported) {
  // A camera 10^-9 wide over a lattice of 2 units: cells lie billions of pixels from the image centre.
  LatticeOptions o;
  o.cells = {3, 3, 3};
  const Mesh mesh = generate_lattice(o);
  CameraConfig cfg;
  cfg.direction = {0, 0, -1};
  cfg.up = {0, 1, 0};
  cfg.height = 1e-9;
  // Looking beside the mesh, every cell misses the image: nothing is drawn and nothing is wrong.
  cfg.target = glm::dvec3(5.0, 5.0, 0.0);
  const SegmentLists none = project(GetParam(), mesh, make_camera(cfg, 16, 16, compute_stats(mesh)));
  EXPECT_EQ(none.segments.size(), 0u);
  // Looking into it, the cells over the image reach beyond exact arithmetic: a clear error, no image.
  cfg.target = glm::dvec3(0.1, 0.1, 0.0);
  try {
    project(GetParam(), mesh, make_camera(cfg, 16, 16, compute_stats(mesh)));
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than 2^30 pixels"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryProjector, testing::ValuesIn(registered_names<Projector>()),
                         [](const auto& info) { return info.param; });

TEST_P(EveryProjector, TileGroupingKeepsEverySegment) {
  LatticeOptions o;
  o.cells = {3, 3, 3};
  Mesh mesh = generate_lattice(o);
  validate_mesh(mesh, "lattice");
  const Camera cam = oblique_camera(o, 37);
  const SegmentLists one = project(GetParam(), mesh, cam, 1);
  const SegmentLists many = project(GetParam(), mesh, cam, 4);
  ASSERT_EQ(one.segments.size(), many.segments.size());
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      auto a = one.list(one.layout.list_index(i, j));
      auto b = many.list(many.layout.list_index(i, j));
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(std::memcmp(&a[k], &b[k], sizeof(Segment)), 0);
    }
}

}  // namespace
}  // namespace strata
