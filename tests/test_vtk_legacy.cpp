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
#include <random>
#include <string>
#include <vector>

#include "error.hpp"
#include "mesh.hpp"
#include "mesh_reader.hpp"

#ifndef STRATA_TEST_DATA_DIR
#define STRATA_TEST_DATA_DIR "/work/main/tests/data"
#endif

namespace fs = std::filesystem;
using testing::HasSubstr;

namespace {

const fs::path kData = STRATA_TEST_DATA_DIR;

// Each test gets its own directory, so tests may run in parallel processes without clobbering files.
class VtkLegacy : public testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    dir_ = fs::temp_directory_path() / ("strata_vtk_" + std::to_string(stamp) + "_" + std::to_string(counter++) + "_" +
                                        std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  fs::path file(const std::string& name) const { return dir_ / name; }

  fs::path write(const std::string& name, const std::string& contents) const {
    const fs::path p = file(name);
    std::ofstream out(p, std::ios::binary);
    out << contents;
    return p;
  }

  fs::path dir_;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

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

std::vector<std::uint32_t> bits(const std::vector<float>& v) {
  std::vector<std::uint32_t> out;
  for (float f : v) out.push_back(std::bit_cast<std::uint32_t>(f));
  return out;
}

std::vector<std::uint32_t> bits(const std::vector<glm::vec3>& v) {
  std::vector<std::uint32_t> out;
  for (const auto& p : v)
    for (int k = 0; k < 3; ++k) out.push_back(std::bit_cast<std::uint32_t>(p[k]));
  return out;
}

void expect_identical(const strata::Mesh& a, const strata::Mesh& b) {
  EXPECT_EQ(bits(a.positions), bits(b.positions));
  ASSERT_EQ(a.tets.size(), b.tets.size());
  for (std::size_t i = 0; i < a.tets.size(); ++i) EXPECT_EQ(a.tets[i], b.tets[i]) << "cell " << i;
  EXPECT_EQ(bits(a.scalars), bits(b.scalars));
  EXPECT_EQ(a.scalar_location, b.scalar_location);
  EXPECT_EQ(a.scalar_name, b.scalar_name);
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
                           "12\n";
  const fs::path p = write("hex.vtk", text);
  const std::string err = read_error(p);
  EXPECT_THAT(err, HasSubstr(p.string()));
  EXPECT_THAT(err, HasSubstr("cell 1 has type 12 (VTK_HEXAHEDRON)"));
  EXPECT_THAT(err, HasSubstr("line 12"));

  std::string triangle = text;
  triangle.replace(triangle.find("CELL_TYPES 2\n10\n12"), 18, "CELL_TYPES 2\n10\n99");
  EXPECT_THAT(read_error(write("unknown.vtk", triangle)), HasSubstr("cell 1 has type 99;"));

  const std::string three_point_tet = std::string(kHeader51) + kTwoTetPoints + "CELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n10\n";
  EXPECT_THAT(read_error(write("tri.vtk", three_point_tet)), HasSubstr("with 3 points instead of 4"));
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

TEST_F(VtkLegacy, IndexBeyondPointsIsCaughtByValidation) {
  const std::string text = std::string(kHeader51) + kTwoTetPoints +
                           "CELLS 1 5\n4 0 1 2 7\nCELL_TYPES 1\n10\nPOINT_DATA 5\nSCALARS s float\n1 2 3 4 5\n";
  const fs::path p = write("index.vtk", text);
  try {
    strata::read_mesh(p, {});
    ADD_FAILURE() << "an out-of-range point index passed";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("refers to point 7"));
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
