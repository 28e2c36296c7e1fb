#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/mesh/binary_values.hpp"
#include "core/mesh/cell_split.hpp"
#include "core/mesh/cell_table.hpp"
#include "core/mesh/mapped_file.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/mesh/reader_text.hpp"
#include "core/mesh/scalar_choice.hpp"
#include "core/mesh/vtk_cell_types.hpp"

namespace strata {

namespace {

using namespace reader_text;

using Kind = ValueKind;

struct DataType {
  std::string_view name;
  Kind kind;
  std::size_t size;  // bytes per value in BINARY files; 0 where values are not fixed-size
};

constexpr DataType kDataTypes[] = {
    {"bit", Kind::bit, 0},
    {"char", Kind::signed_int, 1},
    {"signed_char", Kind::signed_int, 1},
    {"unsigned_char", Kind::unsigned_int, 1},
    {"short", Kind::signed_int, 2},
    {"unsigned_short", Kind::unsigned_int, 2},
    {"int", Kind::signed_int, 4},
    {"unsigned_int", Kind::unsigned_int, 4},
    // VTK writes sizeof(long) bytes; 8 is what the LP64 systems that write nearly all such files use.
    {"long", Kind::signed_int, 8},
    {"unsigned_long", Kind::unsigned_int, 8},
    // The legacy writer narrows vtkIdType to int whatever VTK_USE_64BIT_IDS says.
    {"vtkidtype", Kind::signed_int, 4},
    {"vtktypeint8", Kind::signed_int, 1},
    {"vtktypeuint8", Kind::unsigned_int, 1},
    {"vtktypeint16", Kind::signed_int, 2},
    {"vtktypeuint16", Kind::unsigned_int, 2},
    {"vtktypeint32", Kind::signed_int, 4},
    {"vtktypeuint32", Kind::unsigned_int, 4},
    {"vtktypeint64", Kind::signed_int, 8},
    {"vtktypeuint64", Kind::unsigned_int, 8},
    {"float", Kind::real, 4},
    {"double", Kind::real, 8},
    {"vtktypefloat32", Kind::real, 4},
    {"vtktypefloat64", Kind::real, 8},
    {"string", Kind::text, 0},
    {"utf8_string", Kind::text, 0},
};

constexpr DataType kInt32{"int", Kind::signed_int, 4};
constexpr DataType kUnsignedChar{"unsigned_char", Kind::unsigned_int, 1};
constexpr DataType kFloat{"float", Kind::real, 4};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto ca = static_cast<unsigned char>(a[i]), cb = static_cast<unsigned char>(b[i]);
    if (std::tolower(ca) != std::tolower(cb)) return false;
  }
  return true;
}

// VTK writes names with spaces, '%', '"' and non-ASCII bytes as %XX.
std::string decode_name(std::string_view s) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hex(s[i + 1]) >= 0 && hex(s[i + 2]) >= 0) {
      out += static_cast<char>(hex(s[i + 1]) * 16 + hex(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

struct Line {
  std::size_t pos = 0;
  std::vector<std::string_view> tokens;
};

struct ArrayDesc {
  std::string name;
  ScalarLocation location = ScalarLocation::point;
  std::uint64_t components = 0;
};

std::string describe(const ArrayDesc& a) {
  return a.name + " (" + (a.location == ScalarLocation::point ? "point" : "cell") + ", " +
         plural(a.components, "component") + ")";
}

// The array picked so far, the only one whose values are decoded and kept.
struct Chosen {
  ArrayDesc desc;
  std::vector<float> values;
};

enum class Section { geometry, point, cell };

class Parser : Cursor {
 public:
  Parser(std::string path, const MappedFile& file, const MeshReadOptions& options)
      : Cursor(std::move(path), file.bytes(), 0), file_(file), options_(options), choice_(options) {}

  Mesh parse(MeshFileInfo* info);

 private:

  std::string_view read_line() {
    const std::size_t start = pos_;
    const std::size_t nl = buf_.find('\n', pos_);
    const std::size_t end = nl == std::string::npos ? buf_.size() : nl;
    pos_ = nl == std::string::npos ? buf_.size() : nl + 1;
    std::string_view line(buf_.data() + start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }

  static std::vector<std::string_view> split(std::string_view line) {
    std::vector<std::string_view> tokens;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      const std::size_t start = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i > start) tokens.push_back(line.substr(start, i - start));
    }
    return tokens;
  }

  // The next keyword line, past blank lines and METADATA blocks; nothing at the end of the file.
  std::optional<Line> next_line() {
    for (;;) {
      skip_space();
      if (at_end()) return std::nullopt;
      Line line;
      line.pos = pos_;
      line.tokens = split(read_line());
      if (iequals(line.tokens[0], "METADATA")) {
        skip_metadata();
        continue;
      }
      return line;
    }
  }

  Line require_line(std::string_view expected) {
    std::optional<Line> line = next_line();
    if (!line) fail(pos_, "unexpected end of file, expected " + std::string(expected) + " (truncated file)");
    return *line;
  }

  // VTK ends a METADATA block with a blank line; component names are skipped by count first because an
  // unnamed component is written as an empty line.
  void skip_metadata() {
    std::string_view line = at_end() ? std::string_view{} : read_line();
    if (iequals(trim(line), "COMPONENT_NAMES")) {
      for (std::uint64_t i = 0; i < last_components_ && !at_end(); ++i) read_line();
      line = at_end() ? std::string_view{} : read_line();
    }
    while (!trim(line).empty() && !at_end()) line = read_line();
  }

  // The next line, consumed, when its first word is `keyword`; otherwise nothing is consumed, which lets
  // BINARY data that follows a keyword line directly be told from an optional keyword line.
  std::optional<Line> take_if(std::string_view keyword) {
    std::size_t p = pos_;
    while (p < buf_.size() && is_space(buf_[p])) ++p;
    if (buf_.size() - p < keyword.size() || !iequals(std::string_view(buf_).substr(p, keyword.size()), keyword))
      return std::nullopt;
    if (p + keyword.size() < buf_.size() && !is_space(buf_[p + keyword.size()])) return std::nullopt;
    pos_ = p;
    Line line;
    line.pos = p;
    line.tokens = split(read_line());
    return line;
  }

  void expect_tokens(const Line& line, std::size_t min, std::size_t max, std::string_view usage) const {
    if (line.tokens.size() < min || line.tokens.size() > max)
      fail(line.pos, "malformed " + std::string(line.tokens[0]) + " line, expected '" + std::string(usage) + "'");
  }

  std::uint64_t parse_count(const Line& line, std::size_t index, std::string_view what) const {
    const std::string_view tok = line.tokens[index];
    if (!tok.empty() && tok.front() == '-')
      fail(line.pos, std::string(line.tokens[0]) + ": negative " + std::string(what) + " " + quote(tok));
    std::uint64_t n = 0;
    const std::string_view digits = without_plus(tok);
    const char* end = digits.data() + digits.size();
    auto [ptr, ec] = std::from_chars(digits.data(), end, n);
    if (ec == std::errc::result_out_of_range)
      fail(line.pos, std::string(line.tokens[0]) + ": " + std::string(what) + " " + quote(tok) + " is too large");
    if (ec != std::errc() || ptr != end)
      fail(line.pos, std::string(line.tokens[0]) + ": expected a " + std::string(what) + ", found " + quote(tok));
    return n;
  }

  const DataType& data_type(const Line& line, std::size_t index) const {
    for (const DataType& t : kDataTypes)
      if (iequals(t.name, line.tokens[index])) return t;
    fail(line.pos, std::string(line.tokens[0]) + ": unknown data type " + quote(line.tokens[index]));
  }

  const DataType& integer_type(const Line& line, std::size_t index) const {
    const DataType& t = data_type(line, index);
    if (t.kind != Kind::signed_int && t.kind != Kind::unsigned_int)
      fail(line.pos,
           std::string(line.tokens[0]) + ": data type " + quote(line.tokens[index]) + " is not an integer type");
    return t;
  }

  std::uint64_t product(std::uint64_t a, std::uint64_t b, std::size_t at, std::string_view label) const {
    std::uint64_t r = 0;
    if (__builtin_mul_overflow(a, b, &r))
      fail(at, std::string(label) + ": " + std::to_string(a) + " x " + std::to_string(b) + " values is too large");
    return r;
  }

  // Refuses a claim the file cannot back before anything is allocated for it: BINARY values have a
  // known size, ASCII ones take at least a digit and a separator each.
  void require_values(const DataType& t, std::uint64_t count, std::string_view label, std::size_t claim_pos) const {
    const std::size_t left = remaining();
    if (binary_) {
      const bool fits = t.kind == Kind::bit ? count / 8 + (count % 8 != 0) <= left : count <= left / t.size;
      if (!fits)
        fail(pos_, std::string(label) + " declares " + std::to_string(count) + " values of " +
                       (t.kind == Kind::bit ? std::string("1 bit") : plural(t.size, "byte")) + ", but only " +
                       plural(left, "byte") + " remain (truncated file)");
    } else if (count > (static_cast<std::uint64_t>(left) + 1) / 2) {
      fail(claim_pos, std::string(label) + " declares " + std::to_string(count) + " values, but only " +
                          plural(left, "byte") + " remain (truncated file)");
    }
  }

  std::string_view next_token(std::string_view label, std::uint64_t i, std::uint64_t count, std::size_t& at) {
    skip_space();
    if (at_end())
      fail(pos_, "unexpected end of file: " + std::string(label) + " has only " + std::to_string(i) + " of " +
                     std::to_string(count) + " values (truncated file)");
    at = pos_;
    while (pos_ < buf_.size() && !is_space(buf_[pos_])) ++pos_;
    return std::string_view(buf_.data() + at, pos_ - at);
  }

  // Calls sink(i, value) for each of `count` values; the caller has checked the count with require_values.
  template <class Sink>
  void read_reals(const DataType& t, std::uint64_t count, std::string_view label, Sink&& sink) {
    if (!binary_) {
      const bool single = t.kind == Kind::real && t.size == 4;
      for (std::uint64_t i = 0; i < count; ++i) {
        std::size_t at = 0;
        const std::string_view tok = next_token(label, i, count, at);
        double v = 0.0;
        if (!(single ? parse_real<float>(tok, v) : parse_real<double>(tok, v)))
          fail(at, std::string(label) + " value " + std::to_string(i) + ": " + quote(tok) + " is not a number");
        sink(i, v);
      }
      return;
    }
    const char* p = buf_.data() + pos_;
    if (t.kind == Kind::bit) {
      for (std::uint64_t i = 0; i < count; ++i)
        sink(i, static_cast<double>((static_cast<unsigned char>(p[i / 8]) >> (7 - i % 8)) & 1u));
      pos_ += count / 8 + (count % 8 != 0);
      return;
    }
    switch (t.size) {
      case 1: binary_reals<1>(p, count, t, sink); break;
      case 2: binary_reals<2>(p, count, t, sink); break;
      case 4: binary_reals<4>(p, count, t, sink); break;
      default: binary_reals<8>(p, count, t, sink); break;
    }
    pos_ += count * t.size;
    file_.release_before(pos_);
  }

  // Fixed-size decoding, so that the byte swaps compile to single instructions.
  template <std::size_t N, class Sink>
  void binary_reals(const char* p, std::uint64_t count, const DataType& t, Sink& sink) {
    for (std::uint64_t i = 0; i < count; ++i) {
      sink(i, decode_number(load_bytes<N, true>(p + i * N), t.kind, t.size));
      if ((i & kReleaseEvery) == kReleaseEvery) file_.release_before(static_cast<std::size_t>(p - buf_.data()) + i * N);
    }
  }
  template <std::size_t N, class Sink>
  void binary_ints(std::uint64_t count, const DataType& t, std::string_view label, Sink& sink) {
    const std::size_t start = pos_;
    const bool is_signed = t.kind == Kind::signed_int;
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::size_t at = start + i * N;
      const std::uint64_t bits = load_bytes<N, true>(buf_.data() + at);
      if (N == 8 && !is_signed && bits > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        fail(at, std::string(label) + " value " + std::to_string(i) + " is out of range");
      sink(i, is_signed ? sign_extend(bits, N) : static_cast<std::int64_t>(bits), at);
      if ((i & kReleaseEvery) == kReleaseEvery) file_.release_before(at);
    }
  }
  // Values between handing parsed pages back (about 4 MB of 4-byte values).
  static constexpr std::uint64_t kReleaseEvery = (1u << 20) - 1;

  // Calls sink(i, value, position) for integer data, so that checks can name the offending value.
  template <class Sink>
  void read_ints(const DataType& t, std::uint64_t count, std::string_view label, Sink&& sink) {
    if (!binary_) {
      for (std::uint64_t i = 0; i < count; ++i) {
        std::size_t at = 0;
        const std::string_view tok = next_token(label, i, count, at);
        std::int64_t v = 0;
        if (!parse_integer(tok, v))
          fail(at, std::string(label) + " value " + std::to_string(i) + ": " + quote(tok) + " is not an integer");
        sink(i, v, at);
      }
      return;
    }
    switch (t.size) {
      case 1: binary_ints<1>(count, t, label, sink); break;
      case 2: binary_ints<2>(count, t, label, sink); break;
      case 4: binary_ints<4>(count, t, label, sink); break;
      default: binary_ints<8>(count, t, label, sink); break;
    }
    pos_ += count * t.size;
    file_.release_before(pos_);
  }

  void skip_values(const DataType& t, std::uint64_t count, std::string_view label) {
    if (binary_) {
      pos_ += t.kind == Kind::bit ? count / 8 + (count % 8 != 0) : count * t.size;
      return;
    }
    for (std::uint64_t i = 0; i < count; ++i) {
      std::size_t at = 0;
      next_token(label, i, count, at);
    }
  }

  // String arrays cannot be rendered but must be stepped over: one line per value in ASCII, a
  // length-prefixed run of bytes in BINARY (the top two bits of the first byte give the prefix size).
  void skip_strings(std::uint64_t count, std::string_view label, std::size_t claim_pos) {
    if (count > remaining())
      fail(claim_pos, std::string(label) + " declares " + std::to_string(count) + " strings, but only " +
                          plural(remaining(), "byte") + " remain (truncated file)");
    for (std::uint64_t i = 0; i < count; ++i) {
      const auto truncated = [&] {
        fail(pos_, "unexpected end of file: " + std::string(label) + " has only " + std::to_string(i) + " of " +
                       std::to_string(count) + " strings (truncated file)");
      };
      if (at_end()) truncated();
      if (!binary_) {
        read_line();
        continue;
      }
      const unsigned tag = static_cast<unsigned char>(buf_[pos_]) >> 6;
      const std::size_t prefix = tag == 3 ? 1 : tag == 2 ? 2 : tag == 1 ? 4 : 8;
      if (remaining() < prefix) truncated();
      const std::uint64_t length = load_bytes(buf_.data() + pos_, prefix, true) & (~std::uint64_t{0} >> 2 >> (64 - 8 * prefix));
      pos_ += prefix;
      if (length > remaining()) truncated();
      pos_ += length;
    }
  }

  std::uint64_t section_size() const { return section_ == Section::point ? point_count_ : cell_count_; }
  ScalarLocation section_location() const {
    return section_ == Section::point ? ScalarLocation::point : ScalarLocation::cell;
  }

  // A point or cell array the renderer may pick: decoded (to its magnitude if it has several components)
  // only when it beats the one chosen so far.
  void data_array(std::string name, const DataType& t, std::uint64_t components, std::string_view label,
                  std::size_t claim_pos) {
    const std::uint64_t tuples = section_size();
    const std::uint64_t count = product(tuples, components, claim_pos, label);
    last_components_ = components;
    if (t.kind == Kind::text) {
      skip_strings(count, label, claim_pos);
      notes_.push_back("string array '" + name + "' ignored");
      return;
    }
    require_values(t, count, label, claim_pos);
    ArrayDesc desc{std::move(name), section_location(), components};
    arrays_.push_back(desc);
    if (!choice_.offer(desc.name, desc.location)) {
      skip_values(t, count, label);
      return;
    }
    std::vector<float> values(tuples);
    if (components == 1) {
      read_reals(t, count, label, [&](std::uint64_t i, double v) { values[i] = to_float(v); });
    } else {
      std::vector<double> sum(tuples, 0.0);
      read_reals(t, count, label, [&](std::uint64_t i, double v) { sum[i / components] += v * v; });
      for (std::uint64_t i = 0; i < tuples; ++i) values[i] = to_float(std::sqrt(sum[i]));
    }
    chosen_ = Chosen{std::move(desc), std::move(values)};
  }

  // An attribute the renderer never uses (normals, tensors, ids...), stepped over in either encoding.
  void ignored_array(const Line& line, const DataType& t, std::uint64_t count, std::string_view label) {
    if (t.kind == Kind::text) {
      skip_strings(count, label, line.pos);
      return;
    }
    require_values(t, count, label, line.pos);
    skip_values(t, count, label);
  }

  void parse_header();
  void parse_points(const Line& line);
  void parse_cells(const Line& line);
  void parse_cell_types(const Line& line);
  void parse_field(const Line& line);
  bool parse_attribute(const Line& line);
  void require_section(const Line& line) const {
    if (section_ == Section::geometry) fail(line.pos, std::string(line.tokens[0]) + " outside POINT_DATA or CELL_DATA");
  }

  const MappedFile& file_;
  const MeshReadOptions& options_;
  std::string version_;

  std::uint64_t last_components_ = 1;
  bool have_points_ = false, have_cells_ = false, have_types_ = false;
  bool have_point_data_ = false, have_cell_data_ = false;
  Section section_ = Section::geometry;
  std::vector<glm::vec3> positions_;
  std::uint64_t cell_count_ = 0;
  CellTable cells_;
  std::uint64_t point_count_ = 0;  // as the file has them, before any cell centres were added
  std::vector<glm::uvec4> tets_;
  bool any_split_ = false;
  std::vector<std::uint32_t> tet_cell_;  // the file's cell of each tetrahedron, once any cell was split
  std::vector<std::array<std::uint32_t, 8>> centre_corners_;  // the hexahedron of each added centre vertex
  std::array<std::uint64_t, std::size(vtk::kVolumeCells)> cells_of_type_{};

  std::vector<ArrayDesc> arrays_;
  std::vector<std::string> notes_;
  ScalarChoice choice_;
  Chosen chosen_;
};

void Parser::parse_header() {
  constexpr std::string_view kMagic = "# vtk DataFile Version";
  const std::string_view first = read_line();
  if (first.size() < kMagic.size() || !iequals(first.substr(0, kMagic.size()), kMagic))
    fail(0, "not a VTK legacy file: the first line must start with '# vtk DataFile Version'");
  version_ = std::string(trim(first.substr(kMagic.size())));
  if (version_.empty()) fail(0, "the header names no version");
  if (at_end()) fail(pos_, "unexpected end of file after the first line (truncated file)");
  read_line();
  if (at_end()) fail(pos_, "unexpected end of file, expected ASCII or BINARY (truncated file)");
  const std::size_t encoding_pos = pos_;
  const std::string_view encoding = trim(read_line());
  if (iequals(encoding, "BINARY"))
    binary_ = true;
  else if (!iequals(encoding, "ASCII"))
    fail(encoding_pos, "expected ASCII or BINARY, found " + quote(encoding));
  header_end_ = pos_;
}

void Parser::parse_points(const Line& line) {
  expect_tokens(line, 3, 3, "POINTS n type");
  if (have_points_) fail(line.pos, "a second POINTS section");
  const std::uint64_t n = parse_count(line, 1, "point count");
  const DataType& t = data_type(line, 2);
  if (t.kind == Kind::text || t.kind == Kind::bit)
    fail(line.pos, "POINTS: data type " + quote(line.tokens[2]) + " cannot hold coordinates");
  const std::uint64_t count = product(n, 3, line.pos, "POINTS");
  require_values(t, count, "POINTS", line.pos);
  if (n > std::numeric_limits<std::uint32_t>::max())
    fail(line.pos, "POINTS: " + std::to_string(n) + " points is more than 32-bit indices can address");
  positions_.resize(n);
  point_count_ = n;
  read_reals(t, count, "POINTS", [&](std::uint64_t i, double v) { positions_[i / 3][i % 3] = to_float(v); });
  have_points_ = true;
  last_components_ = 3;
}

void Parser::parse_cells(const Line& line) {
  expect_tokens(line, 3, 3, "CELLS n size");
  if (have_cells_) fail(line.pos, "a second CELLS section");
  const std::uint64_t first = parse_count(line, 1, "cell count");
  const std::uint64_t second = parse_count(line, 2, "size");
  const auto check_index = [&](std::string_view label, std::uint64_t i, std::int64_t v, std::size_t at) {
    if (v < 0 || static_cast<std::uint64_t>(v) > std::numeric_limits<std::uint32_t>::max())
      fail(at, std::string(label) + " value " + std::to_string(i) + ": " + std::to_string(v) +
                   " is not a valid point index");
  };

  if (std::optional<Line> offsets_line = take_if("OFFSETS")) {
    // VTK 5.1 layout: CELLS n_offsets n_connectivity, then the two arrays.
    expect_tokens(*offsets_line, 2, 2, "OFFSETS type");
    const DataType& ot = integer_type(*offsets_line, 1);
    const std::uint64_t n_offsets = first, n_connectivity = second;
    if (n_offsets == 0 && n_connectivity != 0)
      fail(line.pos, "CELLS declares no offsets but " + std::to_string(n_connectivity) + " connectivity entries");
    require_values(ot, n_offsets, "OFFSETS", offsets_line->pos);
    cell_count_ = n_offsets == 0 ? 0 : n_offsets - 1;
    cells_ = CellTable(cell_count_);
    std::size_t last_at = offsets_line->pos;
    std::uint64_t previous = 0;
    read_ints(ot, n_offsets, "OFFSETS", [&](std::uint64_t i, std::int64_t v, std::size_t at) {
      const auto what = [&] { return "OFFSETS value " + std::to_string(i) + " (" + std::to_string(v) + ")"; };
      if (i == 0 && v != 0) fail(at, what() + ": the first offset must be 0");
      if (v < 0 || static_cast<std::uint64_t>(v) > n_connectivity)
        fail(at, what() + " is out of range: CONNECTIVITY has " + std::to_string(n_connectivity) + " entries");
      if (static_cast<std::uint64_t>(v) < previous)
        fail(at, what() + " is less than the previous offset " + std::to_string(previous));
      previous = static_cast<std::uint64_t>(v);
      cells_.offset(i, previous);
      last_at = at;
    });
    if (n_offsets > 0 && previous != n_connectivity)
      fail(last_at, "the last offset (" + std::to_string(previous) + ") must equal the " +
                        std::to_string(n_connectivity) + " CONNECTIVITY entries declared by CELLS");
    last_components_ = 1;
    const Line conn_line = require_line("CONNECTIVITY");
    if (!iequals(conn_line.tokens[0], "CONNECTIVITY"))
      fail(conn_line.pos, "expected CONNECTIVITY after OFFSETS, found " + quote(conn_line.tokens[0]));
    expect_tokens(conn_line, 2, 2, "CONNECTIVITY type");
    const DataType& ct = integer_type(conn_line, 1);
    require_values(ct, n_connectivity, "CONNECTIVITY", conn_line.pos);
    cells_.allocate(n_connectivity);
    std::uint32_t* conn = cells_.connectivity();
    read_ints(ct, n_connectivity, "CONNECTIVITY", [&](std::uint64_t i, std::int64_t v, std::size_t at) {
      check_index("CONNECTIVITY", i, v, at);
      conn[i] = static_cast<std::uint32_t>(v);
    });
    if (n_offsets == 0) cells_.offset(0, 0);
  } else {
    // Classic layout: CELLS n size, each cell its point count followed by its indices, always 32-bit.
    const std::uint64_t n = first, size = second;
    if (n > size)
      fail(line.pos, "CELLS declares " + std::to_string(n) + " cells in only " + std::to_string(size) + " entries");
    require_values(kInt32, size, "CELLS", line.pos);
    cells_ = CellTable(n);
    cells_.allocate(size - n);
    std::uint32_t* conn = cells_.connectivity();
    std::uint64_t cell = 0, left_in_cell = 0, used = 0;
    read_ints(kInt32, size, "CELLS", [&](std::uint64_t i, std::int64_t v, std::size_t at) {
      if (left_in_cell == 0) {
        if (cell == n)
          fail(at, "CELLS has entries left after its " + plural(n, "cell") + " (the size " + std::to_string(size) +
                       " does not match the cells)");
        if (v < 0 || static_cast<std::uint64_t>(v) > size - i - 1)
          fail(at, "cell " + std::to_string(cell) + " declares " + std::to_string(v) +
                       " points, more than the CELLS entries left");
        cells_.offset(cell, used);
        left_in_cell = static_cast<std::uint64_t>(v);
        ++cell;
        return;
      }
      check_index("CELLS", i, v, at);
      if (used == cells_.capacity())
        fail(line.pos, "CELLS declares " + plural(n, "cell") + " in " + std::to_string(size) + " entries, but the " +
                           "entries hold " + std::to_string(cell) + " (the last incomplete)");
      conn[used++] = static_cast<std::uint32_t>(v);
      --left_in_cell;
    });
    if (cell != n || left_in_cell != 0)
      fail(line.pos, "CELLS declares " + plural(n, "cell") + " in " + std::to_string(size) + " entries, but the " +
                         "entries hold " + std::to_string(cell) + (left_in_cell ? " (the last incomplete)" : ""));
    cells_.offset(n, used);
    cell_count_ = n;
    last_components_ = 1;
  }
  have_cells_ = true;
}

void Parser::parse_cell_types(const Line& line) {
  expect_tokens(line, 2, 2, "CELL_TYPES n");
  if (!have_cells_) fail(line.pos, "CELL_TYPES before CELLS");
  if (!have_points_) fail(line.pos, "CELL_TYPES before POINTS");
  if (have_types_) fail(line.pos, "a second CELL_TYPES section");
  const std::uint64_t n = parse_count(line, 1, "cell count");
  if (n != cell_count_)
    fail(line.pos, "CELL_TYPES declares " + plural(n, "cell") + ", but CELLS has " + std::to_string(cell_count_));
  require_values(kInt32, n, "CELL_TYPES", line.pos);
  // First every cell is checked where the file says what it is, so errors can name the line or byte;
  // then the tetrahedra are built (taken as they are when the file has nothing else, as most do).
  const std::uint32_t* conn = cells_.connectivity();
  std::vector<std::uint8_t> kind(n);
  read_ints(kInt32, n, "CELL_TYPES", [&](std::uint64_t i, std::int64_t type, std::size_t at) {
    const vtk::VolumeCell* cell = vtk::find_volume_cell(type);
    if (!cell)
      fail(at, "cell " + std::to_string(i) + " has " + vtk::cell_type_label(type) + "; supported are " +
                   std::string(vtk::kVolumeCellList));
    const std::uint64_t begin = cells_.begin(i), points = cells_.points(i);
    if (points != cell->points)
      fail(at, "cell " + std::to_string(i) + " is a " + std::string(cell->name) + " (type " + std::to_string(type) +
                   ") with " + plural(points, "point") + " instead of " + std::to_string(cell->points));
    for (int k = 0; k < corner_count(cell->shape); ++k) {
      const std::uint32_t v = conn[begin + cell->corners[k]];
      if (v >= point_count_)
        fail(at, "cell " + std::to_string(i) + " uses point " + std::to_string(v) + ", but POINTS has " +
                     plural(point_count_, "point"));
    }
    kind[i] = static_cast<std::uint8_t>(cell - std::begin(vtk::kVolumeCells));
    ++cells_of_type_[kind[i]];
  });
  if (cells_of_type_[vtk::kTetra] == n && cells_.uniform_points() == 4) {
    tets_ = cells_.take_as_tetrahedra();
  } else {
    tets_.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      const vtk::VolumeCell& cell = vtk::kVolumeCells[kind[i]];
      std::array<std::uint32_t, 8> corners{};
      const int count = corner_count(cell.shape);
      for (int k = 0; k < count; ++k) corners[k] = conn[cells_.begin(i) + cell.corners[k]];
      const std::size_t before = tets_.size(), points_before = positions_.size();
      split_cell(cell.shape, std::span(corners.data(), count), tets_, positions_, nullptr);
      if (positions_.size() != points_before) centre_corners_.push_back(corners);
      if (!any_split_ && tets_.size() != i + 1) {
        any_split_ = true;
        tet_cell_.resize(before);
        for (std::size_t k = 0; k < before; ++k) tet_cell_[k] = static_cast<std::uint32_t>(k);
      }
      if (any_split_) tet_cell_.resize(tets_.size(), static_cast<std::uint32_t>(i));
    }
    cells_ = CellTable();
  }
  have_types_ = true;
  last_components_ = 1;
}

void Parser::parse_field(const Line& line) {
  expect_tokens(line, 3, 3, "FIELD name n");
  const std::uint64_t n = parse_count(line, 2, "array count");
  const bool attributes = section_ != Section::geometry;
  for (std::uint64_t k = 0; k < n; ++k) {
    const Line array = require_line("FIELD array " + std::to_string(k + 1) + " of " + std::to_string(n));
    if (array.tokens.size() == 1 && iequals(array.tokens[0], "NULL_ARRAY")) continue;
    expect_tokens(array, 4, 4, "name components tuples type");
    const std::string name = decode_name(array.tokens[0]);
    const std::uint64_t components = parse_count(array, 1, "component count");
    const std::uint64_t tuples = parse_count(array, 2, "tuple count");
    const DataType& t = data_type(array, 3);
    const std::string label = "FIELD array '" + name + "'";
    if (components == 0) fail(array.pos, label + " has no components");
    if (!attributes) {
      // Dataset-level field data (times, cycle numbers) is neither per point nor per cell.
      last_components_ = components;
      ignored_array(array, t, product(tuples, components, array.pos, label), label);
      continue;
    }
    if (tuples != section_size())
      fail(array.pos, label + " has " + std::to_string(tuples) + " tuples, but " +
                          (section_ == Section::point ? "POINT_DATA" : "CELL_DATA") + " has " +
                          std::to_string(section_size()));
    data_array(name, t, components, label, array.pos);
  }
}

bool Parser::parse_attribute(const Line& line) {
  const std::string_view key = line.tokens[0];
  const auto attribute = [&](std::size_t type_index, std::uint64_t components, std::string_view label) {
    require_section(line);
    const DataType& t = data_type(line, type_index);
    last_components_ = components;
    ignored_array(line, t, product(section_size(), components, line.pos, label), label);
    notes_.push_back(std::string(label) + " '" + decode_name(line.tokens[1]) + "' ignored");
  };
  if (iequals(key, "SCALARS")) {
    require_section(line);
    expect_tokens(line, 3, 4, "SCALARS name type [components]");
    const std::uint64_t components = line.tokens.size() == 4 ? parse_count(line, 3, "component count") : 1;
    if (components == 0) fail(line.pos, "SCALARS with no components");
    const DataType& t = data_type(line, 2);
    if (std::optional<Line> table = take_if("LOOKUP_TABLE")) expect_tokens(*table, 2, 2, "LOOKUP_TABLE name");
    const std::string name = decode_name(line.tokens[1]);
    data_array(name, t, components, "SCALARS '" + name + "'", line.pos);
  } else if (iequals(key, "VECTORS")) {
    require_section(line);
    expect_tokens(line, 3, 3, "VECTORS name type");
    const std::string name = decode_name(line.tokens[1]);
    data_array(name, data_type(line, 2), 3, "VECTORS '" + name + "'", line.pos);
  } else if (iequals(key, "NORMALS")) {
    expect_tokens(line, 3, 3, "NORMALS name type");
    attribute(2, 3, "NORMALS");
  } else if (iequals(key, "TENSORS")) {
    expect_tokens(line, 3, 3, "TENSORS name type");
    attribute(2, 9, "TENSORS");
  } else if (iequals(key, "TENSORS6")) {
    expect_tokens(line, 3, 3, "TENSORS6 name type");
    attribute(2, 6, "TENSORS6");
  } else if (iequals(key, "TEXTURE_COORDINATES")) {
    expect_tokens(line, 4, 4, "TEXTURE_COORDINATES name dim type");
    const std::uint64_t dim = parse_count(line, 2, "dimension");
    attribute(3, dim, "TEXTURE_COORDINATES");
  } else if (iequals(key, "GLOBAL_IDS") || iequals(key, "PEDIGREE_IDS") || iequals(key, "EDGE_FLAGS") ||
             iequals(key, "RATIONAL_WEIGHTS")) {
    expect_tokens(line, 3, 3, std::string(key) + " name type");
    attribute(2, 1, key);
  } else if (iequals(key, "HIGHERORDERDEGREES")) {
    expect_tokens(line, 3, 3, "HIGHERORDERDEGREES name type");
    attribute(2, 3, "HIGHERORDERDEGREES");
  } else if (iequals(key, "COLOR_SCALARS")) {
    require_section(line);
    expect_tokens(line, 3, 3, "COLOR_SCALARS name components");
    const std::uint64_t components = parse_count(line, 2, "component count");
    const std::uint64_t count = product(section_size(), components, line.pos, "COLOR_SCALARS");
    // Colours are bytes in BINARY files but fractions in ASCII ones.
    ignored_array(line, binary_ ? kUnsignedChar : kFloat, count, "COLOR_SCALARS");
    notes_.push_back("COLOR_SCALARS '" + decode_name(line.tokens[1]) + "' ignored");
  } else if (iequals(key, "LOOKUP_TABLE")) {
    expect_tokens(line, 3, 3, "LOOKUP_TABLE name size");
    const std::uint64_t count = product(parse_count(line, 2, "size"), 4, line.pos, "LOOKUP_TABLE");
    ignored_array(line, binary_ ? kUnsignedChar : kFloat, count, "LOOKUP_TABLE");
  } else {
    return false;
  }
  return true;
}

Mesh Parser::parse(MeshFileInfo* info) {
  parse_header();
  const Line dataset = require_line("DATASET UNSTRUCTURED_GRID");
  if (!iequals(dataset.tokens[0], "DATASET")) fail(dataset.pos, "expected DATASET, found " + quote(dataset.tokens[0]));
  expect_tokens(dataset, 2, 2, "DATASET UNSTRUCTURED_GRID");
  if (!iequals(dataset.tokens[1], "UNSTRUCTURED_GRID"))
    fail(dataset.pos, "DATASET " + quote(dataset.tokens[1]) + " is not supported (only UNSTRUCTURED_GRID)");

  while (std::optional<Line> line = next_line()) {
    const std::string_view key = line->tokens[0];
    if (iequals(key, "POINTS")) {
      parse_points(*line);
      section_ = Section::geometry;
    } else if (iequals(key, "CELLS")) {
      parse_cells(*line);
      section_ = Section::geometry;
    } else if (iequals(key, "CELL_TYPES")) {
      parse_cell_types(*line);
      section_ = Section::geometry;
    } else if (iequals(key, "POINT_DATA") || iequals(key, "CELL_DATA")) {
      const bool point = iequals(key, "POINT_DATA");
      expect_tokens(*line, 2, 2, std::string(key) + " n");
      if (point ? have_point_data_ : have_cell_data_) fail(line->pos, "a second " + std::string(key) + " section");
      if (point ? !have_points_ : !have_types_)
        fail(line->pos, std::string(key) + " before " + (point ? "POINTS" : "CELLS and CELL_TYPES"));
      const std::uint64_t n = parse_count(*line, 1, "count");
      const std::uint64_t expected = point ? point_count_ : cell_count_;
      if (n != expected)
        fail(line->pos, std::string(key) + " " + std::to_string(n) + " does not match the " +
                            plural(expected, point ? "point" : "cell"));
      (point ? have_point_data_ : have_cell_data_) = true;
      section_ = point ? Section::point : Section::cell;
    } else if (iequals(key, "FIELD")) {
      parse_field(*line);
    } else if (!parse_attribute(*line)) {
      fail(line->pos, "unknown keyword " + quote(key));
    }
  }

  if (!have_points_) fail(pos_, "no POINTS section (truncated file?)");
  if (!have_cells_) fail(pos_, "no CELLS section (truncated file?)");
  if (!have_types_) fail(pos_, "no CELL_TYPES section (truncated file?)");

  std::vector<std::string> available;
  for (const ArrayDesc& a : arrays_) available.push_back(describe(a));
  if (!choice_.made()) {
    std::string list;
    for (const std::string& a : available) list += (list.empty() ? "" : ", ") + a;
    if (options_.scalar.empty()) fail_file("no point or cell data array to render (the file has none)");
    fail_file("no point or cell array named '" + options_.scalar +
              "' (available: " + (list.empty() ? std::string("none") : list) + ")");
  }
  if (chosen_.desc.components > 1)
    notes_.push_back("array '" + chosen_.desc.name + "' has " + std::to_string(chosen_.desc.components) +
                     " components; rendered as its magnitude");

  for (std::size_t k = vtk::kVoxel; k < std::size(vtk::kVolumeCells); ++k)
    if (const std::uint64_t n = cells_of_type_[k])
      notes_.push_back(plural(n, vtk::kVolumeCells[k].name, vtk::kVolumeCells[k].plural_name) +
                       " split into tetrahedra");
  if (const std::uint64_t n = cells_of_type_[vtk::kQuadraticTetra])
    notes_.push_back(plural(n, vtk::kVolumeCells[vtk::kQuadraticTetra].name,
                            vtk::kVolumeCells[vtk::kQuadraticTetra].plural_name) +
                     (n == 1 ? " drawn by its 4 corners" : " drawn by their 4 corners"));
  if (!centre_corners_.empty())
    notes_.push_back(std::to_string(centre_corners_.size()) + (centre_corners_.size() == 1 ? " hexahedron" : " hexahedra") +
                     " needed a centre vertex to split conformingly");
  std::vector<float> values = std::move(chosen_.values);
  if (chosen_.desc.location == ScalarLocation::cell && any_split_) {
    std::vector<float> per_tet(tet_cell_.size());
    for (std::size_t k = 0; k < per_tet.size(); ++k) per_tet[k] = values[tet_cell_[k]];
    values = std::move(per_tet);
  } else if (chosen_.desc.location == ScalarLocation::point) {
    for (const auto& corners : centre_corners_) {
      double sum = 0.0;
      for (std::uint32_t c : corners) sum += values[c];
      values.push_back(static_cast<float>(sum / 8.0));
    }
  }

  Mesh mesh;
  mesh.positions = std::move(positions_);
  mesh.tets = std::move(tets_);
  mesh.scalars = std::move(values);
  mesh.scalar_location = chosen_.desc.location;
  mesh.scalar_name = chosen_.desc.name;
  if (info) {
    info->format = "VTK legacy " + version_ + (binary_ ? " BINARY" : " ASCII");
    info->arrays = std::move(available);
    info->notes.insert(info->notes.end(), notes_.begin(), notes_.end());
  }
  return mesh;
}

}  // namespace

Mesh read_vtk_legacy(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info) {
  const MappedFile file(path);
  Parser parser(path.string(), file, options);
  return parser.parse(info);
}

}  // namespace strata
