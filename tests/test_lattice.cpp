#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "core/mesh/lattice_generator.hpp"
#include "core/mesh/mesh.hpp"

namespace strata {
namespace {

// Faces keyed by their sorted vertex triple: a conforming mesh has every face in one or two cells.
std::map<std::array<uint32_t, 3>, int> face_counts(const Mesh& m) {
  std::map<std::array<uint32_t, 3>, int> faces;
  for (const auto& t : m.tets)
    for (int skip = 0; skip < 4; ++skip) {
      std::array<uint32_t, 3> f;
      int n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != skip) f[n++] = t[k];
      std::sort(f.begin(), f.end());
      ++faces[f];
    }
  return faces;
}

TEST(Lattice, ConformingWithExactVolume) {
  LatticeOptions o;
  o.cells = {3, 4, 5};
  o.box_min = {0, 0, 0};
  o.box_max = {3, 2, 1};
  Mesh m = generate_lattice(o);
  const ValidationReport v = validate_mesh(m, "lattice");
  EXPECT_EQ(v.reoriented, 0u);
  EXPECT_EQ(v.zero_volume_removed, 0u);
  EXPECT_EQ(m.tets.size(), 3u * 4 * 5 * 6);
  const MeshStats s = compute_stats(m);
  EXPECT_NEAR(s.total_volume, 6.0, 1e-9);
  EXPECT_GT(s.min_volume, 0.0);
  EXPECT_EQ(s.components, 1u);
  std::size_t boundary = 0;
  for (const auto& [f, n] : face_counts(m)) {
    ASSERT_LE(n, 2);
    boundary += n == 1;
  }
  // Each boundary square is split into two triangles.
  EXPECT_EQ(boundary, 2u * 2 * (3 * 4 + 4 * 5 + 3 * 5));
}

TEST(Lattice, VariantsHaveTheirTopology) {
  LatticeOptions o;
  o.cells = {8, 8, 8};
  o.variant = "split";
  Mesh split = generate_lattice(o);
  EXPECT_EQ(compute_stats(split).components, 2u);
  o.variant = "hole";
  Mesh hole = generate_lattice(o);
  const MeshStats hs = compute_stats(hole);
  EXPECT_EQ(hs.components, 1u);
  EXPECT_LT(hs.total_volume, 8.0 - 0.5 * (4.0 / 3.0) * 3.14159 * 0.6 * 0.6 * 0.6);
}

TEST(Lattice, JitterIsSeededAndKeepsCellsValid) {
  LatticeOptions o;
  o.cells = {6, 6, 6};
  o.jitter = 0.2;
  o.seed = 5;
  Mesh a = generate_lattice(o), b = generate_lattice(o);
  EXPECT_EQ(a.positions, b.positions);
  o.seed = 6;
  Mesh c = generate_lattice(o);
  EXPECT_NE(a.positions, c.positions);
  const ValidationReport v = validate_mesh(a, "lattice");
  EXPECT_EQ(v.reoriented, 0u);
  EXPECT_EQ(v.zero_volume_removed, 0u);
  EXPECT_NEAR(compute_stats(a).total_volume, 8.0, 1e-9);  // only interior vertices move
}

TEST(Lattice, FieldsHaveTheirValues) {
  LatticeOptions o;
  o.field = "ramp";
  EXPECT_DOUBLE_EQ(lattice_field(o, {-1, 0.3, 0.2}), 0.0);
  EXPECT_DOUBLE_EQ(lattice_field(o, {0, 0.3, 0.2}), 0.5);
  o.field = "constant";
  EXPECT_DOUBLE_EQ(lattice_field(o, {0.1, 0.2, 0.3}), 1.0);
  o.field = "marschner_lobb";
  // At the centre: (1 − sin 0 + α(1 + cos(2π·6·cos 0)))/(2(1 + α)) = (1 + 0.5)/2.5.
  EXPECT_NEAR(lattice_field(o, {0, 0, 0}), 0.6, 1e-12);
  o.field = "nope";
  EXPECT_THROW(generate_lattice(o), std::exception);
}

}  // namespace
}  // namespace strata
