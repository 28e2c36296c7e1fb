#include <bit>
#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/mesh/buffered_output.hpp"
#include "core/mesh/mesh_reader.hpp"

namespace strata {

namespace {

// Attribute values are normalised by XML parsers (tabs and newlines become spaces) unless written as
// character references; other control bytes and malformed UTF-8 cannot appear in XML 1.0 at all.
std::string xml_attribute(std::string_view s, const std::string& where) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    switch (c) {
      case '&':
        out += "&amp;";
        continue;
      case '<':
        out += "&lt;";
        continue;
      case '>':
        out += "&gt;";
        continue;
      case '"':
        out += "&quot;";
        continue;
      case '\t':
        out += "&#9;";
        continue;
      case '\n':
        out += "&#10;";
        continue;
      case '\r':
        out += "&#13;";
        continue;
      default:
        break;
    }
    if (c < 0x20 || c == 0x7f)
      throw Error(where + ": the scalar name holds control byte " + std::to_string(c) + ", which XML cannot carry");
    const std::size_t length = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    bool valid = length != 0 && i + length <= s.size();
    for (std::size_t k = 1; valid && k < length; ++k) valid = (static_cast<unsigned char>(s[i + k]) >> 6) == 2;
    if (!valid) throw Error(where + ": the scalar name is not valid UTF-8, which XML requires");
    out.append(s.substr(i, length));
    i += length - 1;
  }
  return out;
}

}  // namespace

void write_vtu(const std::filesystem::path& path, const Mesh& mesh) {
  const std::string where = path.string();
  const std::uint64_t np = mesh.positions.size(), nc = mesh.tets.size();
  const bool point_data = mesh.scalar_location == ScalarLocation::point;
  const std::uint64_t expected = point_data ? np : nc;
  if (!mesh.scalars.empty() && mesh.scalars.size() != expected)
    throw Error(where + ": scalar '" + mesh.scalar_name + "' has " + std::to_string(mesh.scalars.size()) +
                " values, but the mesh has " + std::to_string(expected) + (point_data ? " points" : " cells"));
  const bool has_scalar = !mesh.scalars.empty();
  const std::string name =
      xml_attribute(mesh.scalar_name.empty() ? std::string_view("scalar") : mesh.scalar_name, where);

  // Each appended block is its UInt64 byte count followed by the bytes; offsets count from after '_'.
  std::uint64_t next = 0;
  const auto block = [&](std::uint64_t bytes) {
    const std::uint64_t at = next;
    next += 8 + bytes;
    return std::to_string(at);
  };
  const std::string scalar_at = has_scalar ? block(4 * expected) : std::string();
  const std::string points_at = block(12 * np);
  const std::string connectivity_at = block(32 * nc);
  const std::string offsets_at = block(8 * nc);
  const std::string types_at = block(nc);

  std::string xml =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n"
      "    <Piece NumberOfPoints=\"" +
      std::to_string(np) + "\" NumberOfCells=\"" + std::to_string(nc) + "\">\n";
  const std::string scalar_array =
      "        <DataArray type=\"Float32\" Name=\"" + name + "\" format=\"appended\" offset=\"" + scalar_at + "\"/>\n";
  if (has_scalar && point_data)
    xml += "      <PointData Scalars=\"" + name + "\">\n" + scalar_array + "      </PointData>\n";
  if (has_scalar && !point_data)
    xml += "      <CellData Scalars=\"" + name + "\">\n" + scalar_array + "      </CellData>\n";
  xml +=
      "      <Points>\n"
      "        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"" +
      points_at +
      "\"/>\n"
      "      </Points>\n"
      "      <Cells>\n"
      "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"" +
      connectivity_at +
      "\"/>\n"
      "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"" +
      offsets_at +
      "\"/>\n"
      "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"" +
      types_at +
      "\"/>\n"
      "      </Cells>\n"
      "    </Piece>\n"
      "  </UnstructuredGrid>\n"
      "  <AppendedData encoding=\"raw\">\n"
      "   _";

  BufferedOutput out(path);
  out.text(xml);
  if (has_scalar) {
    out.little_endian(4 * expected, 8);
    for (float v : mesh.scalars) out.little_endian(std::bit_cast<std::uint32_t>(v), 4);
  }
  out.little_endian(12 * np, 8);
  for (const auto& p : mesh.positions)
    for (int k = 0; k < 3; ++k) out.little_endian(std::bit_cast<std::uint32_t>(float(p[k])), 4);
  out.little_endian(32 * nc, 8);
  for (const auto& t : mesh.tets)
    for (int k = 0; k < 4; ++k) out.little_endian(t[k], 8);
  out.little_endian(8 * nc, 8);
  for (std::uint64_t i = 1; i <= nc; ++i) out.little_endian(4 * i, 8);
  out.little_endian(nc, 8);
  for (std::uint64_t i = 0; i < nc; ++i) out.little_endian(10, 1);
  out.text("\n  </AppendedData>\n</VTKFile>\n");
  out.finish();
}

}  // namespace strata
