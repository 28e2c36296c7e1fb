#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "tests/mesh_compare.hpp"
#include "tests/scratch_dir.hpp"

namespace fs = std::filesystem;
using testing::HasSubstr;

namespace {

const fs::path kData = STRATA_TEST_DATA_DIR;

class Vtu : public strata::testing_support::ScratchDirTest {
 protected:
  Vtu() : ScratchDirTest("strata_vtu_") {}
};

using strata::testing_support::bits;
using strata::testing_support::expect_identical;
using strata::testing_support::slurp;

strata::Mesh read(const fs::path& path, const std::string& scalar = "", strata::MeshFileInfo* info = nullptr) {
  strata::MeshReadOptions options;
  options.scalar = scalar;
  return strata::read_vtu(path, options, info);
}

// Reads `path` expecting failure; returns the message.
std::string read_error(const fs::path& path, const std::string& scalar = "") {
  try {
    read(path, scalar);
  } catch (const strata::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " was read without an error";
  return "";
}

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t group = 0;
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    for (std::size_t k = 0; k < 3; ++k) group = (group << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(group >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

std::string zlib_compress(const std::string& data) {
  uLongf size = compressBound(static_cast<uLong>(data.size()));
  std::string out(size, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(data.data()),
                           static_cast<uLong>(data.size()), Z_BEST_COMPRESSION);
  EXPECT_EQ(rc, Z_OK);
  out.resize(size);
  return out;
}

// One DataArray as the test builder writes it.
struct Array {
  std::string name;
  std::string type;
  int components = 1;
  std::vector<double> values;
};

struct Piece {
  Array points, connectivity, offsets, types;
  std::vector<Array> point_data, cell_data;
};

enum class Encoding {
  ascii,
  inline_base64,
  inline_base64_zlib,
  appended_raw,
  appended_raw_zlib,
  appended_base64,
  appended_base64_zlib
};

struct Style {
  Encoding encoding = Encoding::ascii;
  bool big_endian = false;
  bool uint64_header = false;  // otherwise no header_type attribute: UInt32, as in version 0.1 files
  std::size_t block_size = 32768;
  bool combined_base64 = false;  // header and data in one base64 stream, as meshio writes them
  // Edits the header and payload bytes of the named array before they are encoded.
  std::function<void(const std::string& name, std::string& header, std::string& payload)> tamper = nullptr;
};

bool compressed(Encoding e) {
  return e == Encoding::inline_base64_zlib || e == Encoding::appended_raw_zlib || e == Encoding::appended_base64_zlib;
}

std::size_t type_size(const std::string& type) {
  if (type == "Int8" || type == "UInt8") return 1;
  if (type == "Int16" || type == "UInt16") return 2;
  if (type == "Int32" || type == "UInt32" || type == "Float32") return 4;
  return 8;
}

std::string integer_bytes(std::uint64_t v, std::size_t n, bool big_endian) {
  std::string out;
  for (std::size_t i = 0; i < n; ++i) out += static_cast<char>((v >> (8 * (big_endian ? n - 1 - i : i))) & 0xff);
  return out;
}

std::string pack(const Array& a, bool big_endian) {
  std::string out;
  for (double v : a.values) {
    std::uint64_t word = 0;
    if (a.type == "Float32")
      word = std::bit_cast<std::uint32_t>(static_cast<float>(v));
    else if (a.type == "Float64")
      word = std::bit_cast<std::uint64_t>(v);
    else
      word = static_cast<std::uint64_t>(static_cast<std::int64_t>(v));
    out += integer_bytes(word, type_size(a.type), big_endian);
  }
  return out;
}

std::string ascii_values(const Array& a) {
  std::string out;
  for (double v : a.values) {
    char tmp[32];
    const auto r = a.type == "Float32"   ? std::to_chars(tmp, tmp + sizeof tmp, static_cast<float>(v))
                   : a.type == "Float64" ? std::to_chars(tmp, tmp + sizeof tmp, v)
                                         : std::to_chars(tmp, tmp + sizeof tmp, static_cast<std::int64_t>(v));
    if (!out.empty()) out += ' ';
    out.append(tmp, r.ptr);
  }
  return out;
}

// A VTU file as ParaView lays it out, with its arrays in the given encoding.
std::string build(const std::vector<Piece>& pieces, const Style& s) {
  const bool appended = s.encoding == Encoding::appended_raw || s.encoding == Encoding::appended_raw_zlib ||
                        s.encoding == Encoding::appended_base64 || s.encoding == Encoding::appended_base64_zlib;
  const bool raw = s.encoding == Encoding::appended_raw || s.encoding == Encoding::appended_raw_zlib;
  const std::size_t header = s.uint64_header ? 8 : 4;
  std::string appended_data;
  const auto element = [&](const Array& a) {
    std::string head = "        <DataArray type=\"" + a.type + "\" Name=\"" + a.name + "\"";
    if (a.components != 1) head += " NumberOfComponents=\"" + std::to_string(a.components) + "\"";
    if (s.encoding == Encoding::ascii)
      return head + " format=\"ascii\">\n          " + ascii_values(a) + "\n        </DataArray>\n";
    const std::string data = pack(a, s.big_endian);
    std::string head_bytes, payload;
    if (compressed(s.encoding)) {
      const std::size_t blocks = (data.size() + s.block_size - 1) / s.block_size;
      head_bytes = integer_bytes(blocks, header, s.big_endian) + integer_bytes(s.block_size, header, s.big_endian) +
                   integer_bytes(data.size() % s.block_size, header, s.big_endian);
      for (std::size_t b = 0; b < blocks; ++b) {
        const std::string z = zlib_compress(data.substr(b * s.block_size, s.block_size));
        head_bytes += integer_bytes(z.size(), header, s.big_endian);
        payload += z;
      }
    } else {
      head_bytes = integer_bytes(data.size(), header, s.big_endian);
      payload = data;
    }
    if (s.tamper) s.tamper(a.name, head_bytes, payload);
    const std::string encoded = s.combined_base64 ? base64(head_bytes + payload) : base64(head_bytes) + base64(payload);
    if (!appended) return head + " format=\"binary\">\n          " + encoded + "\n        </DataArray>\n";
    const std::size_t offset = appended_data.size();
    appended_data += raw ? head_bytes + payload : encoded;
    return head + " format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
  };

  std::string xml =
      std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"") +
      (s.big_endian ? "BigEndian" : "LittleEndian") + "\"" + (s.uint64_header ? " header_type=\"UInt64\"" : "") +
      (compressed(s.encoding) ? " compressor=\"vtkZLibDataCompressor\"" : "") + ">\n  <UnstructuredGrid>\n";
  for (const Piece& p : pieces) {
    xml += "    <Piece NumberOfPoints=\"" + std::to_string(p.points.values.size() / 3) + "\" NumberOfCells=\"" +
           std::to_string(p.offsets.values.size()) + "\">\n      <PointData>\n";
    for (const Array& a : p.point_data) xml += element(a);
    xml += "      </PointData>\n      <CellData>\n";
    for (const Array& a : p.cell_data) xml += element(a);
    xml += "      </CellData>\n      <Points>\n" + element(p.points) + "      </Points>\n      <Cells>\n";
    xml += element(p.connectivity) + element(p.offsets) + element(p.types) + "      </Cells>\n    </Piece>\n";
  }
  xml += "  </UnstructuredGrid>\n";
  if (appended)
    xml += std::string("  <AppendedData encoding=\"") + (raw ? "raw" : "base64") + "\">\n   _" + appended_data +
           "\n  </AppendedData>\n";
  return xml + "</VTKFile>\n";
}

// Two tetrahedra sharing a face; values chosen so that float rounding shows.
Piece two_tets(const std::string& points_type = "Float32", const std::string& index_type = "Int64") {
  Piece p;
  p.points = {"Points", points_type, 3, {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1.0 / 3.0, 1, 0.1}};
  p.connectivity = {"connectivity", index_type, 1, {0, 1, 2, 3, 1, 2, 3, 4}};
  p.offsets = {"offsets", index_type, 1, {4, 8}};
  p.types = {"types", "UInt8", 1, {10, 10}};
  p.point_data = {{"temperature", "Float64", 1, {0.5, 1.25, -3.0, 1e-3, 0.1}},
                  {"velocity", "Float32", 3, {3, 4, 0, 0, 0, 0, 1, 2, 2, 0, 0, -1, 6, 8, 0}}};
  p.cell_data = {{"region", "Int32", 1, {1, 2}}};
  return p;
}

void expect_two_tets(const strata::Mesh& m, const std::string& points_type = "Float32") {
  const float third = points_type == "Float32" ? 1.0f / 3.0f : static_cast<float>(1.0 / 3.0);
  const std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {third, 1, 0.1f}};
  EXPECT_EQ(bits(m.positions), bits(positions));
  ASSERT_EQ(m.tets.size(), 2u);
  EXPECT_EQ(m.tets[0], glm::uvec4(0, 1, 2, 3));
  EXPECT_EQ(m.tets[1], glm::uvec4(1, 2, 3, 4));
  EXPECT_EQ(m.scalar_name, "temperature");
  EXPECT_EQ(m.scalar_location, strata::ScalarLocation::point);
  EXPECT_EQ(bits(m.scalars), bits(std::vector<float>{0.5f, 1.25f, -3.0f, static_cast<float>(1e-3), 0.1f}));
}

const std::vector<std::string> kTwoTetArrays = {"temperature (point, 1 component)", "velocity (point, 3 components)",
                                                "region (cell, 1 component)"};

// The two tetrahedra as ParaView writes ascii files, with the extras it adds: FieldData, ranges, and an
// InformationKey inside the Points array whose text must not be taken for coordinates.
const char* kParaViewAscii = R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <FieldData>
      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">
        0.5
      </DataArray>
    </FieldData>
    <Piece NumberOfPoints="5" NumberOfCells="2">
      <PointData Scalars="temperature">
        <DataArray type="Float64" Name="temperature" format="ascii" RangeMin="-3" RangeMax="1.25">
          0.5 1.25 -3 0.001 0.1
        </DataArray>
        <DataArray type="Float32" Name="velocity" NumberOfComponents="3" format="ascii" RangeMin="0" RangeMax="10">
          3 4 0 0 0 0 1 2 2 0 0 -1 6 8 0
        </DataArray>
      </PointData>
      <CellData>
        <DataArray type="Int32" Name="region" format="ascii" RangeMin="1" RangeMax="2">
          1 2
        </DataArray>
      </CellData>
      <Points>
        <DataArray type="Float32" Name="Points" NumberOfComponents="3" format="ascii" RangeMin="0" RangeMax="1.4">
          0 0 0 1 0 0
          0 1 0 0 0 1
          0.33333334 1 0.1
          <InformationKey name="L2_NORM_RANGE" location="vtkDataArray" length="2">
            <Value index="0">
              0
            </Value>
            <Value index="1">
              1.4
            </Value>
          </InformationKey>
        </DataArray>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii" RangeMin="0" RangeMax="4">
          0 1 2 3 1 2 3 4
        </DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii" RangeMin="4" RangeMax="8">
          4 8
        </DataArray>
        <DataArray type="UInt8" Name="types" format="ascii" RangeMin="10" RangeMax="10">
          10 10
        </DataArray>
      </Cells>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
)";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// Writes the two tetrahedra to `path` in one encoding, reads and checks them; returns the format reported.
std::string check_two_tets(const fs::path& path, const Style& style, const std::string& points_type = "Float32",
                           const std::string& index_type = "Int64") {
  {
    std::ofstream out(path, std::ios::binary);
    out << build({two_tets(points_type, index_type)}, style);
  }
  strata::MeshFileInfo info;
  expect_two_tets(read(path, "", &info), points_type);
  EXPECT_EQ(info.arrays, kTwoTetArrays);
  return info.format;
}

double total_volume(const strata::Mesh& m) {
  double sum = 0.0;
  for (const auto& t : m.tets)
    sum += std::abs(strata::signed_volume(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]], m.positions[t[3]]));
  return sum;
}

template <class F>
double seconds(F&& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

TEST_F(Vtu, RoundTripsElbowAndPulleyBitExactly) {
  for (const char* name : {"elbow.vtk", "pulley.vtk"}) {
    SCOPED_TRACE(name);
    strata::Mesh original = strata::read_vtk_legacy(kData / name, {}, nullptr);
    strata::validate_mesh(original, name);
    const fs::path p = file("round_trip.vtu");
    strata::write_vtu(p, original);
    strata::MeshFileInfo info;
    expect_identical(original, read(p, "", &info));
    EXPECT_EQ(info.format, "VTU appended raw");
    EXPECT_EQ(info.arrays, std::vector<std::string>{original.scalar_name + " (point, 1 component)"});
    EXPECT_TRUE(info.notes.empty());
  }
}

TEST_F(Vtu, WriterOutputIsParaViewShaped) {
  strata::Mesh m = read(write("in.vtu", kParaViewAscii));
  const fs::path p = file("out.vtu");
  strata::write_vtu(p, m);
  const std::string text = slurp(p);
  EXPECT_THAT(text, HasSubstr("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
                              "header_type=\"UInt64\">"));
  EXPECT_THAT(text, HasSubstr("<PointData Scalars=\"temperature\">"));
  EXPECT_THAT(text, HasSubstr("<AppendedData encoding=\"raw\">\n   _"));
  // Offsets in bytes after '_': the scalar block (8 + 5 * 4 bytes), then the points (8 + 5 * 12).
  EXPECT_THAT(text, HasSubstr("Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"28\""));
  EXPECT_THAT(text, HasSubstr("Name=\"connectivity\" format=\"appended\" offset=\"96\""));
  const std::size_t data = text.find('_', text.find("<AppendedData")) + 1;
  std::uint64_t count = 0;
  for (int i = 7; i >= 0; --i)
    count = (count << 8) | static_cast<unsigned char>(text[data + static_cast<std::size_t>(i)]);
  EXPECT_EQ(count, 20u);
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  EXPECT_EQ(text.substr(text.size() - tail.size()), tail);
}

TEST_F(Vtu, RoundTripsCellDataAndAwkwardNames) {
  strata::Mesh m = read(write("in.vtu", kParaViewAscii), "region");
  ASSERT_EQ(m.scalar_location, strata::ScalarLocation::cell);
  for (const std::string& name : {std::string("a<b & \"c\"\tend\u00e9"), std::string()}) {
    m.scalar_name = name;
    const fs::path p = file("cells.vtu");
    strata::write_vtu(p, m);
    strata::MeshFileInfo info;
    const strata::Mesh back = read(p, "", &info);
    m.scalar_name = name.empty() ? "scalar" : name;
    expect_identical(m, back);
    EXPECT_EQ(info.arrays, std::vector<std::string>{m.scalar_name + " (cell, 1 component)"});
  }
}

TEST_F(Vtu, WriterRejectsBadInput) {
  strata::Mesh m = read(write("in.vtu", kParaViewAscii));
  const fs::path p = file("bad.vtu");
  m.scalars.pop_back();
  try {
    strata::write_vtu(p, m);
    ADD_FAILURE() << "mismatched scalar count accepted";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("4 values"));
  }
  m.scalars.push_back(0.0f);
  m.scalar_name = "bad\xff";
  try {
    strata::write_vtu(p, m);
    ADD_FAILURE() << "invalid UTF-8 name accepted";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("UTF-8"));
  }
  m.scalar_name = "ok";
  const fs::path missing = file("no_such_dir") / "out.vtu";
  try {
    strata::write_vtu(missing, m);
    ADD_FAILURE() << "writing into a missing directory succeeded";
  } catch (const strata::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing.string()));
    EXPECT_THAT(e.what(), HasSubstr("cannot open"));
  }
}

TEST_F(Vtu, ReadsParaViewAscii) {
  strata::MeshFileInfo info;
  expect_two_tets(read(write("pv.vtu", kParaViewAscii), "", &info));
  EXPECT_EQ(info.format, "VTU ascii");
  EXPECT_EQ(info.arrays, kTwoTetArrays);
  EXPECT_TRUE(info.notes.empty());
}

TEST_F(Vtu, ReadsAscii) { EXPECT_EQ(check_two_tets(file("a.vtu"), {.encoding = Encoding::ascii}), "VTU ascii"); }

TEST_F(Vtu, ReadsInlineBase64WithUInt32Header) {
  const fs::path p = file("b.vtu");
  EXPECT_EQ(check_two_tets(p, {.encoding = Encoding::inline_base64}), "VTU inline base64");
  EXPECT_THAT(slurp(p), testing::Not(HasSubstr("header_type")));
  // 4-byte header encoded on its own: 6 characters and two '=' before the data.
  EXPECT_THAT(slurp(p), HasSubstr("KAAAAA==" + base64(pack(two_tets().point_data[0], false)).substr(0, 4)));
}

TEST_F(Vtu, ReadsInlineBase64Zlib) {
  EXPECT_EQ(check_two_tets(file("z.vtu"), {.encoding = Encoding::inline_base64_zlib}), "VTU inline base64 zlib");
}

TEST_F(Vtu, ReadsAppendedRaw) {
  EXPECT_EQ(check_two_tets(file("r.vtu"), {.encoding = Encoding::appended_raw, .uint64_header = true}),
            "VTU appended raw");
}

TEST_F(Vtu, ReadsAppendedRawZlib) {
  EXPECT_EQ(check_two_tets(file("rz.vtu"), {.encoding = Encoding::appended_raw_zlib, .uint64_header = true}),
            "VTU appended raw zlib");
}

TEST_F(Vtu, ReadsAppendedBase64) {
  EXPECT_EQ(check_two_tets(file("ab.vtu"), {.encoding = Encoding::appended_base64}), "VTU appended base64");
  EXPECT_EQ(check_two_tets(file("abz.vtu"), {.encoding = Encoding::appended_base64_zlib}), "VTU appended base64 zlib");
}

TEST_F(Vtu, EveryEncodingByteOrderHeaderAndBlockLayout) {
  for (int e = 0; e <= static_cast<int>(Encoding::appended_base64_zlib); ++e)
    for (bool big_endian : {false, true})
      for (bool uint64_header : {false, true})
        for (bool combined : {false, true})
          for (std::size_t block : {std::size_t{32768}, std::size_t{7}, std::size_t{8}}) {
            const auto encoding = static_cast<Encoding>(e);
            if (block != 32768 && !compressed(encoding)) continue;
            SCOPED_TRACE("encoding " + std::to_string(e) + (big_endian ? " big-endian" : " little-endian") +
                         (uint64_header ? " UInt64" : " UInt32") + (combined ? " combined" : " separate") + " block " +
                         std::to_string(block));
            const Style style{.encoding = encoding,
                              .big_endian = big_endian,
                              .uint64_header = uint64_header,
                              .block_size = block,
                              .combined_base64 = combined};
            check_two_tets(file("v.vtu"), style, "Float64", "Int32");
            check_two_tets(file("v.vtu"), style, "Float32", "UInt64");
          }
}

TEST_F(Vtu, SplitsVoxelsHexahedraWedgesAndPyramidsAndSkipsSurfaceCells) {
  // Corner coordinates in VTK order, the cells side by side along x.
  const std::vector<double> hexahedron = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  const std::vector<double> wedge = {2, 0, 0, 3, 0, 0, 2, 1, 0, 2, 0, 1, 3, 0, 1, 2, 1, 1};
  const std::vector<double> pyramid = {5, 0, 0, 6, 0, 0, 6, 1, 0, 5, 1, 0, 5.5, 0.5, 1};
  const std::vector<double> voxel = {8, 0, 0, 9, 0, 0, 8, 1, 0, 9, 1, 0, 8, 0, 1, 9, 0, 1, 8, 1, 1, 9, 1, 1};
  const double volume = 1.0 + 0.5 + 1.0 / 3.0 + 1.0;
  // The second labelling of the hexahedron admits no split on its own corners, so a centre point is
  // added and must carry a point scalar too.
  for (const std::vector<int>& labels :
       {std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}, std::vector<int>{0, 2, 1, 3, 5, 4, 6, 7}}) {
    SCOPED_TRACE("hexahedron " + ascii_values({"", "Int64", 1, {labels.begin(), labels.end()}}));
    Piece p;
    p.points = {"Points", "Float32", 3, std::vector<double>(24)};
    for (std::size_t k = 0; k < 8; ++k)
      for (std::size_t d = 0; d < 3; ++d)
        p.points.values[3 * static_cast<std::size_t>(labels[k]) + d] = hexahedron[3 * k + d];
    for (const auto* corners : {&wedge, &pyramid, &voxel})
      p.points.values.insert(p.points.values.end(), corners->begin(), corners->end());
    p.connectivity = {"connectivity", "Int64", 1, {labels.begin(), labels.end()}};
    for (int i = 8; i < 27; ++i) p.connectivity.values.push_back(i);
    p.connectivity.values.insert(p.connectivity.values.end(), {0, 1, 2});
    p.offsets = {"offsets", "Int64", 1, {8, 14, 19, 27, 30}};
    p.types = {"types", "UInt8", 1, {12, 13, 14, 11, 5}};
    std::vector<double> height;
    for (std::size_t i = 2; i < p.points.values.size(); i += 3) height.push_back(p.points.values[i]);
    p.point_data = {{"height", "Float32", 1, height}};
    p.cell_data = {{"cell_type", "Int32", 1, {12, 13, 14, 11, 5}}};
    const fs::path path = write("mixed.vtu", build({p}, {.encoding = Encoding::appended_raw_zlib}));

    strata::MeshFileInfo info;
    strata::Mesh points = read(path, "", &info);
    strata::validate_mesh(points, path.string());
    EXPECT_NEAR(total_volume(points), volume, 1e-6);
    ASSERT_EQ(points.scalars.size(), points.positions.size());
    for (std::size_t i = 27; i < points.positions.size(); ++i)
      EXPECT_FLOAT_EQ(points.scalars[i], points.positions[i].z);
    EXPECT_THAT(info.notes, testing::Contains("1 voxel, 1 hexahedron, 1 wedge and 1 pyramid split into " +
                                              std::to_string(points.tets.size()) + " tetrahedra"));
    EXPECT_THAT(info.notes, testing::Contains("1 triangle skipped (cells without volume)"));

    strata::Mesh cells = read(path, "cell_type");
    strata::validate_mesh(cells, path.string());
    ASSERT_EQ(cells.scalars.size(), cells.tets.size());
    const auto tets_of = [&](float type) { return std::count(cells.scalars.begin(), cells.scalars.end(), type); };
    EXPECT_EQ(tets_of(13), 3);
    EXPECT_EQ(tets_of(14), 2);
    EXPECT_EQ(tets_of(5), 0);
    EXPECT_GE(tets_of(12), 5);
    EXPECT_GE(tets_of(11), 5);
    EXPECT_NEAR(total_volume(cells), volume, 1e-6);
  }
}

TEST_F(Vtu, QuadraticTetrahedraKeepTheirCorners) {
  Piece p;
  p.points = {"Points", "Float32", 3, {0,   0,   0, 1, 0,   0, 0, 1, 0,   0,   0, 1,   0.5, 0,   0,
                                       0.5, 0.5, 0, 0, 0.5, 0, 0, 0, 0.5, 0.5, 0, 0.5, 0,   0.5, 0.5}};
  p.connectivity = {"connectivity", "Int64", 1, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}};
  p.offsets = {"offsets", "Int64", 1, {10}};
  p.types = {"types", "UInt8", 1, {24}};
  p.point_data = {{"t", "Float32", 1, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}}};
  strata::MeshFileInfo info;
  const strata::Mesh m = read(write("q.vtu", build({p}, {.encoding = Encoding::inline_base64})), "", &info);
  ASSERT_EQ(m.tets.size(), 1u);
  EXPECT_EQ(m.tets[0], glm::uvec4(0, 1, 2, 3));
  EXPECT_THAT(info.notes, testing::Contains("1 quadratic tetrahedron drawn by its 4 corners"));
}

TEST_F(Vtu, ConcatenatesPiecesRenumberingPoints) {
  Piece second;
  second.points = {"Points", "Float32", 3, {10, 0, 0, 11, 0, 0, 10, 1, 0, 10, 0, 1}};
  second.connectivity = {"connectivity", "Int64", 1, {0, 1, 2, 3}};
  second.offsets = {"offsets", "Int64", 1, {4}};
  second.types = {"types", "UInt8", 1, {10}};
  second.point_data = {{"temperature", "Float64", 1, {5, 6, 7, 8}}};
  second.cell_data = {{"region", "Int32", 1, {3}}};
  for (Encoding e : {Encoding::ascii, Encoding::appended_raw}) {
    const fs::path p = write("two.vtu", build({two_tets(), second}, {.encoding = e}));
    strata::MeshFileInfo info;
    const strata::Mesh m = read(p, "", &info);
    ASSERT_EQ(m.positions.size(), 9u);
    EXPECT_EQ(m.positions[5], glm::vec3(10, 0, 0));
    ASSERT_EQ(m.tets.size(), 3u);
    EXPECT_EQ(m.tets[1], glm::uvec4(1, 2, 3, 4));
    EXPECT_EQ(m.tets[2], glm::uvec4(5, 6, 7, 8));
    EXPECT_EQ(m.scalars, (std::vector<float>{0.5f, 1.25f, -3.0f, static_cast<float>(1e-3), 0.1f, 5, 6, 7, 8}));
    EXPECT_THAT(info.notes, testing::Contains("2 pieces concatenated"));
    EXPECT_EQ(read(p, "region").scalars, (std::vector<float>{1, 2, 3}));
  }
  second.point_data.clear();
  const std::string message = read_error(write("missing.vtu", build({two_tets(), second}, {})));
  EXPECT_THAT(message, HasSubstr("piece 2 has no point array 'temperature'"));
}

TEST_F(Vtu, SelectsPointOrCellDataByName) {
  const fs::path p = write("pv.vtu", kParaViewAscii);
  EXPECT_EQ(read(p).scalar_name, "temperature");
  const strata::Mesh region = read(p, "region");
  EXPECT_EQ(region.scalar_location, strata::ScalarLocation::cell);
  EXPECT_EQ(region.scalar_name, "region");
  EXPECT_EQ(region.scalars, (std::vector<float>{1, 2}));

  Piece only_cells = two_tets();
  only_cells.point_data.clear();
  const strata::Mesh cells = read(write("cells.vtu", build({only_cells}, {.encoding = Encoding::appended_base64})));
  EXPECT_EQ(cells.scalar_location, strata::ScalarLocation::cell);
  EXPECT_EQ(cells.scalar_name, "region");
}

TEST_F(Vtu, VectorsRenderedAsMagnitude) {
  strata::MeshFileInfo info;
  const strata::Mesh m = read(write("pv.vtu", kParaViewAscii), "velocity", &info);
  EXPECT_EQ(m.scalars, (std::vector<float>{5, 0, 3, 1, 10}));
  EXPECT_THAT(info.notes, testing::Contains("array 'velocity' has 3 components; rendered as its magnitude"));
}

TEST_F(Vtu, RejectsFilesThatAreNotXml) {
  for (const char* text :
       {"# vtk DataFile Version 3.0\nnot xml\n", "", "<VTKFile type=\"UnstructuredGrid\"><oops></VTKFile>"}) {
    const fs::path p = write("not.vtu", text);
    const std::string message = read_error(p);
    EXPECT_THAT(message, HasSubstr(p.string()));
    EXPECT_THAT(message, HasSubstr("malformed XML"));
  }
}

TEST_F(Vtu, RejectsTruncatedFiles) {
  const std::string ascii = kParaViewAscii;
  const fs::path p = write("cut.vtu", ascii.substr(0, ascii.size() / 2));
  std::string message = read_error(p);
  EXPECT_THAT(message, HasSubstr(p.string()));
  EXPECT_THAT(message, HasSubstr("malformed XML"));
  EXPECT_THAT(message, HasSubstr("truncated"));

  const std::string raw = build({two_tets()}, {.encoding = Encoding::appended_raw});
  const fs::path q = write("cut_raw.vtu", raw.substr(0, raw.size() - 40));
  message = read_error(q);
  EXPECT_THAT(message, HasSubstr(q.string()));
  EXPECT_THAT(message, HasSubstr("without </AppendedData> (truncated file)"));
}

TEST_F(Vtu, RejectsOtherDatasetTypes) {
  const fs::path p = write("poly.vtu",
                           "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\">\n"
                           "<PolyData><Piece NumberOfPoints=\"0\" NumberOfPolys=\"0\"/></PolyData></VTKFile>\n");
  const std::string message = read_error(p);
  EXPECT_THAT(message,
              HasSubstr(p.string() + ": line 2: VTKFile type 'PolyData' is not supported (only UnstructuredGrid)"));
  const fs::path q = write("root.vtu", "<?xml version=\"1.0\"?>\n<svg/>\n");
  EXPECT_THAT(read_error(q), HasSubstr("the root element is <svg>, not <VTKFile>"));
}

TEST_F(Vtu, RejectsTruncatedBase64) {
  Style style{.encoding = Encoding::inline_base64};
  style.tamper = [](const std::string& name, std::string&, std::string& payload) {
    if (name == "Points") payload.resize(payload.size() / 2);
  };
  const fs::path p = write("b64.vtu", build({two_tets()}, style));
  const std::string message = read_error(p);
  EXPECT_THAT(message, HasSubstr(p.string()));
  EXPECT_THAT(message, HasSubstr("DataArray 'Points'"));
  EXPECT_THAT(message, HasSubstr("truncated data"));

  const std::string text = build({two_tets()}, {.encoding = Encoding::inline_base64});
  const std::size_t at = text.find("<DataArray type=\"Float32\" Name=\"Points\"");
  const std::size_t content = text.find('>', at) + 1;
  const std::size_t end = text.find("</DataArray>", content);
  const fs::path q =
      write("b64_cut.vtu", text.substr(0, content) + text.substr(content, (end - content) / 2 + 1) + text.substr(end));
  EXPECT_THAT(read_error(q), HasSubstr("base64"));
}

TEST_F(Vtu, RejectsAppendedOffsetBeyondTheData) {
  const std::string text = build({two_tets()}, {.encoding = Encoding::appended_raw});
  const std::string from = "Name=\"connectivity\" format=\"appended\" offset=\"";
  const std::size_t at = text.find(from) + from.size();
  const fs::path p = write("offset.vtu", text.substr(0, at) + "100000" + text.substr(text.find('"', at)));
  const std::string message = read_error(p);
  EXPECT_THAT(message, HasSubstr(p.string()));
  EXPECT_THAT(message, HasSubstr("DataArray 'connectivity': appended offset 100000 is beyond the"));
}

TEST_F(Vtu, RefusesHugeDeclaredSizesFast) {
  const std::string ascii = kParaViewAscii;
  const std::string raw = build({two_tets()}, {.encoding = Encoding::appended_raw, .uint64_header = true});
  const std::string zlib = build({two_tets()}, {.encoding = Encoding::appended_raw_zlib, .uint64_header = true});
  Style giant_blocks{.encoding = Encoding::appended_raw_zlib, .uint64_header = true};
  giant_blocks.tamper = [](const std::string& name, std::string& header, std::string&) {
    if (name == "Points")
      header = header.substr(0, 8) + integer_bytes(48'000'000'000, 8, false) + integer_bytes(0, 8, false) +
               header.substr(24);
  };
  const std::string giant = build({two_tets()}, giant_blocks);
  const std::pair<std::string, std::string> cases[] = {
      {replaced(ascii, "NumberOfPoints=\"5\"", "NumberOfPoints=\"1000000000000\""), "more than 32-bit indices"},
      {replaced(ascii, "NumberOfPoints=\"5\"", "NumberOfPoints=\"4000000000\""), "cannot hold that many"},
      {replaced(raw, "NumberOfPoints=\"5\"", "NumberOfPoints=\"4000000000\""),
       "holds 60 bytes, but 4000000000 points x 3 components of Float32 need 48000000000"},
      {replaced(zlib, "NumberOfPoints=\"5\"", "NumberOfPoints=\"4000000000\""), "decompresses to 60 bytes"},
      {replaced(giant, "NumberOfPoints=\"5\"", "NumberOfPoints=\"4000000000\""), "more than zlib can expand"},
      {replaced(ascii, "NumberOfCells=\"2\"", "NumberOfCells=\"4000000000\""), "cannot hold that many"},
  };
  for (const auto& [text, problem] : cases) {
    SCOPED_TRACE(problem);
    const fs::path p = write("huge.vtu", text);
    std::string message;
    EXPECT_LT(seconds([&] { message = read_error(p); }), 1.0);
    EXPECT_THAT(message, HasSubstr(p.string()));
    EXPECT_THAT(message, HasSubstr(problem));
  }
}

TEST_F(Vtu, RejectsConnectivityOutOfRange) {
  const fs::path p = write("range.vtu", replaced(kParaViewAscii, "0 1 2 3 1 2 3 4", "0 1 2 3 1 2 3 9"));
  const std::string message = read_error(p);
  EXPECT_THAT(message, HasSubstr(p.string()));
  EXPECT_THAT(message, HasSubstr("DataArray 'connectivity': entry 7 refers to point 9, but the piece has 5 points"));
}

TEST_F(Vtu, RejectsUnknownCellTypes) {
  const fs::path p = write("type.vtu", replaced(kParaViewAscii, "          10 10\n", "          10 42\n"));
  const std::string message = read_error(p);
  EXPECT_THAT(message, HasSubstr(p.string()));
  EXPECT_THAT(message, HasSubstr("cell 1 has type 42 (VTK_POLYHEDRON)"));
  const fs::path q = write("count.vtu", replaced(kParaViewAscii, "          10 10\n", "          10 12\n"));
  EXPECT_THAT(read_error(q), HasSubstr("cell 1 has type 12 (VTK_HEXAHEDRON) with 4 points instead of 8"));
}

TEST_F(Vtu, MissingScalarListsAvailableArrays) {
  const fs::path p = write("pv.vtu", kParaViewAscii);
  const std::string message = read_error(p, "pressure");
  EXPECT_THAT(message, HasSubstr(p.string()));
  EXPECT_THAT(message,
              HasSubstr("no point or cell array named 'pressure' (available: temperature (point, 1 component), "
                        "velocity (point, 3 components), region (cell, 1 component))"));
}

TEST_F(Vtu, RejectsCorruptZlibStreams) {
  for (Encoding e : {Encoding::appended_raw_zlib, Encoding::inline_base64_zlib}) {
    Style style{.encoding = e};
    style.tamper = [](const std::string& name, std::string&, std::string& payload) {
      if (name == "temperature")
        for (std::size_t i = 2; i < payload.size(); ++i) payload[i] = static_cast<char>(payload[i] ^ 0x55);
    };
    const fs::path p = write("corrupt.vtu", build({two_tets()}, style));
    const std::string message = read_error(p);
    EXPECT_THAT(message, HasSubstr(p.string()));
    EXPECT_THAT(message, HasSubstr("DataArray 'temperature': zlib block 0 of 1"));
    EXPECT_THAT(message, HasSubstr("corrupt compressed data"));
  }
}
