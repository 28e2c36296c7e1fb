#include <bit>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/mesh/buffered_output.hpp"
#include "core/mesh/mesh_reader.hpp"

namespace strata {

namespace {

// The reader splits keyword lines on whitespace, so names are written the way VTK writes them: spaces,
// '%', '"' and bytes outside printable ASCII as %XX.
std::string encode_name(std::string_view name) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (char ch : name) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 33 || c > 126 || c == '"' || c == '%') {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += ch;
    }
  }
  return out;
}

// Writes get(0) .. get(count - 1), `per_line` values to a line in ASCII.
template <class Get>
void write_floats(BufferedOutput& out, bool binary, std::size_t count, std::size_t per_line, Get&& get) {
  if (binary) {
    for (std::size_t i = 0; i < count; ++i) out.big_endian(std::bit_cast<std::uint32_t>(float(get(i))), 4);
    out.separator('\n');
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    out.value(get(i));
    out.separator((i + 1) % per_line == 0 || i + 1 == count ? '\n' : ' ');
  }
}

}  // namespace

void write_vtk_legacy(const std::filesystem::path& path, const Mesh& mesh, VtkEncoding encoding, VtkLayout layout) {
  const std::string where = path.string();
  const std::size_t np = mesh.positions.size(), nc = mesh.tets.size();
  const bool point_data = mesh.scalar_location == ScalarLocation::point;
  const std::size_t expected = point_data ? np : nc;
  if (!mesh.scalars.empty() && mesh.scalars.size() != expected)
    throw Error(where + ": scalar '" + mesh.scalar_name + "' has " + std::to_string(mesh.scalars.size()) +
                " values, but the mesh has " + std::to_string(expected) + (point_data ? " points" : " cells"));
  const bool classic = layout == VtkLayout::classic;
  // Classic CELLS lists are 32-bit signed in BINARY files; the offsets layout uses 64-bit entries.
  if (classic && encoding == VtkEncoding::binary) {
    constexpr std::uint64_t kMax = std::numeric_limits<std::int32_t>::max();
    if (5 * static_cast<std::uint64_t>(nc) > kMax)
      throw Error(where + ": " + std::to_string(nc) + " cells do not fit a classic BINARY CELLS list");
    for (const auto& t : mesh.tets)
      for (int k = 0; k < 4; ++k)
        if (t[k] > kMax)
          throw Error(where + ": point index " + std::to_string(t[k]) +
                      " does not fit a classic BINARY CELLS list (use the offsets layout)");
  }

  BufferedOutput out(path);
  const bool binary = encoding == VtkEncoding::binary;
  out.text(classic ? "# vtk DataFile Version 4.2\n" : "# vtk DataFile Version 5.1\n");
  out.text("strata mesh\n");
  out.text(binary ? "BINARY\n" : "ASCII\n");
  out.text("DATASET UNSTRUCTURED_GRID\n");

  out.text("POINTS ");
  out.value(static_cast<std::uint64_t>(np));
  out.text(" float\n");
  write_floats(out, binary, 3 * np, 3, [&](std::size_t i) { return mesh.positions[i / 3][static_cast<int>(i % 3)]; });

  if (classic) {
    out.text("CELLS ");
    out.value(static_cast<std::uint64_t>(nc));
    out.separator(' ');
    out.value(static_cast<std::uint64_t>(5 * nc));
    out.separator('\n');
    for (const auto& t : mesh.tets) {
      if (binary) {
        out.big_endian(4, 4);
        for (int k = 0; k < 4; ++k) out.big_endian(t[k], 4);
      } else {
        out.separator('4');
        for (int k = 0; k < 4; ++k) {
          out.separator(' ');
          out.value(static_cast<std::uint64_t>(t[k]));
        }
        out.separator('\n');
      }
    }
    if (binary) out.separator('\n');
  } else {
    out.text("CELLS ");
    out.value(static_cast<std::uint64_t>(nc + 1));
    out.separator(' ');
    out.value(static_cast<std::uint64_t>(4 * nc));
    out.text("\nOFFSETS vtktypeint64\n");
    for (std::size_t i = 0; i <= nc; ++i) {
      if (binary) {
        out.big_endian(4 * i, 8);
      } else {
        out.value(static_cast<std::uint64_t>(4 * i));
        out.separator('\n');
      }
    }
    if (binary) out.separator('\n');
    out.text("CONNECTIVITY vtktypeint64\n");
    for (const auto& t : mesh.tets) {
      for (int k = 0; k < 4; ++k) {
        if (binary) {
          out.big_endian(t[k], 8);
        } else {
          out.value(static_cast<std::uint64_t>(t[k]));
          out.separator(k == 3 ? '\n' : ' ');
        }
      }
    }
    if (binary) out.separator('\n');
  }

  out.text("CELL_TYPES ");
  out.value(static_cast<std::uint64_t>(nc));
  out.separator('\n');
  for (std::size_t i = 0; i < nc; ++i) {
    if (binary)
      out.big_endian(10, 4);
    else
      out.text("10\n");
  }
  if (binary) out.separator('\n');

  if (!mesh.scalars.empty()) {
    out.text(point_data ? "POINT_DATA " : "CELL_DATA ");
    out.value(static_cast<std::uint64_t>(expected));
    out.text("\nSCALARS ");
    out.text(encode_name(mesh.scalar_name.empty() ? std::string_view("scalar") : mesh.scalar_name));
    out.text(" float 1\nLOOKUP_TABLE default\n");
    write_floats(out, binary, mesh.scalars.size(), 1, [&](std::size_t i) { return mesh.scalars[i]; });
  }
  out.finish();
}

}  // namespace strata
