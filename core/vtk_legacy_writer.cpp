#include <bit>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>

#include "error.hpp"
#include "mesh_reader.hpp"

namespace strata {

namespace {

// Buffers output and flushes it in large blocks, so that writing a big mesh in ASCII costs neither an
// iostream call per number nor a copy of the whole file in memory.
class Output {
 public:
  Output(const std::filesystem::path& path, VtkEncoding encoding)
      : path_(path.string()), binary_(encoding == VtkEncoding::binary) {
    errno = 0;
    out_.open(path, std::ios::binary | std::ios::trunc);
    if (!out_) {
      const int err = errno;
      throw Error(path_ + ": cannot open for writing" +
                  (err ? " (" + std::generic_category().message(err) + ")" : std::string()));
    }
    buf_.reserve(kFlushAt + 64);
  }

  bool binary() const { return binary_; }

  void text(std::string_view s) {
    buf_.append(s);
    maybe_flush();
  }

  void value(std::uint64_t v) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }

  // Shortest form that reads back to the same float, which is what makes ASCII round trips exact.
  void value(float v) {
    char tmp[32];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }

  void separator(char c) {
    buf_.push_back(c);
    maybe_flush();
  }

  void be32(std::uint32_t v) {
    const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                           static_cast<char>(v)};
    buf_.append(bytes, 4);
    maybe_flush();
  }

  void be64(std::uint64_t v) {
    be32(static_cast<std::uint32_t>(v >> 32));
    be32(static_cast<std::uint32_t>(v));
  }

  void be_float(float v) { be32(std::bit_cast<std::uint32_t>(v)); }

  void finish() {
    flush();
    out_.close();
    if (!out_) throw Error(path_ + ": error while writing the file");
  }

 private:
  static constexpr std::size_t kFlushAt = std::size_t{1} << 20;

  void maybe_flush() {
    if (buf_.size() >= kFlushAt) flush();
  }

  void flush() {
    out_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    if (!out_) throw Error(path_ + ": error while writing the file");
    buf_.clear();
  }

  std::string path_;
  bool binary_;
  std::ofstream out_;
  std::string buf_;
};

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
void write_floats(Output& out, std::size_t count, std::size_t per_line, Get&& get) {
  if (out.binary()) {
    for (std::size_t i = 0; i < count; ++i) out.be_float(get(i));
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

  Output out(path, encoding);
  const bool binary = encoding == VtkEncoding::binary;
  out.text(classic ? "# vtk DataFile Version 4.2\n" : "# vtk DataFile Version 5.1\n");
  out.text("strata mesh\n");
  out.text(binary ? "BINARY\n" : "ASCII\n");
  out.text("DATASET UNSTRUCTURED_GRID\n");

  out.text("POINTS ");
  out.value(static_cast<std::uint64_t>(np));
  out.text(" float\n");
  write_floats(out, 3 * np, 3, [&](std::size_t i) { return mesh.positions[i / 3][static_cast<int>(i % 3)]; });

  if (classic) {
    out.text("CELLS ");
    out.value(static_cast<std::uint64_t>(nc));
    out.separator(' ');
    out.value(static_cast<std::uint64_t>(5 * nc));
    out.separator('\n');
    for (const auto& t : mesh.tets) {
      if (binary) {
        out.be32(4);
        for (int k = 0; k < 4; ++k) out.be32(t[k]);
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
        out.be64(4 * i);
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
          out.be64(t[k]);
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
      out.be32(10);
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
    write_floats(out, mesh.scalars.size(), 1, [&](std::size_t i) { return mesh.scalars[i]; });
  }
  out.finish();
}

}  // namespace strata
