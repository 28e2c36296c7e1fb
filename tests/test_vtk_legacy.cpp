#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "core/error.hpp"
#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "tests/mesh_compare.hpp"
#include "tests/scratch_dir.hpp"

namespace fs = std::filesystem;
using testing::HasSubstr;

namespace {

const fs::path kData = STRATA_TEST_DATA_DIR;

class VtkLegacy : public strata::testing_support::ScratchDirTest {
 protected:
  VtkLegacy() : ScratchDirTest("strata_vtk_") {}
};

using strata::testing_support::expect_identical;
using strata::testing_support::slurp;

// Reads `path` expecting failure; returns the message.
std::string read_error(const fs::path& path, const std::string& scalar = "") {
  strata::MeshReadOptions options;
  options.scalar = scalar;
  try {
    strata::read_vtk_legacy(path, options, nullptr);
  } catch (const strata::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " was read without an error";
  return "";
}

strata::Mesh read(const fs::path& path, const std::string& scalar = "", strata::MeshFileInfo* info = nullptr) {
  strata::MeshReadOptions options;
  options.scalar = scalar;
  return strata::read_vtk_legacy(path, options, info);
}

// Values chosen to catch lossy formatting: non-terminating binary fractions, extremes, a subnormal.
strata::Mesh small_mesh(strata::ScalarLocation location) {
  strata::Mesh m;
  m.positions = {{0.0f, 0.0f, 0.0f},     {1.0f / 3.0f, 0.1f, -0.0f}, {0.2f, 1.0e-7f, 0.7f},
                 {-1.5e-3f, 0.3f, 1.0f}, {1.0f, 1.0f, 1.0f},         {123456.789f, -9.87654e-5f, 2.5f}};
  m.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}, {2, 3, 4, 5}};
  m.scalar_location = location;
  if (location == strata::ScalarLocation::point) {
    m.scalars = {0.0f, std::numeric_limits<float>::denorm_min(), 3.4028235e38f, -1.0f / 7.0f, 0.1f, 1e-30f};
    m.scalar_name = "pressure head";  // the space must survive the %20 encoding
  } else {
    m.scalars = {2.0f / 3.0f, -123.456f, 7.0e10f};
    m.scalar_name = "region";
  }
  return m;
}

// Big-endian binary file contents, built piece by piece.
struct Binary {
  std::string data;
  Binary& text(const std::string& s) {
    data += s;
    return *this;
  }
  Binary& be(std::uint64_t v, int bytes) {
    for (int i = bytes - 1; i >= 0; --i) data += static_cast<char>((v >> (8 * i)) & 0xff);
    return *this;
  }
  Binary& bytes(std::initializer_list<int> values) {
    for (int v : values) data += static_cast<char>(v);
    return *this;
  }
  Binary& f32(float v) { return be(std::bit_cast<std::uint32_t>(v), 4); }
  Binary& f64(double v) { return be(std::bit_cast<std::uint64_t>(v), 8); }
};

const char* kHeader51 =
    "# vtk DataFile Version 5.1\n"
    "test\n"
    "ASCII\n"
    "DATASET UNSTRUCTURED_GRID\n";

const char* kTwoTetPoints =
    "POINTS 5 float\n"
    "0 0 0  1 0 0  0 1 0\n"
    "0 0 1  1 1 1\n";

}  // namespace

TEST_F(VtkLegacy, RoundTripAllEncodingsAndLayouts) {
  for (auto location : {strata::ScalarLocation::point, strata::ScalarLocation::cell})
    for (auto encoding : {strata::VtkEncoding::ascii, strata::VtkEncoding::binary})
      for (auto layout : {strata::VtkLayout::classic, strata::VtkLayout::offsets}) {
        const bool binary = encoding == strata::VtkEncoding::binary;
        const bool classic = layout == strata::VtkLayout::classic;
        SCOPED_TRACE(std::string(binary ? "binary" : "ascii") + (classic ? " classic" : " offsets") +
                     (location == strata::ScalarLocation::point ? " point" : " cell"));
        const strata::Mesh original = small_mesh(location);
        const fs::path p = file("round_trip.vtk");
        strata::write_vtk_legacy(p, original, encoding, layout);
        strata::MeshFileInfo info;
        const strata::Mesh back = read(p, "", &info);
        expect_identical(original, back);
        EXPECT_EQ(info.format,
                  std::string("VTK legacy ") + (classic ? "4.2" : "5.1") + (binary ? " BINARY" : " ASCII"));
        ASSERT_EQ(info.arrays.size(), 1u);
        EXPECT_EQ(info.arrays[0], original.scalar_name +
                                      (location == strata::ScalarLocation::point ? " (point" : " (cell") +
                                      ", 1 component)");
        EXPECT_THAT(slurp(p), HasSubstr(classic ? "CELLS 3 15\n" : "CELLS 4 12\nOFFSETS vtktypeint64\n"));
      }
}

TEST_F(VtkLegacy, WriterDefaultsNameAndRejectsBadInput) {
  strata::Mesh m = small_mesh(strata::ScalarLocation::point);
  m.scalar_name.clear();
  const fs::path p = file("unnamed.vtk");
  strata::write_vtk_legacy(p, m, strata::VtkEncoding::ascii);
  EXPECT_THAT(slurp(p), HasSubstr("SCALARS scalar float 1\nLOOKUP_TABLE default\n"));
  EXPECT_EQ(read(p).scalar_name, "scalar");

  m.scalars.pop_back();
  try {
    strata::write_vtk_legacy(p, m, strata::VtkEncoding::binary);
    ADD_FAILURE() << "mismatched scalar count accepted";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
  }

  const fs::path missing = file("no_such_dir") / "out.vtk";
  try {
    strata::write_vtk_legacy(missing, small_mesh(strata::ScalarLocation::cell), strata::VtkEncoding::ascii);
    ADD_FAILURE() << "writing into a missing directory succeeded";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing.string()));
    EXPECT_THAT(e.what(), HasSubstr("cannot open"));
  }
}

TEST_F(VtkLegacy, ReadsElbowAndRoundTripsItThroughAscii) {
  strata::MeshFileInfo info;
  const strata::Mesh elbow = strata::read_mesh(kData / "elbow.vtk", {}, &info);
  EXPECT_EQ(elbow.positions.size(), 1823u);
  EXPECT_EQ(elbow.tets.size(), 8161u);
  EXPECT_EQ(elbow.scalar_name, "laplace");
  EXPECT_EQ(elbow.scalar_location, strata::ScalarLocation::point);
  ASSERT_EQ(elbow.scalars.size(), 1823u);
  const auto [lo, hi] = std::minmax_element(elbow.scalars.begin(), elbow.scalars.end());
  EXPECT_NEAR(*lo, 0.0f, 1e-6f);
  EXPECT_NEAR(*hi, 1.0f, 1e-6f);
  EXPECT_EQ(info.format, "VTK legacy 3.0 BINARY");
  EXPECT_EQ(info.arrays, std::vector<std::string>{"laplace (point, 1 component)"});

  const strata::Mesh raw = read(kData / "elbow.vtk");
  for (auto layout : {strata::VtkLayout::classic, strata::VtkLayout::offsets}) {
    const fs::path p = file("elbow_ascii.vtk");
    strata::write_vtk_legacy(p, raw, strata::VtkEncoding::ascii, layout);
    expect_identical(raw, read(p));
  }
}

TEST_F(VtkLegacy, ReadsPulley) {
  const strata::Mesh pulley = strata::read_mesh(kData / "pulley.vtk", {});
  EXPECT_EQ(pulley.positions.size(), 14762u);
  EXPECT_EQ(pulley.tets.size(), 63767u);
  EXPECT_EQ(pulley.scalar_name, "poisson");
}

TEST_F(VtkLegacy, AsciiWithMetadataFieldVectorsAndIgnoredAttributes) {
  const std::string text = std::string(kHeader51) +
                           "FIELD FieldData 1\n"
                           "TIME 1 1 double\n"
                           "0.5\n" +
                           kTwoTetPoints +
                           "METADATA\n"
                           "INFORMATION 1\n"
                           "NAME L2_NORM_RANGE LOCATION vtkDataArray\n"
                           "DATA 2 0 1.73205\n"
                           "\n"
                           "CELLS 3 8\n"
                           "OFFSETS vtktypeint64\n"
                           "0 4 8\n"
                           "CONNECTIVITY vtktypeint64\n"
                           "0 1 2 3\n"
                           "1 2 3 4\n"
                           "CELL_TYPES 2\n"
                           "10\n"
                           "10\n"
                           "\n"
                           "POINT_DATA 5\n"
                           "SCALARS temperature double 1\n"
                           "LOOKUP_TABLE default\n"
                           "1 2 3 4 5\n"
                           "VECTORS velocity float\n"
                           "3 4 0  1 2 2  0 0 0  2 3 6  1 1 1\n"
                           "METADATA\n"
                           "COMPONENT_NAMES\n"
                           "X\n"
                           "\n"  // an unnamed component: not the end of the block
                           "Z\n"
                           "INFORMATION 0\n"
                           "\n"
                           "NORMALS normals float\n"
                           "1 0 0 0 1 0 0 0 1 1 0 0 0 1 0\n"
                           "TEXTURE_COORDINATES uv 2 float\n"
                           "0 0 1 0 0 1 1 1 0.5 0.5\n"
                           "TENSORS stress double\n" +
                           [] {
                             std::string s;
                             for (int i = 0; i < 45; ++i) s += std::to_string(i) + (i % 9 == 8 ? "\n" : " ");
                             return s;
                           }() +
                           "FIELD FieldData 3\n"
                           "labels 1 5 string\n"
                           "inlet\n"
                           "wall%20a\n"
                           "\n"
                           "outlet\n"
                           "x\n"
                           "NULL_ARRAY\n"
                           "flux 3 5 float\n"
                           "1 0 0  0 -2 0  0 0 3  1 1 1  -2 -3 -6\n"
                           "METADATA\n"
                           "INFORMATION 0\n"
                           "\n"
                           "CELL_DATA 2\n"
                           "COLOR_SCALARS rgb 3\n"
                           "0 0.5 1 1 0.5 0\n"
                           "LOOKUP_TABLE my_table 2\n"
                           "0 0 0 1\n"
                           "1 1 1 1\n"
                           "SCALARS region int\n"
                           "LOOKUP_TABLE default\n"
                           "7 -9\n";
  const fs::path p = write("rich.vtk", text);

  strata::MeshFileInfo info;
  const strata::Mesh by_default = read(p, "", &info);
  EXPECT_EQ(by_default.scalar_name, "temperature");
  EXPECT_EQ(by_default.scalars, (std::vector<float>{1, 2, 3, 4, 5}));
  EXPECT_EQ(by_default.positions.size(), 5u);
  ASSERT_EQ(by_default.tets.size(), 2u);
  EXPECT_EQ(by_default.tets[1], glm::uvec4(1, 2, 3, 4));
  EXPECT_EQ(info.format, "VTK legacy 5.1 ASCII");
  EXPECT_EQ(info.arrays, (std::vector<std::string>{"temperature (point, 1 component)", "velocity (point, 3 components)",
                                                   "flux (point, 3 components)", "region (cell, 1 component)"}));

  strata::MeshFileInfo vinfo;
  const strata::Mesh velocity = read(p, "velocity", &vinfo);
  EXPECT_EQ(velocity.scalar_name, "velocity");
  ASSERT_EQ(velocity.scalars.size(), 5u);
  const float expected_velocity[] = {5.0f, 3.0f, 0.0f, 7.0f, std::sqrt(3.0f)};
  for (int i = 0; i < 5; ++i) EXPECT_FLOAT_EQ(velocity.scalars[i], expected_velocity[i]) << i;
  EXPECT_THAT(testing::PrintToString(vinfo.notes), HasSubstr("magnitude"));
  EXPECT_THAT(testing::PrintToString(vinfo.notes), HasSubstr("velocity"));

  const strata::Mesh flux = read(p, "flux");
  const float expected_flux[] = {1.0f, 2.0f, 3.0f, std::sqrt(3.0f), 7.0f};
  ASSERT_EQ(flux.scalars.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_FLOAT_EQ(flux.scalars[i], expected_flux[i]) << i;
  EXPECT_EQ(flux.scalar_location, strata::ScalarLocation::point);

  const strata::Mesh region = read(p, "region");
  EXPECT_EQ(region.scalar_location, strata::ScalarLocation::cell);
  EXPECT_EQ(region.scalars, (std::vector<float>{7.0f, -9.0f}));

  const std::string err = read_error(p, "normals");
  EXPECT_THAT(err, HasSubstr(p.string()));
  EXPECT_THAT(err, HasSubstr("'normals'"));
  EXPECT_THAT(err, HasSubstr("temperature (point, 1 component), velocity (point, 3 components)"));
  EXPECT_THAT(err, HasSubstr("region (cell, 1 component)"));
}

TEST_F(VtkLegacy, BinarySkipsEveryAttributeKind) {
  Binary b;
  b.text("# vtk DataFile Version 4.2\ntitle\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  b.text("FIELD FieldData 1\nCYCLE 1 1 int\n").be(42, 4).text("\n");
  b.text("POINTS 5 double\n");
  const double pts[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  for (double v : pts) b.f64(v);
  b.text("\nMETADATA\nINFORMATION 0\n\n");
  b.text("CELLS 2 10\n");
  for (int v : {4, 0, 1, 2, 3, 4, 1, 2, 3, 4}) b.be(static_cast<std::uint64_t>(v), 4);
  b.text("\nCELL_TYPES 2\n").be(10, 4).be(10, 4).text("\n");
  b.text("CELL_DATA 2\n");
  b.text("COLOR_SCALARS rgba 4\n").bytes({1, 2, 3, 4, 5, 6, 7, 8});  // no newline before the next keyword
  b.text("LOOKUP_TABLE lut 1\n").bytes({0xff, 0x00, 0x20, 0x0a}).text("\n");
  b.text("FIELD FieldData 3\n");
  b.text("names 1 2 string\n");
  b.be(0xC0 | 3, 1).text("abc");
  const std::string long_name(100, 'n');
  b.be(0x8000 | long_name.size(), 2).text(long_name).text("\n");
  b.text("flags 1 2 bit\n").be(0x80, 1).text("\n");
  b.text("ids 1 2 vtktypeint64\n").be(5, 8).be(static_cast<std::uint64_t>(-6), 8).text("\n");
  b.text("METADATA\nINFORMATION 0\n\n");
  b.text("POINT_DATA 5\n");
  b.text("NORMALS n float\n");
  for (int i = 0; i < 15; ++i) b.f32(static_cast<float>(i));
  b.text("\n\n\nSCALARS phi double\n");  // extra blank lines, no LOOKUP_TABLE line
  for (double v : {0.25, -0.5, 1e300, 3.0, 4.0}) b.f64(v);
  b.text("\nSCALARS u8 unsigned_char 1\nLOOKUP_TABLE default\n").bytes({0x00, 0x7f, 0x80, 0xfe, 0xff}).text("\n");
  const fs::path p = write("skips.vtk", b.data);

  strata::MeshFileInfo info;
  const strata::Mesh phi = read(p, "", &info);
  EXPECT_EQ(phi.scalar_name, "phi");
  EXPECT_EQ(phi.scalars[0], 0.25f);
  EXPECT_EQ(phi.scalars[1], -0.5f);
  EXPECT_TRUE(std::isinf(phi.scalars[2]));  // beyond float: infinity, for validate_mesh to report
  EXPECT_EQ(phi.positions[4], glm::vec3(1, 1, 1));
  EXPECT_EQ(info.arrays, (std::vector<std::string>{"flags (cell, 1 component)", "ids (cell, 1 component)",
                                                   "phi (point, 1 component)", "u8 (point, 1 component)"}));

  EXPECT_EQ(read(p, "ids").scalars, (std::vector<float>{5.0f, -6.0f}));
  EXPECT_EQ(read(p, "flags").scalars, (std::vector<float>{1.0f, 0.0f}));
  EXPECT_EQ(read(p, "u8").scalars, (std::vector<float>{0, 127, 128, 254, 255}));
}

TEST_F(VtkLegacy, DefaultPrefersPointDataEvenAfterCellData) {
  const std::string cells =
      "CELLS 1 5\n4 0 1 2 3\n"
      "CELL_TYPES 1\n10\n";
  const std::string cell_first = std::string(kHeader51) + kTwoTetPoints + cells +
                                 "CELL_DATA 1\nSCALARS c float\n2.5\n"
                                 "POINT_DATA 5\nSCALARS p float\n1 2 3 4 5\n";
  const strata::Mesh m = read(write("cell_first.vtk", cell_first));
  EXPECT_EQ(m.scalar_name, "p");
  EXPECT_EQ(m.scalar_location, strata::ScalarLocation::point);

  const std::string cell_only = std::string(kHeader51) + kTwoTetPoints + cells + "CELL_DATA 1\nSCALARS c float\n2.5\n";
  const strata::Mesh c = read(write("cell_only.vtk", cell_only));
  EXPECT_EQ(c.scalar_name, "c");
  EXPECT_EQ(c.scalar_location, strata::ScalarLocation::cell);
  EXPECT_EQ(c.scalars, std::vector<float>{2.5f});

  const std::string none = std::string(kHeader51) + kTwoTetPoints + cells;
  const fs::path p = write("none.vtk", none);
  const std::string err = read_error(p);
  EXPECT_THAT(err, HasSubstr(p.string()));
  EXPECT_THAT(err, HasSubstr("no point or cell data array"));
  EXPECT_THAT(read_error(p, "phi"), HasSubstr("'phi' (available: none)"));
}

TEST_F(VtkLegacy, TruncatedBinaryIsRefused) {
  const std::string full = slurp(kData / "elbow.vtk");
  const fs::path p = write("half.vtk", full.substr(0, full.size() / 2));
  const std::string err = read_error(p);
  EXPECT_THAT(err, HasSubstr(p.string()));
  EXPECT_THAT(err, HasSubstr("truncated"));
  EXPECT_THAT(err, HasSubstr("CELLS"));
  EXPECT_THAT(err, HasSubstr("byte offset"));
}

TEST_F(VtkLegacy, TruncatedAsciiIsRefused) {
  const fs::path ascii = file("elbow_ascii.vtk");
  strata::write_vtk_legacy(ascii, read(kData / "elbow.vtk"), strata::VtkEncoding::ascii);
  const std::string full = slurp(ascii);
  // One cut inside the cells, one in the last few values, where the byte-count check alone cannot tell.
  for (std::size_t cut : {full.size() / 2, full.size() - 20}) {
    const fs::path p = write("cut.vtk", full.substr(0, cut));
    const std::string err = read_error(p);
    EXPECT_THAT(err, HasSubstr(p.string()));
    EXPECT_THAT(err, HasSubstr("truncated"));
    EXPECT_THAT(err, HasSubstr("line "));
  }
}

TEST_F(VtkLegacy, OffsetsOutOfRange) {
  const std::string text = std::string(kHeader51) + kTwoTetPoints +
                           "CELLS 3 8\n"
                           "OFFSETS vtktypeint64\n"
                           "0 4 9\n"
                           "CONNECTIVITY vtktypeint64\n"
                           "0 1 2 3 1 2 3 4\n"
                           "CELL_TYPES 2\n10 10\n";
  const fs::path p = write("offsets.vtk", text);
  const std::string err = read_error(p);
  EXPECT_THAT(err, HasSubstr(p.string()));
  EXPECT_THAT(err, HasSubstr("line 10"));
  EXPECT_THAT(err, HasSubstr("OFFSETS value 2 (9) is out of range"));

  std::string decreasing = text;
  decreasing.replace(decreasing.find("CELLS 3 8\nOFFSETS vtktypeint64\n0 4 9"), 36,
                     "CELLS 4 8\nOFFSETS vtktypeint64\n0 5 3 8");
  EXPECT_THAT(read_error(write("decreasing.vtk", decreasing)), HasSubstr("less than the previous offset"));

  std::string short_end = text;
  short_end.replace(short_end.find("0 4 9"), 5, "0 4 7");
  EXPECT_THAT(read_error(write("short_end.vtk", short_end)), HasSubstr("must equal the 8 CONNECTIVITY entries"));
}

TEST_F(VtkLegacy, UnsupportedCellType) {
  const std::string text = std::string(kHeader51) +
                           "POINTS 9 float\n"
                           "0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1 2 2 2\n"
                           "CELLS 2 14\n"
                           "4 0 1 3 4\n"
                           "8 0 1 2 3 4 5 6 7\n"
                           "CELL_TYPES 2\n"
                           "10\n"
                           "25\n";
  const fs::path p = write("quadratic_hex.vtk", text);
  const std::string err = read_error(p);
  EXPECT_THAT(err, HasSubstr(p.string()));
  EXPECT_THAT(err, HasSubstr("cell 1 has type 25 (VTK_QUADRATIC_HEXAHEDRON)"));
  EXPECT_THAT(err, HasSubstr("line 12"));

  std::string unknown = text;
  unknown.replace(unknown.find("CELL_TYPES 2\n10\n25"), 18, "CELL_TYPES 2\n10\n99");
  EXPECT_THAT(read_error(write("unknown.vtk", unknown)), HasSubstr("cell 1 has type 99;"));

  std::string short_hex = text;
  short_hex.replace(short_hex.find("CELLS 2 14\n4 0 1 3 4\n8 0 1 2 3 4 5 6 7\nCELL_TYPES 2\n10\n25"), 60,
                    "CELLS 2 13\n4 0 1 3 4\n7 0 1 2 3 4 5 6\nCELL_TYPES 2\n10\n12");
  EXPECT_THAT(read_error(write("short_hex.vtk", short_hex)), HasSubstr("is a hexahedron (type 12) with 7 points instead of 8"));

  const std::string three_point_tet = std::string(kHeader51) + kTwoTetPoints + "CELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n10\n";
  EXPECT_THAT(read_error(write("tri.vtk", three_point_tet)), HasSubstr("with 3 points instead of 4"));
}

double tet_volume(const strata::Mesh& m, const glm::uvec4& t) {
  const glm::dvec3 a(m.positions[t[0]]), b(m.positions[t[1]]), c(m.positions[t[2]]), d(m.positions[t[3]]);
  return std::abs(glm::dot(b - a, glm::cross(c - a, d - a))) / 6.0;
}

// One cell of each non-tetrahedral kind, with the cell's index as cell data: each must become tetrahedra
// filling exactly its closed-form volume, and carry its own cell's value.
TEST_F(VtkLegacy, SplitsVolumeCellsIntoTetrahedra) {
  const std::string text = std::string(kHeader51) +
                           "POINTS 37 float\n"
                           // hexahedron, VTK order: bottom 0-3 counter-clockwise, top 4-7
                           "0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
                           // voxel at x + 2, VTK's voxel order (x fastest, then y, then z)
                           "2 0 0 3 0 0 2 1 0 3 1 0 2 0 1 3 0 1 2 1 1 3 1 1\n"
                           // wedge at x + 4: triangle (0,0) (1,0) (0,1) at z = 0 and z = 1
                           "4 0 0 5 0 0 4 1 0 4 0 1 5 0 1 4 1 1\n"
                           // pyramid at x + 6: unit square base, apex 1 above its corner
                           "6 0 0 7 0 0 7 1 0 6 1 0 6 0 1\n"
                           // quadratic tetrahedron at x + 8: corners, then mid-edge nodes, the last one
                           // off its edge (a curved cell), which the linear rendering ignores
                           "8 0 0 9 0 0 8 1 0 8 0 1 8.5 0 0 8.5 0.5 0 8 0.5 0 8 0 0.5 8.5 0 0.5 8 0.5 0.6\n"
                           "CELLS 5 42\n"
                           "8 0 1 2 3 4 5 6 7\n"
                           "8 8 9 10 11 12 13 14 15\n"
                           "6 16 17 18 19 20 21\n"
                           "5 22 23 24 25 26\n"
                           "10 27 28 29 30 31 32 33 34 35 36\n"
                           "CELL_TYPES 5\n12 11 13 14 24\n"
                           "CELL_DATA 5\nSCALARS cell float 1\nLOOKUP_TABLE default\n0 1 2 3 4\n";
  strata::MeshFileInfo info;
  const strata::Mesh m = read(write("cells.vtk", text), "", &info);
  EXPECT_EQ(m.positions.size(), 37u) << "no cell here needs a centre vertex";
  ASSERT_EQ(m.scalars.size(), m.tets.size());
  const double expected[] = {1.0, 1.0, 0.5, 1.0 / 3.0, 1.0 / 6.0};
  double volume[5] = {};
  for (std::size_t i = 0; i < m.tets.size(); ++i) {
    const auto cell = static_cast<int>(m.scalars[i]);
    ASSERT_GE(cell, 0);
    ASSERT_LT(cell, 5);
    const double v = tet_volume(m, m.tets[i]);
    EXPECT_GT(v, 1e-6) << "tetrahedron " << i << " of cell " << cell << " is degenerate";
    volume[cell] += v;
  }
  for (int c = 0; c < 5; ++c) EXPECT_NEAR(volume[c], expected[c], 1e-6) << "cell " << c;
  EXPECT_EQ(m.tets.size(), 6u + 6u + 3u + 2u + 1u);
  const auto has_note = [&](const std::string& s) {
    return std::any_of(info.notes.begin(), info.notes.end(), [&](const std::string& n) { return n.find(s) != n.npos; });
  };
  EXPECT_TRUE(has_note("1 hexahedron split into tetrahedra"));
  EXPECT_TRUE(has_note("1 voxel split"));
  EXPECT_TRUE(has_note("1 wedge split"));
  EXPECT_TRUE(has_note("1 pyramid split"));
  EXPECT_TRUE(has_note("1 quadratic tetrahedron drawn by its 4 corners"));
}

// Labelled so that no two opposite faces' lowest-index diagonals are parallel: no split on the corners
// alone conforms, so a centre vertex is added, carrying the mean of a linear point field (exact there).
TEST_F(VtkLegacy, HexahedronNeedingACentreVertex) {
  const std::string text = std::string(kHeader51) +
                           "POINTS 8 float\n"
                           "0 0 0 1 1 0 1 0 0 0 1 0 1 0 1 0 0 1 1 1 1 0 1 1\n"
                           "CELLS 1 9\n8 0 2 1 3 5 4 6 7\nCELL_TYPES 1\n12\n"
                           "POINT_DATA 8\nSCALARS f float 1\nLOOKUP_TABLE default\n"
                           // f = x + 2y + 3z
                           "0 3 1 2 4 3 6 5\n";
  strata::MeshFileInfo info;
  const strata::Mesh m = read(write("centre.vtk", text), "", &info);
  ASSERT_EQ(m.positions.size(), 9u);
  EXPECT_EQ(m.positions[8], glm::vec3(0.5f));
  ASSERT_EQ(m.scalars.size(), 9u);
  EXPECT_FLOAT_EQ(m.scalars[8], 0.5f + 1.0f + 1.5f);
  EXPECT_EQ(m.tets.size(), 12u);
  double volume = 0.0;
  for (const auto& t : m.tets) volume += tet_volume(m, t);
  EXPECT_NEAR(volume, 1.0, 1e-6);
  EXPECT_TRUE(std::any_of(info.notes.begin(), info.notes.end(),
                          [](const std::string& n) { return n.find("centre vertex") != n.npos; }));
}

// Two hexahedra sharing a face, under many labellings: the split is conforming when every triangle is
// either on the outer boundary (two per outer quad, 10 quads) or shared by exactly two tetrahedra.
TEST_F(VtkLegacy, HexahedronSplitIsConforming) {
  const glm::vec3 corners[12] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1},
                                 {1, 1, 1}, {0, 1, 1}, {2, 0, 0}, {2, 1, 0}, {2, 0, 1}, {2, 1, 1}};
  const int hexes[2][8] = {{0, 1, 2, 3, 4, 5, 6, 7}, {1, 8, 9, 2, 5, 10, 11, 6}};
  std::mt19937 rng(7);
  std::vector<int> label(12);
  for (int trial = 0; trial < 40; ++trial) {
    for (int i = 0; i < 12; ++i) label[i] = i;
    std::shuffle(label.begin(), label.end(), rng);
    std::vector<glm::vec3> at(12);
    for (int i = 0; i < 12; ++i) at[label[i]] = corners[i];
    std::string text = std::string(kHeader51) + "POINTS 12 float\n";
    for (const auto& p : at) text += std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
    text += "CELLS 2 18\n";
    for (const auto& h : hexes) {
      text += "8";
      for (int k : h) text.append(" ").append(std::to_string(label[k]));
      text += "\n";
    }
    text += "CELL_TYPES 2\n12 12\nCELL_DATA 2\nSCALARS c float 1\nLOOKUP_TABLE default\n0 1\n";
    const strata::Mesh m = read(write("pair" + std::to_string(trial) + ".vtk", text));
    std::map<std::array<std::uint32_t, 3>, int> faces;
    double volume = 0.0;
    for (const auto& t : m.tets) {
      volume += tet_volume(m, t);
      for (int skip = 0; skip < 4; ++skip) {
        std::array<std::uint32_t, 3> f{};
        for (int k = 0, n = 0; k < 4; ++k)
          if (k != skip) f[n++] = t[k];
        std::sort(f.begin(), f.end());
        ++faces[f];
      }
    }
    int boundary = 0;
    for (const auto& [f, count] : faces) {
      EXPECT_LE(count, 2) << "trial " << trial;
      boundary += count == 1;
    }
    EXPECT_EQ(boundary, 20) << "trial " << trial << ": the shared face is cut differently on its two sides";
    EXPECT_NEAR(volume, 2.0, 1e-5) << "trial " << trial;
  }
}

TEST_F(VtkLegacy, NanCoordinateIsLeftForValidation) {
  const std::string text = std::string(kHeader51) +
                           "POINTS 4 float\n"
                           "0 0 0 1 0 0 0 nan 0 0 0 1\n"
                           "CELLS 1 5\n4 0 1 2 3\n"
                           "CELL_TYPES 1\n10\n"
                           "POINT_DATA 4\nSCALARS s float 1\nLOOKUP_TABLE default\n0 1 2 3\n";
  const fs::path p = write("nan.vtk", text);
  const strata::Mesh m = read(p);
  EXPECT_TRUE(std::isnan(m.positions[2].y));
  try {
    strata::read_mesh(p, {});
    ADD_FAILURE() << "a NaN coordinate passed validation";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("non-finite"));
  }
}

TEST_F(VtkLegacy, MissingScalarListsAvailableArrays) {
  const std::string err = read_error(kData / "elbow.vtk", "temperature");
  EXPECT_THAT(err, HasSubstr((kData / "elbow.vtk").string()));
  EXPECT_THAT(err, HasSubstr("'temperature'"));
  EXPECT_THAT(err, HasSubstr("available: laplace (point, 1 component)"));
}

TEST_F(VtkLegacy, HugeClaimsAreRefusedBeforeAllocating) {
  const std::string claim = "POINTS 1099511627776 float\n";
  for (const char* encoding : {"ASCII", "BINARY"}) {
    std::string text =
        std::string("# vtk DataFile Version 4.2\nhuge\n") + encoding + "\nDATASET UNSTRUCTURED_GRID\n" + claim;
    text.resize(200, '1');
    const fs::path p = write(std::string("huge_") + encoding + ".vtk", text);
    const auto start = std::chrono::steady_clock::now();
    const std::string err = read_error(p);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
    EXPECT_THAT(err, HasSubstr(p.string()));
    EXPECT_THAT(err, HasSubstr("POINTS declares 3298534883328 values"));
    EXPECT_THAT(err, HasSubstr("truncated"));
  }

  const std::string pre = std::string(kHeader51) + kTwoTetPoints;
  EXPECT_THAT(read_error(write("cells.vtk", pre + "CELLS 9000000000 9000000000\n4 0 1 2 3\n")),
              HasSubstr("CELLS declares 9000000000 values"));
  EXPECT_THAT(read_error(write("offsets.vtk", pre + "CELLS 3000000000 8\nOFFSETS int\n0 4 8\n")),
              HasSubstr("OFFSETS declares 3000000000 values"));
  const std::string cells = "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
  EXPECT_THAT(read_error(write("field.vtk", pre + cells + "POINT_DATA 5\nFIELD f 1\nx 18446744073709551615 5 float\n")),
              HasSubstr("is too large"));
  EXPECT_THAT(read_error(write("comp.vtk", pre + cells + "POINT_DATA 5\nSCALARS s float 4000000000\n1\n")),
              HasSubstr("truncated"));
  EXPECT_THAT(read_error(write("over.vtk", pre + "CELLS 99999999999999999999 1\n")), HasSubstr("is too large"));
}

TEST_F(VtkLegacy, MalformedInputNamesLineAndProblem) {
  const std::string cells = "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
  const std::string good =
      std::string(kHeader51) + kTwoTetPoints + cells + "POINT_DATA 5\nSCALARS s float\n1 2 3 4 5\n";
  ASSERT_EQ(read(write("good.vtk", good)).scalars.size(), 5u);

  struct Case {
    std::string from, to, message;
  };
  const Case cases[] = {
      {"0 1 0\n0 0 1", "0 1 0\n0 zero 1", "line 7: POINTS value 10: 'zero' is not a number"},
      {"CELLS 1 5", "CELLS -1 5", "line 8: CELLS: negative cell count '-1'"},
      {"CELLS 1 5", "CELLS one 5", "expected a cell count, found 'one'"},
      {"CELL_TYPES 1", "CELL_TYPES 2", "CELL_TYPES declares 2 cells, but CELLS has 1"},
      {"POINT_DATA 5", "POINT_DATA 4", "POINT_DATA 4 does not match the 5 points"},
      {"POINT_DATA 5", "BOGUS 5", "line 12: unknown keyword 'BOGUS'"},
      {"4 0 1 2 3", "5 0 1 2 3", "cell 0 declares 5 points"},
      {"CELLS 1 5\n4 0 1 2 3", "CELLS 1 6\n4 0 1 2 3 9", "line 9: CELLS has entries left after its 1 cell"},
      {"CELLS 1 5", "CELLS 1 6", "line 10: CELLS value 5: 'CELL_TYPES' is not an integer"},
      {"CELLS 1 5", "CELLS 2 5", "CELLS declares 2 cells in 5 entries, but the entries hold 1"},
      {"4 0 1 2 3", "4 0 1 2 -3", "CELLS value 4: -3 is not a valid point index"},
      {"float\n1 2 3 4 5", "float\n1 2 3 4", "line 13: SCALARS 's' declares 5 values, but only 8 bytes remain"},
      {"float\n1 2 3 4 5\n", "float\n1.5 2.5 3.5 4.5", "line 14: unexpected end of file: SCALARS 's' has only 4 of 5"},
      {"float\n1 2 3 4 5", "float\n1 2 3 4 5 6", "unknown keyword '6'"},
      {"SCALARS s float", "SCALARS s quaternion", "unknown data type 'quaternion'"},
      {"ASCII", "TEXT", "line 3: expected ASCII or BINARY, found 'TEXT'"},
      {"UNSTRUCTURED_GRID", "POLYDATA", "DATASET 'POLYDATA' is not supported"},
      {"# vtk DataFile", "# vtk Data File", "line 1: not a VTK legacy file"},
      {"POINTS 5 float", "POINTS 5", "malformed POINTS line"},
      {"POINTS 5 float", "POINTS 5 string", "cannot hold coordinates"},
      {"SCALARS s float", "SCALARS s float 0", "SCALARS with no components"},
  };
  for (const Case& c : cases) {
    std::string text = good;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    const fs::path p = write("bad.vtk", text);
    const std::string err = read_error(p);
    EXPECT_THAT(err, HasSubstr(p.string() + ": ")) << c.to;
    EXPECT_THAT(err, HasSubstr(c.message)) << c.to;
  }

  const fs::path empty = write("empty.vtk", "");
  EXPECT_THAT(read_error(empty), HasSubstr("not a VTK legacy file"));
  EXPECT_THAT(read_error(write("header.vtk", "# vtk DataFile Version 4.2\nt\n")), HasSubstr("truncated"));
  EXPECT_THAT(read_error(write("nodata.vtk", std::string(kHeader51) + kTwoTetPoints)), HasSubstr("no CELLS"));
  EXPECT_THAT(read_error(file("does_not_exist.vtk")), HasSubstr("cannot open"));
}

// The reader refuses it itself, since splitting a hexahedron reads its corners' positions.
TEST_F(VtkLegacy, IndexBeyondPointsIsRefused) {
  const std::string text = std::string(kHeader51) + kTwoTetPoints +
                           "CELLS 1 5\n4 0 1 2 7\nCELL_TYPES 1\n10\nPOINT_DATA 5\nSCALARS s float\n1 2 3 4 5\n";
  const fs::path p = write("index.vtk", text);
  try {
    strata::read_mesh(p, {});
    ADD_FAILURE() << "an out-of-range point index passed";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("cell 0 uses point 7, but POINTS has 5 points"));
  }
}

// Damaged copies of real files must only ever produce strata::Error (or a mesh), never a crash, a
// hang or another exception; run under ASan this also shows nothing is read out of bounds.
TEST_F(VtkLegacy, DamagedFilesFailCleanly) {
  const std::string binary = slurp(kData / "elbow.vtk");
  const fs::path ascii_path = file("elbow_ascii.vtk");
  strata::write_vtk_legacy(ascii_path, read(kData / "elbow.vtk"), strata::VtkEncoding::ascii,
                           strata::VtkLayout::offsets);
  const std::string ascii = slurp(ascii_path);
  std::mt19937 rng(1234);
  int errors = 0;
  for (const std::string* original : {&binary, &ascii}) {
    for (int trial = 0; trial < 150; ++trial) {
      std::string damaged = *original;
      if (trial % 3 == 0) {
        damaged.resize(rng() % damaged.size());
      } else {
        // Corrupt the first few kilobytes, where the headers and keyword lines are, more often.
        const std::size_t span = trial % 3 == 1 ? std::min<std::size_t>(4096, damaged.size()) : damaged.size();
        for (int k = 0; k < 4; ++k) damaged[rng() % span] = static_cast<char>(rng());
      }
      const fs::path p = write("damaged.vtk", damaged);
      try {
        strata::read_mesh(p, {});
      } catch (const strata::Error& e) {
        ++errors;
        EXPECT_THAT(e.what(), HasSubstr(p.string()));
      } catch (const std::exception& e) {
        ADD_FAILURE() << "trial " << trial << ": not a strata::Error: " << e.what();
      }
    }
  }
  EXPECT_GT(errors, 50);
}
