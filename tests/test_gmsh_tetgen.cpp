#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/mesh/cell_split.hpp"
#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "tests/scratch_dir.hpp"

namespace fs = std::filesystem;
using testing::HasSubstr;
using testing::StartsWith;

namespace {

const fs::path kData = STRATA_TEST_DATA_DIR;

class MeshFiles : public strata::testing_support::ScratchDirTest {
 protected:
  MeshFiles() : ScratchDirTest("strata_gmsh_") {}
};

// What a renderer gets: the reader's mesh after validation.
strata::Mesh load_gmsh(const fs::path& p, const std::string& scalar = "", strata::MeshFileInfo* info = nullptr) {
  strata::MeshFileInfo local;
  strata::Mesh m = strata::read_gmsh(p, {scalar}, info ? info : &local);
  strata::validate_mesh(m, p.string());
  return m;
}

strata::Mesh load_tetgen(const fs::path& p, const std::string& scalar = "", strata::MeshFileInfo* info = nullptr) {
  strata::MeshFileInfo local;
  strata::Mesh m = strata::read_tetgen(p, {scalar}, info ? info : &local);
  strata::validate_mesh(m, p.string());
  return m;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const strata::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no strata::Error thrown";
  return {};
}

void expect_same(const strata::Mesh& a, const strata::Mesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.tets.size(), b.tets.size());
  ASSERT_EQ(a.scalars.size(), b.scalars.size());
  EXPECT_EQ(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(glm::vec3)), 0);
  EXPECT_TRUE(a.tets == b.tets);
  EXPECT_EQ(std::memcmp(a.scalars.data(), b.scalars.data(), a.scalars.size() * sizeof(float)), 0);
  EXPECT_EQ(a.scalar_name, b.scalar_name);
  EXPECT_EQ(a.scalar_location, b.scalar_location);
}

double volume(const strata::Mesh& m, const glm::uvec4& t) {
  return strata::signed_volume(glm::dvec3(m.positions[t.x]), glm::dvec3(m.positions[t.y]), glm::dvec3(m.positions[t.z]),
                               glm::dvec3(m.positions[t.w]));
}

bool contains(const std::vector<std::string>& notes, const std::string& part) {
  return std::any_of(notes.begin(), notes.end(),
                     [&](const std::string& n) { return n.find(part) != std::string::npos; });
}

// ---------------------------------------------------------------------------------------------------------
// The real meshes: the same as the VTK files next to them.

void expect_matches_vtk(const fs::path& msh, const fs::path& vtk, const std::string& format, std::size_t points,
                        std::size_t tets) {
  strata::MeshFileInfo info;
  const strata::Mesh m = load_gmsh(msh, "", &info);
  const strata::Mesh v = strata::read_mesh(vtk, {});
  EXPECT_EQ(info.format, format);
  EXPECT_EQ(m.positions.size(), points);
  EXPECT_EQ(m.tets.size(), tets);
  EXPECT_EQ(m.scalar_location, strata::ScalarLocation::point);
  // Gmsh printed the float coordinates and scalars with enough digits (or wrote binary doubles) for them
  // to come back bit for bit, and holds the cells in the VTK file's order and orientation.
  expect_same(m, v);
}

TEST(GmshRealFiles, PulleyMatchesVtk) {
  expect_matches_vtk(kData / "pulley.msh", kData / "pulley.vtk", "Gmsh MSH 4.1 ASCII", 14762, 63767);
}

TEST(GmshRealFiles, ElbowMatchesVtk) {
  expect_matches_vtk(kData / "elbow.msh", kData / "elbow.vtk", "Gmsh MSH 2.2 binary", 1823, 8161);
}

// ---------------------------------------------------------------------------------------------------------
// A small mixed mesh: a unit-cube hexahedron, a prism sharing its x = 1 face, a pyramid on its top face,
// a separate tetrahedron, surface triangles, a line and a point; node tags non-contiguous and unordered;
// node 999 used by no element. Volume 1 + 1/2 + 1/3 + 1/6 = 2.

struct Node {
  std::uint64_t tag;
  double x, y, z;
};
const std::vector<Node> kNodes = {
    {101, 0, 0, 0}, {7, 1, 0, 0},   {55, 1, 1, 0},      {3, 0, 1, 0},    // first block: on a surface, parametric
    {42, 0, 0, 1},  {9, 1, 0, 1},   {1000, 1, 1, 1},    {12, 0, 1, 1},   //
    {77, 2, 0, 0},  {78, 2, 0, 1},  {500, 0.5, 0.5, 2}, {200, 3, 0, 0},  //
    {201, 4, 0, 0}, {202, 3, 1, 0}, {203, 3, 0, 1},     {999, 5, 5, 5},
};
constexpr std::size_t kSurfaceNodes = 4;

struct Element {
  std::uint64_t tag;
  int type, dim;
  std::vector<std::uint64_t> nodes;
  double material;
};
const std::vector<Element> kElements = {
    {80, 15, 0, {101}, 9},
    {70, 1, 1, {101, 7}, 9},
    {60, 2, 2, {101, 7, 55}, 9},
    {61, 2, 2, {101, 55, 3}, 9},
    {1, 5, 3, {101, 7, 55, 3, 42, 9, 1000, 12}, 1},
    {2, 6, 3, {7, 77, 55, 9, 78, 1000}, 2},
    {3, 7, 3, {42, 9, 1000, 12, 500}, 3},
    {50, 4, 3, {200, 201, 202, 203}, 4},
};

double temperature(double x, double y, double z) { return x + 2 * y + 3 * z; }

// The mesh above in MSH 4.1 ASCII as one would type it, with $PhysicalNames and $Entities to step over and
// a second time step of 'temperature' that must not be used.
const std::string kHandWritten41 = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
2
2 5 "bottom"
3 1 "body"
$EndPhysicalNames
$Entities
0 0 1 1
1 0 0 0 1 1 0 1 5 0
1 0 0 0 4 1 2 1 1 1 -1
$EndEntities
$Nodes
2 16 3 1000
2 1 1 4
101
7
55
3
0 0 0 0 0
1 0 0 1 0
1 1 0 1 1
0 1 0 0 1
3 1 0 12
42
9
1000
12
77
78
500
200
201
202
203
999
0 0 1
1 0 1
1 1 1
0 1 1
2 0 0
2 0 1
0.5 0.5 2
3 0 0
4 0 0
3 1 0
3 0 1
5 5 5
$EndNodes
$Elements
7 8 1 80
0 1 15 1
80 101
1 1 1 1
70 101 7
2 1 2 2
60 101 7 55
61 101 55 3
3 1 5 1
1 101 7 55 3 42 9 1000 12
3 1 6 1
2 7 77 55 9 78 1000
3 1 7 1
3 42 9 1000 12 500
3 1 4 1
50 200 201 202 203
$EndElements
$NodeData
1
"temperature"
1
0.0
3
0
1
15
203 6
202 5
201 4
200 3
500 7.5
78 5
77 2
12 5
1000 6
9 4
42 3
3 2
55 3
7 1
101 0
$EndNodeData
$NodeData
1
"temperature"
1
1.0
3
1
1
1
101 100
$EndNodeData
)";

// Writes MSH files of the mesh above: 2.2 or 4.1, ASCII or binary (optionally in the other byte order).
class MshWriter {
 public:
  MshWriter(int version, bool binary, bool swap) : v41_(version == 41), binary_(binary), swap_(swap) {}

  struct Views {
    bool nodes = true;     // 'temperature' (in two partitions) and 'velocity' (3 components)
    bool elements = true;  // 'material'
  };

  std::string write(const Views& views) {
    s_.clear();
    text("$MeshFormat");
    text(std::string(v41_ ? "4.1" : "2.2") + (binary_ ? " 1 8" : " 0 8"));
    if (binary_) {
      raw(std::int32_t{1});
      s_ += '\n';
    }
    text("$EndMeshFormat");
    text("$PhysicalNames");
    text("1");
    text("3 1 \"body\"");
    text("$EndPhysicalNames");
    if (v41_) {
      entities();
      nodes41();
      elements41();
    } else {
      nodes22();
      elements22();
    }
    if (views.nodes) {
      std::vector<std::pair<std::uint64_t, std::vector<double>>> t, v;
      for (const Node& n : kNodes) {
        if (n.tag == 999) continue;
        t.push_back({n.tag, {temperature(n.x, n.y, n.z)}});
        v.push_back({n.tag, {1.0, 2.0, 2.0}});
      }
      const std::vector<std::pair<std::uint64_t, std::vector<double>>> first(t.begin(), t.begin() + 6),
          rest(t.begin() + 6, t.end());
      data("NodeData", "temperature", first, 0);
      data("NodeData", "temperature", rest, 1);
      data("NodeData", "velocity", v, 0);
    }
    if (views.elements) {
      std::vector<std::pair<std::uint64_t, std::vector<double>>> m;
      for (const Element& e : kElements) m.push_back({e.tag, {e.material}});
      data("ElementData", "material", m, 0);
    }
    return s_;
  }

 private:
  void text(const std::string& t) {
    s_ += t;
    s_ += '\n';
  }
  template <class T>
  void raw(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (swap_) std::reverse(b, b + sizeof(T));
    s_.append(b, sizeof(T));
  }
  void token(const std::string& t) {
    if (!s_.empty() && s_.back() != '\n') s_ += ' ';
    s_ += t;
  }
  // Values of the format's int, size_t and double fields: bytes in binary files, tokens in ASCII ones.
  void i32(std::int64_t v) { binary_ ? raw(static_cast<std::int32_t>(v)) : token(std::to_string(v)); }
  void u64(std::uint64_t v) { binary_ ? raw(v) : token(std::to_string(v)); }
  void f64(double v) {
    if (binary_) return raw(v);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    token(buf);
  }
  void eol() {
    if (!binary_) s_ += '\n';
  }
  void end(const std::string& section) {
    if (binary_) s_ += '\n';
    text("$End" + section);
  }

  void entities() {
    text("$Entities");
    u64(0), u64(0), u64(1), u64(1), eol();
    i32(1);
    for (double b : {0, 0, 0, 1, 1, 0}) f64(b);
    u64(1), i32(5), u64(0), eol();
    i32(1);
    for (double b : {0, 0, 0, 4, 1, 2}) f64(b);
    u64(1), i32(1), u64(1), i32(-1), eol();
    end("Entities");
  }

  void nodes41() {
    text("$Nodes");
    u64(2), u64(kNodes.size()), u64(3), u64(1000), eol();
    const auto block = [&](int dim, bool parametric, std::size_t from, std::size_t to) {
      i32(dim), i32(1), i32(parametric), u64(to - from), eol();
      for (std::size_t i = from; i < to; ++i) u64(kNodes[i].tag), eol();
      for (std::size_t i = from; i < to; ++i) {
        f64(kNodes[i].x), f64(kNodes[i].y), f64(kNodes[i].z);
        if (parametric) f64(kNodes[i].x), f64(kNodes[i].y);
        eol();
      }
    };
    block(2, true, 0, kSurfaceNodes);
    block(3, false, kSurfaceNodes, kNodes.size());
    end("Nodes");
  }

  void elements41() {
    text("$Elements");
    std::size_t blocks = 0;
    for (std::size_t i = 0; i < kElements.size(); ++i) blocks += i == 0 || kElements[i].type != kElements[i - 1].type;
    u64(blocks), u64(kElements.size()), u64(1), u64(80), eol();
    for (std::size_t i = 0; i < kElements.size();) {
      std::size_t j = i;
      while (j < kElements.size() && kElements[j].type == kElements[i].type) ++j;
      i32(kElements[i].dim), i32(1), i32(kElements[i].type), u64(j - i), eol();
      for (; i < j; ++i) {
        u64(kElements[i].tag);
        for (std::uint64_t n : kElements[i].nodes) u64(n);
        eol();
      }
    }
    end("Elements");
  }

  void nodes22() {
    text("$Nodes");
    text(std::to_string(kNodes.size()));
    for (const Node& n : kNodes) i32(static_cast<std::int64_t>(n.tag)), f64(n.x), f64(n.y), f64(n.z), eol();
    end("Nodes");
  }

  void elements22() {
    text("$Elements");
    text(std::to_string(kElements.size()));
    for (std::size_t i = 0; i < kElements.size();) {
      std::size_t j = i + 1;
      if (binary_) {
        while (j < kElements.size() && kElements[j].type == kElements[i].type) ++j;
        i32(kElements[i].type), i32(static_cast<std::int64_t>(j - i)), i32(2);
      }
      for (; i < j; ++i) {
        const Element& e = kElements[i];
        i32(static_cast<std::int64_t>(e.tag));
        if (!binary_) i32(e.type), i32(2);
        i32(1), i32(e.dim);  // physical group and entity
        for (std::uint64_t n : e.nodes) i32(static_cast<std::int64_t>(n));
        eol();
      }
    }
    end("Elements");
  }

  void data(const std::string& section, const std::string& name,
            const std::vector<std::pair<std::uint64_t, std::vector<double>>>& entries, int partition) {
    text("$" + section);
    text("1");
    text("\"" + name + "\"");
    text("1");
    text("0.0");
    text("4");
    text("0");
    text(std::to_string(entries.front().second.size()));
    text(std::to_string(entries.size()));
    text(std::to_string(partition));
    for (const auto& [tag, values] : entries) {
      i32(static_cast<std::int64_t>(tag));
      for (double v : values) f64(v);
      eol();
    }
    end(section);
  }

  bool v41_, binary_, swap_;
  std::string s_;
};

class Gmsh : public MeshFiles {};

TEST_F(Gmsh, HandWritten41MixedCells) {
  const fs::path p = write("mixed.msh", kHandWritten41);
  strata::MeshFileInfo info;
  const strata::Mesh m = load_gmsh(p, "", &info);
  EXPECT_EQ(info.format, "Gmsh MSH 4.1 ASCII");
  EXPECT_EQ(m.scalar_name, "temperature");
  EXPECT_EQ(m.scalar_location, strata::ScalarLocation::point);
  // The hexahedron becomes 6 tetrahedra, or 12 around a centre vertex; prism 3, pyramid 2, tetrahedron 1.
  ASSERT_TRUE(m.tets.size() == 12 || m.tets.size() == 18) << m.tets.size();
  EXPECT_EQ(m.positions.size(), m.tets.size() == 12 ? 15u : 16u);  // node 999 dropped
  const strata::MeshStats stats = strata::compute_stats(m);
  EXPECT_NEAR(stats.total_volume, 2.0, 1e-12);
  EXPECT_GT(stats.min_volume, 0.0);
  // The hexahedron, prism and pyramid cut their shared faces alike, so they are one piece.
  EXPECT_EQ(stats.components, 2u);
  // Step 0 of 'temperature' (step 1 would give node 101 the value 100); a centre vertex gets the corners' mean.
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const glm::vec3 p3 = m.positions[i];
    EXPECT_FLOAT_EQ(m.scalars[i], static_cast<float>(temperature(p3.x, p3.y, p3.z))) << i;
  }
  EXPECT_TRUE(contains(info.notes, "lower-dimensional elements skipped")) << testing::PrintToString(info.notes);
  EXPECT_TRUE(contains(info.notes, "2 of type 2 (3-node triangle)"));
  EXPECT_TRUE(contains(info.notes, "1 node used by no volume element dropped"));
  EXPECT_TRUE(contains(info.notes, "several time steps"));
  EXPECT_TRUE(contains(info.notes, "1 hexahedron, 1 prism, 1 pyramid split"));
  EXPECT_EQ(info.arrays, std::vector<std::string>{"temperature (point, 1 component, 2 time steps)"});
}

TEST_F(Gmsh, RoundTripsAgreeWithHandWritten) {
  const strata::Mesh reference = load_gmsh(write("hand.msh", kHandWritten41));
  struct Case {
    int version;
    bool binary, swap;
    const char* format;
  };
  for (const Case& c : {Case{22, false, false, "Gmsh MSH 2.2 ASCII"}, Case{22, true, false, "Gmsh MSH 2.2 binary"},
                        Case{22, true, true, "Gmsh MSH 2.2 binary"}, Case{41, false, false, "Gmsh MSH 4.1 ASCII"},
                        Case{41, true, false, "Gmsh MSH 4.1 binary"}, Case{41, true, true, "Gmsh MSH 4.1 binary"}}) {
    SCOPED_TRACE(std::string(c.format) + (c.swap ? " byte-swapped" : ""));
    const fs::path p = write("round.msh", MshWriter(c.version, c.binary, c.swap).write({}));
    strata::MeshFileInfo info;
    const strata::Mesh m = load_gmsh(p, "", &info);
    EXPECT_EQ(info.format, c.format);
    EXPECT_EQ(contains(info.notes, "byte-swapped"), c.swap);
    expect_same(m, reference);
    EXPECT_EQ(info.arrays,
              (std::vector<std::string>{"temperature (point, 1 component)", "velocity (point, 3 components)",
                                        "material (cell, 1 component)"}));
  }
}

TEST_F(Gmsh, ElementDataCellScalar) {
  for (const bool binary : {false, true}) {
    const fs::path p = write("cells.msh", MshWriter(41, binary, false).write({}));
    const strata::Mesh m = load_gmsh(p, "material");
    EXPECT_EQ(m.scalar_location, strata::ScalarLocation::cell);
    EXPECT_EQ(m.scalar_name, "material");
    ASSERT_EQ(m.scalars.size(), m.tets.size());
    // Every tetrahedron carries its element's value: the split counts and volumes per source element.
    std::map<float, std::pair<int, double>> per;
    for (std::size_t i = 0; i < m.tets.size(); ++i) {
      per[m.scalars[i]].first++;
      per[m.scalars[i]].second += volume(m, m.tets[i]);
    }
    ASSERT_EQ(per.size(), 4u);
    EXPECT_TRUE(per[1].first == 6 || per[1].first == 12);
    EXPECT_EQ(per[2].first, 3);
    EXPECT_EQ(per[3].first, 2);
    EXPECT_EQ(per[4].first, 1);
    EXPECT_NEAR(per[1].second, 1.0, 1e-12);
    EXPECT_NEAR(per[2].second, 0.5, 1e-12);
    EXPECT_NEAR(per[3].second, 1.0 / 3, 1e-12);
    EXPECT_NEAR(per[4].second, 1.0 / 6, 1e-12);
  }
}

TEST_F(Gmsh, ScalarChoice) {
  // Without a name: the first $NodeData view; with no $NodeData at all: the first $ElementData view.
  EXPECT_EQ(load_gmsh(write("a.msh", MshWriter(22, false, false).write({}))).scalar_name, "temperature");
  const strata::Mesh cells = load_gmsh(write("b.msh", MshWriter(22, true, false).write({.nodes = false})));
  EXPECT_EQ(cells.scalar_name, "material");
  EXPECT_EQ(cells.scalar_location, strata::ScalarLocation::cell);
  // A vector view is rendered as its magnitude: |(1, 2, 2)| = 3.
  strata::MeshFileInfo info;
  const strata::Mesh v = load_gmsh(write("c.msh", MshWriter(41, true, false).write({})), "velocity", &info);
  EXPECT_EQ(v.scalar_name, "velocity");
  for (float s : v.scalars) EXPECT_FLOAT_EQ(s, 3.0f);
  EXPECT_TRUE(contains(info.notes, "3 components; rendered as its magnitude"));
}

TEST_F(Gmsh, QuadraticTetrahedronByCorners) {
  // Corners 1-4, mid-edge nodes 5-10, which the view need not cover: they are dropped.
  const fs::path p = write("tet10.msh", R"($MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
10
1 0 0 0
2 1 0 0
3 0 1 0
4 0 0 1
5 0.5 0 0
6 0.5 0.5 0
7 0 0.5 0
8 0 0 0.5
9 0 0.5 0.5
10 0.5 0 0.5
$EndNodes
$Elements
1
1 11 2 0 1 1 2 3 4 5 6 7 8 9 10
$EndElements
$NodeData
1
"u"
0
3
0
1
4
1 1.5
2 2.5
3 3.5
4 4.5
$EndNodeData
)");
  strata::MeshFileInfo info;
  const strata::Mesh m = load_gmsh(p, "", &info);
  ASSERT_EQ(m.positions.size(), 4u);
  ASSERT_EQ(m.tets.size(), 1u);
  EXPECT_NEAR(volume(m, m.tets[0]), 1.0 / 6, 1e-12);
  EXPECT_EQ(m.scalars, (std::vector<float>{1.5f, 2.5f, 3.5f, 4.5f}));
  EXPECT_TRUE(contains(info.notes, "1 10-node tetrahedron read by their corners"));
  EXPECT_TRUE(contains(info.notes, "6 nodes used by no volume element dropped"));
}

// Replaces the first occurrence of `from` in the hand-written file.
std::string edited(const std::string& from, const std::string& to) {
  std::string s = kHandWritten41;
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST_F(Gmsh, Errors) {
  struct Case {
    const char* what;
    std::string contents;
    std::string scalar;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"truncated in $Nodes",
       kHandWritten41.substr(0, kHandWritten41.find("0.5 0.5 2")),
       "",
       {"line 44", "truncated file"}},
      {"truncated before $EndElements",
       kHandWritten41.substr(0, kHandWritten41.find("$EndElements")),
       "",
       {"expected $EndElements", "truncated"}},
      {"node count too high",
       edited("2 16 3 1000", "2 17 3 1000"),
       "",
       {"line 15", "$Nodes declares 17 nodes, but its 2 blocks hold 16"}},
      {"block larger than total",
       edited("3 1 0 12", "3 1 0 13"),
       "",
       {"$Nodes block 2 of 2 declares 13 nodes", "leaves 12"}},
      {"element count too low",
       edited("7 8 1 80", "7 7 1 80"),
       "",
       {"$Elements block 7 of 7 declares 1 element", "leaves 0"}},
      {"extra entry",
       edited("0 1 15 1\n80 101\n", "0 1 15 1\n80 101 101\n"),
       "",
       {"line 54", "element 80 has more values on its line than its type 15 (1-node point) has nodes"}},
      {"unknown node tag",
       edited("50 200 201 202 203", "50 200 201 202 4242"),
       "",
       {"line 67", "element 50 refers to node 4242, which $Nodes does not define"}},
      {"duplicate node tag", edited("\n78\n", "\n77\n"), "", {"node tag 77 is given twice"}},
      {"unsupported volume type",
       edited("3 1 7 1\n", "3 1 12 1\n"),
       "",
       {"line 64", "$Elements block 6 of 7 has element type 12 (27-node hexahedron), which is not supported"}},
      {"unknown type", edited("3 1 7 1\n", "3 1 250 1\n"), "", {"$Elements block 6 of 7 has unknown element type 250"}},
      {"unknown scalar",
       kHandWritten41,
       "pressure",
       {"no $NodeData or $ElementData view named 'pressure'", "available: temperature"}},
      {"no views",
       kHandWritten41.substr(0, kHandWritten41.find("$NodeData")),
       "",
       {"no $NodeData or $ElementData view to render (the file has none"}},
      {"missing node value", edited("\n55 3\n", "\n999 3\n"), "", {"view 'temperature' has no value for node 55"}},
      {"data for an unknown node",
       edited("\n55 3\n", "\n56 3\n"),
       "",
       {"view 'temperature': node 56 is not in $Nodes"}},
      {"too few integer tags", edited("3\n0\n1\n15\n", "2\n0\n1\n"), "", {"2 integer tags; at least 3 are needed"}},
      {"huge node count",
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1000000000000000\n1 0 0 0\n$EndNodes\n",
       "",
       {"line 5", "$Nodes declares 1000000000000000 nodes, but only"}},
      {"huge element count",
       edited("7 8 1 80", "7 1000000000000000 1 80"),
       "",
       {"$Elements declares 1000000000000000 elements"}},
      {"huge data count",
       edited("1\n15\n203 6", "1\n1000000000000000\n203 6"),
       "",
       {"$NodeData declares 1000000000000000 entries"}},
      {"huge tag list",
       edited("1 0 0 0 1 1 0 1 5 0", "1 0 0 0 1 1 0 1000000000000000 5 0"),
       "",
       {"$Entities declares 1000000000000000 tags"}},
      {"not an MSH file", "# vtk DataFile Version 4.2\n", "", {"line 1", "not a Gmsh MSH file"}},
      {"MSH 4.0", edited("4.1 0 8", "4 0 8"), "", {"MSH version '4' is not supported"}},
      {"missing section end",
       edited("$EndPhysicalNames\n", ""),
       "",
       {"section $PhysicalNames has no $EndPhysicalNames"}},
      {"surface mesh only",
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
       "$Elements\n1\n1 2 0 1 2 3\n$EndElements\n",
       "",
       {"no volume elements", "1 lower-dimensional element only"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path p = write("bad.msh", c.contents);
    const auto start = std::chrono::steady_clock::now();
    const std::string msg = error_of([&] { strata::read_gmsh(p, {c.scalar}, nullptr); });
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
    EXPECT_THAT(msg, StartsWith(p.string() + ": "));
    for (const std::string& part : c.parts) EXPECT_THAT(msg, HasSubstr(part));
  }
}

TEST_F(Gmsh, BinaryErrors) {
  const std::string good = MshWriter(41, true, false).write({});
  {
    const fs::path p = write("cut.msh", good.substr(0, good.size() / 2));
    const std::string msg = error_of([&] { strata::read_gmsh(p, {}, nullptr); });
    EXPECT_THAT(msg, StartsWith(p.string() + ": byte offset "));
    EXPECT_THAT(msg, HasSubstr("truncated"));
  }
  {
    // 10^15 nodes in the $Nodes header of a binary file a few hundred bytes long.
    std::string s = good;
    const std::size_t at = s.find("$Nodes\n") + 7 + 8;
    const std::uint64_t huge = 1000000000000000;
    std::memcpy(s.data() + at, &huge, 8);
    const fs::path p = write("huge.msh", s);
    const std::string msg = error_of([&] { strata::read_gmsh(p, {}, nullptr); });
    EXPECT_THAT(msg, StartsWith(p.string() + ": byte offset " + std::to_string(at - 8) + ": "));
    EXPECT_THAT(msg, HasSubstr("$Nodes declares 1000000000000000 nodes, but only"));
  }
  {
    std::string s = good;
    const std::size_t at = s.find("4.1 1 8\n") + 8;
    s[at] = 2;
    const fs::path p = write("marker.msh", s);
    EXPECT_THAT(error_of([&] { strata::read_gmsh(p, {}, nullptr); }),
                HasSubstr("line 3: the binary marker after the $MeshFormat line reads 2 instead of 1"));
  }
  {
    const std::string v22 = MshWriter(22, true, false).write({});
    std::string s = v22;
    // The first element block's type (15, a point) becomes 12.
    const std::size_t at = s.find("$Elements\n8\n") + 12;
    const std::int32_t type = 12;
    std::memcpy(s.data() + at, &type, 4);
    const fs::path p = write("type.msh", s);
    const std::string msg = error_of([&] { strata::read_gmsh(p, {}, nullptr); });
    EXPECT_THAT(msg, StartsWith(p.string() + ": byte offset " + std::to_string(at) + ": "));
    EXPECT_THAT(msg, HasSubstr("element type 12 (27-node hexahedron), which is not supported"));
  }
}

TEST_F(Gmsh, NonFiniteCoordinateRejectedByValidation) {
  const fs::path p = write("nan.msh", edited("\n2 0 1\n", "\n2 nan 1\n"));
  strata::Mesh m = strata::read_gmsh(p, {}, nullptr);
  const std::string msg = error_of([&] { strata::validate_mesh(m, p.string()); });
  EXPECT_THAT(msg, StartsWith(p.string() + ": point "));
  EXPECT_THAT(msg, HasSubstr("has a non-finite coordinate"));
}

// ---------------------------------------------------------------------------------------------------------
// Cell splitting: conformity on blocks of cubes whose vertices are numbered at random.

using Face = std::array<std::uint32_t, 3>;

// Every face of the tetrahedra inside the block [0, n]^3 is shared by exactly two of them, every face on its
// boundary belongs to one; the tetrahedra are non-degenerate and fill the block.
void expect_conforming(const std::vector<glm::vec3>& pos, const std::vector<glm::uvec4>& tets, float n) {
  std::map<Face, int> faces;
  double total = 0.0;
  for (const glm::uvec4& t : tets) {
    const double v =
        strata::signed_volume(glm::dvec3(pos[t.x]), glm::dvec3(pos[t.y]), glm::dvec3(pos[t.z]), glm::dvec3(pos[t.w]));
    EXPECT_GT(std::abs(v), 1e-3);
    total += std::abs(v);
    const std::array<Face, 4> fs4{Face{t.y, t.z, t.w}, Face{t.x, t.z, t.w}, Face{t.x, t.y, t.w}, Face{t.x, t.y, t.z}};
    for (Face f : fs4) {
      std::sort(f.begin(), f.end());
      ++faces[f];
    }
  }
  EXPECT_NEAR(total, static_cast<double>(n * n * n), 1e-9);
  double boundary_area = 0.0;
  for (const auto& [f, count] : faces) {
    bool on_boundary = false;
    for (int axis = 0; axis < 3; ++axis)
      for (float side : {0.0f, n})
        on_boundary |= pos[f[0]][axis] == side && pos[f[1]][axis] == side && pos[f[2]][axis] == side;
    EXPECT_EQ(count, on_boundary ? 1 : 2);
    if (on_boundary)
      boundary_area +=
          0.5 * glm::length(glm::cross(glm::dvec3(pos[f[1]] - pos[f[0]]), glm::dvec3(pos[f[2]] - pos[f[0]])));
  }
  EXPECT_NEAR(boundary_area, 6.0 * n * n, 1e-9);
}

// A (k+1)^3 lattice whose vertex indices are a random permutation; corner(i, j, l) is a vertex index.
struct Lattice {
  int k;
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> index;
  Lattice(int k_, std::mt19937& rng) : k(k_) {
    const int n = (k + 1) * (k + 1) * (k + 1);
    index.resize(static_cast<std::size_t>(n));
    std::iota(index.begin(), index.end(), 0u);
    std::shuffle(index.begin(), index.end(), rng);
    positions.resize(static_cast<std::size_t>(n));
    for (int l = 0; l <= k; ++l)
      for (int j = 0; j <= k; ++j)
        for (int i = 0; i <= k; ++i) positions[corner(i, j, l)] = glm::vec3(i, j, l);
  }
  std::uint32_t corner(int i, int j, int l) const {
    return index[static_cast<std::size_t>((l * (k + 1) + j) * (k + 1) + i)];
  }
  // The cube at (i, j, l) in VTK's hexahedron order.
  std::array<std::uint32_t, 8> cube(int i, int j, int l) const {
    return {corner(i, j, l),     corner(i + 1, j, l),     corner(i + 1, j + 1, l),     corner(i, j + 1, l),
            corner(i, j, l + 1), corner(i + 1, j, l + 1), corner(i + 1, j + 1, l + 1), corner(i, j + 1, l + 1)};
  }
};

TEST(CellSplit, HexahedraConform) {
  std::mt19937 rng(12345);
  int six = 0, twelve = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Lattice g(2, rng);
    std::vector<float> scalars(g.positions.size());
    for (std::size_t i = 0; i < scalars.size(); ++i) scalars[i] = g.positions[i].x + 10 * g.positions[i].y;
    std::vector<glm::uvec4> tets;
    for (int l = 0; l < 2; ++l)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
          const std::size_t before = tets.size();
          const auto c = g.cube(i, j, l);
          strata::split_cell(strata::CellShape::hexahedron, c, tets, g.positions, &scalars);
          const std::size_t made = tets.size() - before;
          ASSERT_TRUE(made == 6 || made == 12) << made;
          (made == 6 ? six : twelve)++;
        }
    ASSERT_EQ(scalars.size(), g.positions.size());
    // A centre vertex sits at its cube's centre with the corners' mean, which for a linear field is its value.
    for (std::size_t i = 27; i < g.positions.size(); ++i) {
      EXPECT_EQ(g.positions[i] - glm::floor(g.positions[i]), glm::vec3(0.5f));
      EXPECT_FLOAT_EQ(scalars[i], g.positions[i].x + 10 * g.positions[i].y);
    }
    expect_conforming(g.positions, tets, 2.0f);
  }
  // Both kinds of split turned up.
  EXPECT_GT(six, 0);
  EXPECT_GT(twelve, 0);
}

TEST(CellSplit, HexahedraAndPyramidsConform) {
  // Each cube a hexahedron or six pyramids around a new centre vertex: neighbours always share whole quads.
  std::mt19937 rng(777);
  for (int trial = 0; trial < 100; ++trial) {
    Lattice g(3, rng);
    std::vector<glm::uvec4> tets;
    for (int l = 0; l < 3; ++l)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) {
          const auto c = g.cube(i, j, l);
          if (rng() % 2) {
            strata::split_cell(strata::CellShape::hexahedron, c, tets, g.positions, nullptr);
            continue;
          }
          const auto apex = static_cast<std::uint32_t>(g.positions.size());
          g.positions.push_back(glm::vec3(i, j, l) + glm::vec3(0.5f));
          const int faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
          for (const auto& f : faces) {
            const std::array<std::uint32_t, 5> pyramid{c[f[0]], c[f[1]], c[f[2]], c[f[3]], apex};
            strata::split_cell(strata::CellShape::pyramid, pyramid, tets, g.positions, nullptr);
          }
        }
    expect_conforming(g.positions, tets, 3.0f);
  }
}

TEST(CellSplit, WedgesConform) {
  // Each cube halved into two prisms along the same diagonal plane, so that stacked prisms share triangles.
  std::mt19937 rng(4242);
  for (int trial = 0; trial < 100; ++trial) {
    Lattice g(3, rng);
    std::vector<glm::uvec4> tets;
    for (int l = 0; l < 3; ++l)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) {
          const auto c = g.cube(i, j, l);
          const std::array<std::uint32_t, 6> a{c[0], c[1], c[2], c[4], c[5], c[6]},
              b{c[0], c[2], c[3], c[4], c[6], c[7]};
          for (const auto& w : {a, b}) {
            const std::size_t before = tets.size();
            strata::split_cell(strata::CellShape::wedge, w, tets, g.positions, nullptr);
            ASSERT_EQ(tets.size() - before, 3u);
          }
        }
    expect_conforming(g.positions, tets, 3.0f);
  }
}

TEST(CellSplit, TetrahedronAndLimits) {
  std::vector<glm::vec3> pos{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<glm::uvec4> tets;
  const std::array<std::uint32_t, 4> v{3, 1, 2, 0};
  strata::split_cell(strata::CellShape::tetrahedron, v, tets, pos, nullptr);
  EXPECT_EQ(tets, (std::vector<glm::uvec4>{{3, 1, 2, 0}}));
  EXPECT_EQ(strata::max_tetrahedra(strata::CellShape::tetrahedron), 1);
  EXPECT_EQ(strata::max_tetrahedra(strata::CellShape::pyramid), 2);
  EXPECT_EQ(strata::max_tetrahedra(strata::CellShape::wedge), 3);
  EXPECT_EQ(strata::max_tetrahedra(strata::CellShape::hexahedron), 12);
}

// ---------------------------------------------------------------------------------------------------------
// TetGen.

// A unit cube in five tetrahedra, numbered from `base`; attributes x + y + z and 2x, boundary markers, and
// a region attribute per tetrahedron.
std::string cube_node(int base, int attributes = 2) {
  std::string s = "# unit cube\n8 3 " + std::to_string(attributes) + " 1\n\n";
  const int xyz[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int i = 0; i < 8; ++i) {
    const auto [x, y, z] = xyz[i];
    s += std::to_string(base + i) + "  " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z);
    if (attributes > 0) s.append(" ").append(std::to_string(x + y + z));
    if (attributes > 1) s.append(" ").append(std::to_string(2 * x));
    s += " 1  # marker\n";
  }
  return s;
}

std::string cube_ele(int base, int attributes = 1) {
  const int t[5][4] = {{0, 1, 2, 5}, {0, 2, 3, 7}, {0, 5, 7, 4}, {2, 7, 5, 6}, {0, 2, 7, 5}};
  std::string s = "5 4 " + std::to_string(attributes) + "\n";
  for (int i = 0; i < 5; ++i) {
    s += std::to_string(base + i);
    for (int k : t[i]) s.append(" ").append(std::to_string(base + k));
    if (attributes) s.append(" ").append(std::to_string(10 * (i + 1)));
    s += "\n";
  }
  return s + "# generated by hand\n";
}

class TetGen : public MeshFiles {};

TEST_F(TetGen, ReadsBothNumberings) {
  write("one.node", cube_node(1));
  write("one.ele", cube_ele(1));
  write("zero.node", cube_node(0));
  write("zero.ele", cube_ele(0));
  strata::MeshFileInfo info;
  const strata::Mesh one = load_tetgen(dir_ / "one.node", "", &info);
  const strata::Mesh zero = load_tetgen(dir_ / "zero.ele");
  EXPECT_EQ(info.format, "TetGen .node/.ele");
  EXPECT_EQ(info.arrays, (std::vector<std::string>{"attr0 (point, 1 component)", "attr1 (point, 1 component)",
                                                   "region (cell, 1 component)"}));
  expect_same(one, zero);
  ASSERT_EQ(one.positions.size(), 8u);
  ASSERT_EQ(one.tets.size(), 5u);
  EXPECT_EQ(one.scalar_name, "attr0");
  EXPECT_EQ(one.scalar_location, strata::ScalarLocation::point);
  const strata::MeshStats stats = strata::compute_stats(one);
  EXPECT_NEAR(stats.total_volume, 1.0, 1e-12);
  for (std::size_t i = 0; i < 8; ++i) {
    const glm::vec3 p = one.positions[i];
    EXPECT_EQ(one.scalars[i], p.x + p.y + p.z);
  }
  const strata::Mesh second = load_tetgen(dir_ / "one.node", "attr1");
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(second.scalars[i], 2 * second.positions[i].x);
  const strata::Mesh region = load_tetgen(dir_ / "one.ele", "region");
  EXPECT_EQ(region.scalar_location, strata::ScalarLocation::cell);
  EXPECT_EQ(region.scalars, (std::vector<float>{10, 20, 30, 40, 50}));
}

TEST_F(TetGen, SecondOrderByCorners) {
  std::string node = "10 3 1 0\n";
  const float xyz[10][3] = {{0, 0, 0},     {1, 0, 0},   {0, 1, 0},   {0, 0, 1},     {.5f, 0, 0},
                            {.5f, .5f, 0}, {0, .5f, 0}, {0, 0, .5f}, {0, .5f, .5f}, {.5f, 0, .5f}};
  for (int i = 0; i < 10; ++i)
    node += std::to_string(i) + " " + std::to_string(xyz[i][0]) + " " + std::to_string(xyz[i][1]) + " " +
            std::to_string(xyz[i][2]) + " " + std::to_string(i) + "\n";
  write("q.node", node);
  write("q.ele", "1 10 0\n0 0 1 2 3 4 5 6 7 8 9\n");
  strata::MeshFileInfo info;
  const strata::Mesh m = load_tetgen(dir_ / "q.ele", "", &info);
  ASSERT_EQ(m.tets.size(), 1u);
  EXPECT_NEAR(volume(m, m.tets[0]), 1.0 / 6, 1e-7);
  EXPECT_TRUE(contains(info.notes, "10-node tetrahedra read by their corners"));
}

TEST_F(TetGen, Errors) {
  struct Case {
    const char* what;
    std::string node, ele, scalar;
    bool in_node;  // the message names the .node file (else the .ele)
    std::vector<std::string> parts;
  };
  const std::string node = cube_node(1), ele = cube_ele(1);
  const auto cut = [](const std::string& s, const std::string& from) { return s.substr(0, s.find(from)); };
  const auto replace = [](std::string s, const std::string& from, const std::string& to) {
    return s.replace(s.find(from), from.size(), to);
  };
  const std::vector<Case> cases = {
      {"truncated .node",
       cut(node, "8  0 1 1"),
       ele,
       "",
       true,
       {"after line 10: 7 of the 8 points declared (truncated file)"}},
      {"truncated .ele",
       node,
       cut(ele, "4 3 8 6 7"),
       "",
       false,
       {"line 1: the header declares 5 tetrahedra", "(truncated file)"}},
      {"too many points",
       replace(node, "8 3 2 1", "7 3 2 1"),
       ele,
       "",
       true,
       {"line 11: more lines than the 7 points"}},
      {"wrong value count",
       replace(node, "1  0 0 0 0 0 1", "1  0 0 0 0 1"),
       ele,
       "",
       true,
       {"line 4: a point line has 6 values, expected 7"}},
      {"first index", replace(node, "1  0 0 0", "2  0 0 0"), ele, "", true, {"line 4: the first point is numbered 2"}},
      {"index sequence", replace(node, "\n3  ", "\n4  "), ele, "", true, {"line 6: point numbered 4, expected 3"}},
      {"node out of range",
       node,
       replace(ele, "2 1 3 4 8", "2 1 3 4 9"),
       "",
       false,
       {"line 3: tetrahedron 2 refers to node 9, but the .node file has 8 points numbered from 1"}},
      {"node below base", node, replace(ele, "2 1 3 4 8", "2 0 3 4 8"), "", false, {"refers to node 0"}},
      {"nodes per tetrahedron",
       node,
       replace(ele, "5 4 1", "5 8 1"),
       "",
       false,
       {"line 1: 8 nodes per tetrahedron is not supported"}},
      {"dimension 2", replace(node, "8 3 2 1", "8 2 2 1"), ele, "", true, {"dimension 2 is not supported"}},
      {"not a number",
       replace(node, "1  0 0 0", "1  0 zero 0"),
       ele,
       "",
       true,
       {"line 4: coordinate: 'zero' is not a number"}},
      {"no attributes",
       cube_node(1, 0),
       ele,
       "",
       true,
       {"TetGen nodes carry no attribute to render",
        "the .ele region attribute can be chosen as the cell array 'region'"}},
      {"unknown attribute",
       node,
       ele,
       "attr5",
       true,
       {"no attribute named 'attr5' (available: attr0 (point, 1 component)"}},
      {"no region", node, cube_ele(1, 0), "region", true, {"no attribute named 'region'"}},
      {"huge point count",
       "1000000000000000 3 0 0\n1 0 0 0\n",
       ele,
       "",
       true,
       {"line 1: the header declares 1000000000000000 points of 4 values, but only"}},
      {"huge tetrahedron count", node, "1000000000000000 4 0\n", "", false, {"declares 1000000000000000 tetrahedra"}},
      {"empty .ele", node, "# nothing\n", "", false, {"empty file"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path n = write("bad.node", c.node), e = write("bad.ele", c.ele);
    const auto start = std::chrono::steady_clock::now();
    const std::string msg = error_of([&] { strata::read_tetgen(n, {c.scalar}, nullptr); });
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
    EXPECT_THAT(msg, StartsWith((c.in_node ? n : e).string() + ": "));
    for (const std::string& part : c.parts) EXPECT_THAT(msg, HasSubstr(part));
  }
  EXPECT_THAT(error_of([&] { strata::read_tetgen(dir_ / "bad.mesh", {}, nullptr); }),
              HasSubstr("not a TetGen file name"));
  std::filesystem::remove(dir_ / "bad.ele");
  EXPECT_THAT(error_of([&] { strata::read_tetgen(dir_ / "bad.node", {}, nullptr); }),
              HasSubstr((dir_ / "bad.ele").string() + ": cannot open file"));
}

TEST_F(TetGen, NonFiniteCoordinateRejectedByValidation) {
  write("nan.node", cube_node(0).replace(cube_node(0).find("1  1 0 0"), 8, "1  inf 0 0"));
  write("nan.ele", cube_ele(0));
  strata::Mesh m = strata::read_tetgen(dir_ / "nan.node", {}, nullptr);
  EXPECT_THAT(error_of([&] { strata::validate_mesh(m, "nan.node"); }),
              HasSubstr("point 1 has a non-finite coordinate"));
}

}  // namespace
