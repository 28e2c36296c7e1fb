// `strata convert` on the shared real meshes, to every format it writes: each output read back must be
// the mesh strata read from the original, bit for bit (points, tetrahedra, scalars), and the Gmsh copies
// of two of them read directly must be the same meshes too.
#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "tests/scratch_dir.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kData = STRATA_TEST_DATA_DIR;

void expect_same(const strata::Mesh& a, const strata::Mesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.positions[i][k]), std::bit_cast<std::uint32_t>(b.positions[i][k]))
          << "point " << i;
  ASSERT_EQ(a.tets, b.tets);
  ASSERT_EQ(a.scalars.size(), b.scalars.size());
  for (std::size_t i = 0; i < a.scalars.size(); ++i)
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a.scalars[i]), std::bit_cast<std::uint32_t>(b.scalars[i])) << "value " << i;
  EXPECT_EQ(a.scalar_location, b.scalar_location);
  EXPECT_EQ(a.scalar_name, b.scalar_name);
}

class ConvertSharedMesh : public testing::TestWithParam<std::string> {};

TEST_P(ConvertSharedMesh, EveryOutputFormatReadsBackIdentical) {
  const fs::path in = kData / GetParam();
  const strata::Mesh original = strata::read_mesh(in, {});
  // ctest runs each case in its own process, possibly at once: the folder is the case's own, removed
  // even when an assertion fails.
  const strata::testing_support::ScratchDir dir;
  struct Output {
    std::string name, flags;
  };
  for (const Output& o : {Output{"out.vtu", ""}, Output{"out_binary.vtk", ""}, Output{"out_ascii.vtk", "--ascii"}}) {
    SCOPED_TRACE(o.name);
    const fs::path out = dir / o.name;
    const std::string cmd =
        std::string(STRATA_EXE) + " convert '" + in.string() + "' '" + out.string() + "' " + o.flags + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    expect_same(original, strata::read_mesh(out, {}));
  }
}

INSTANTIATE_TEST_SUITE_P(Data, ConvertSharedMesh,
                         testing::Values("elbow.vtk", "aneurysm.vtk", "pulley.vtk", "as1_assembly.vtk", "elbow.msh",
                                         "pulley.msh"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (auto& c : n)
                             if (c == '.') c = '_';
                           return n;
                         });

TEST(ConvertSharedMesh, GmshCopiesAreTheVtkMeshes) {
  for (const char* name : {"elbow", "pulley"}) {
    SCOPED_TRACE(name);
    strata::MeshFileInfo info;
    const strata::Mesh msh = strata::read_mesh(kData / (std::string(name) + ".msh"), {}, &info);
    EXPECT_EQ(info.format.rfind("Gmsh MSH", 0), 0u) << info.format;
    expect_same(strata::read_mesh(kData / (std::string(name) + ".vtk"), {}), msh);
  }
}

}  // namespace
