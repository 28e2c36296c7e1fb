#include <expat.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <exception>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <span>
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

struct ValueType {
  std::string_view name;
  Kind kind;
  std::size_t size;
};

constexpr ValueType kValueTypes[] = {
    {"Int8", Kind::signed_int, 1},     {"UInt8", Kind::unsigned_int, 1},  {"Int16", Kind::signed_int, 2},
    {"UInt16", Kind::unsigned_int, 2}, {"Int32", Kind::signed_int, 4},    {"UInt32", Kind::unsigned_int, 4},
    {"Int64", Kind::signed_int, 8},    {"UInt64", Kind::unsigned_int, 8}, {"Float32", Kind::real, 4},
    {"Float64", Kind::real, 8},
};

const ValueType* find_value_type(std::string_view name) {
  for (const ValueType& t : kValueTypes)
    if (t.name == name) return &t;
  return nullptr;
}

// Cells without volume, which a volume renderer has no use for; files mixing them in (boundary faces,
// marker points) are common enough to skip them rather than refuse the file.
struct SkippedCell {
  int type;
  std::string_view name, plural_name;
};
constexpr SkippedCell kSkippedCells[] = {
    {1, "vertex", "vertices"}, {3, "line", "lines"}, {5, "triangle", "triangles"}, {9, "quad", "quads"}};

// The deflate format cannot expand data more than this (258-byte matches coded in 2 bits), so a block
// header claiming more is refused before its output is allocated.
constexpr std::uint64_t kMaxInflateRatio = 1032;

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// The bytes of a binary DataArray: raw in the file, or base64 text decoded as it is read, so that a block
// header can be read before the size it declares is trusted. Padding may end any 4-character group, not
// only the last: VTK encodes the header and the data separately ("AAAAAA==" then the data), other writers
// encode them as one stream, and both then read the same.
class ByteStream {
 public:
  static ByteStream raw(std::string_view bytes) { return ByteStream(bytes, true); }
  static ByteStream base64(std::string_view text) { return ByteStream(text, false); }

  bool is_raw() const { return raw_; }

  // At least the number of bytes left (exactly that for raw data).
  std::uint64_t capacity() const {
    const std::size_t left = src_.size() - pos_;
    return raw_ ? left : left / 4 * 3 + (group_len_ - group_pos_);
  }

  // The next n bytes: a view into the file for raw data, else into `out`. False, with problem() saying
  // why, when the data hold fewer; nothing is allocated for a claim beyond capacity().
  bool read(std::uint64_t n, std::string_view& view, std::string& out) {
    if (n > capacity()) {
      problem_ = "needs " + plural(n, "byte") + ", but " +
                 (raw_ ? "only " + plural(capacity(), "byte") + " of appended data remain"
                       : "the base64 text holds at most " + plural(capacity(), "more byte")) +
                 " (truncated data)";
      return false;
    }
    if (raw_) {
      view = src_.substr(pos_, static_cast<std::size_t>(n));
      pos_ += static_cast<std::size_t>(n);
      return true;
    }
    out.clear();
    out.reserve(static_cast<std::size_t>(n));
    while (out.size() < n) {
      if (group_pos_ == group_len_) {
        if (const char* why = next_group()) {
          problem_ = std::string(why) + " after " + std::to_string(out.size()) + " of " + plural(n, "byte");
          return false;
        }
      }
      out += static_cast<char>(group_[group_pos_++]);
    }
    view = out;
    return true;
  }

  const std::string& problem() const { return problem_; }

 private:
  ByteStream(std::string_view src, bool raw) : src_(src), raw_(raw) {}

  // Decodes the next 4-character group; the reason where there is none.
  const char* next_group() {
    char q[4];
    int got = 0;
    while (got < 4) {
      if (pos_ == src_.size()) return got == 0 ? "the base64 text ends" : "the base64 text ends inside a group";
      const char c = src_[pos_++];
      if (!is_space(c)) q[got++] = c;
    }
    int v[4];
    for (int k = 0; k < 4; ++k) {
      const bool pad_ok = k == 3 ? q[3] == '=' : k == 2 && q[2] == '=' && q[3] == '=';
      v[k] = pad_ok ? 0 : base64_value(q[k]);
      if (v[k] < 0) return "an invalid base64 character";
    }
    group_[0] = static_cast<unsigned char>((v[0] << 2) | (v[1] >> 4));
    group_[1] = static_cast<unsigned char>(((v[1] & 15) << 4) | (v[2] >> 2));
    group_[2] = static_cast<unsigned char>(((v[2] & 3) << 6) | v[3]);
    group_len_ = q[2] == '=' ? 1 : q[3] == '=' ? 2 : 3;
    group_pos_ = 0;
    return nullptr;
  }

  std::string_view src_;
  bool raw_;
  std::size_t pos_ = 0;
  unsigned char group_[3] = {};
  int group_len_ = 0, group_pos_ = 0;
  std::string problem_;
};

enum class Format { ascii, base64, appended };

struct ArrayElem {
  std::string name;
  std::string type_name;
  const ValueType* type = nullptr;  // none for arrays that hold no numbers (String, Bit)
  std::uint64_t components = 1;
  Format format = Format::ascii;
  std::uint64_t offset = 0;  // into the appended data
  std::uint64_t line = 0;
  std::string text;  // the element's own character data, kept only for arrays that will be decoded
};

struct PieceElem {
  std::uint64_t line = 0;
  std::uint64_t points = 0, cells = 0;
  std::optional<ArrayElem> positions, connectivity, offsets, types;
  std::vector<ArrayElem> point_data, cell_data;
  // Which array to render; none for a piece after a first that has none.
  std::optional<ScalarChoice> choice;
  ScalarLocation chosen_location = ScalarLocation::point;
  std::size_t chosen_index = 0;

  const ArrayElem* chosen() const {
    if (!choice || !choice->made()) return nullptr;
    return &(chosen_location == ScalarLocation::point ? point_data : cell_data)[chosen_index];
  }
};

std::string describe(const ArrayElem& a, ScalarLocation location) {
  return a.name + " (" + (location == ScalarLocation::point ? "point" : "cell") + ", " +
         plural(a.components, "component") + ")";
}

// One DataArray's numbers, checked against the data present and ready to be walked.
struct Payload {
  const ArrayElem* array = nullptr;
  std::uint64_t count = 0;
  std::string_view text;        // ascii
  std::string_view file_bytes;  // raw uncompressed appended data, in the file
  std::string storage;          // decoded or inflated data
  const char* bytes() const { return file_bytes.empty() ? storage.data() : file_bytes.data(); }
};

struct CellCounts {
  std::uint64_t volume[std::size(vtk::kVolumeCells)] = {};
  std::uint64_t skipped[std::size(kSkippedCells)] = {};
  std::uint64_t split_tets = 0;
};

enum class Elem { file, grid, piece, points, cells, point_data, cell_data, data_array, other };

class Reader {
 public:
  Reader(std::string path, const MappedFile& file, const MeshReadOptions& options)
      : path_(std::move(path)), file_(file), buf_(file.bytes()), options_(options) {}

  Mesh read(MeshFileInfo* info);

 private:
  [[noreturn]] void fail_file(const std::string& what) const { throw Error(path_ + ": " + what); }
  [[noreturn]] void fail_line(std::uint64_t line, const std::string& what) const {
    fail_file("line " + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail_here(const std::string& what) const { fail_line(XML_GetCurrentLineNumber(parser_), what); }
  [[noreturn]] void fail_array(const ArrayElem& a, const std::string& what) const {
    fail_line(a.line, "DataArray '" + a.name + "': " + what);
  }

  std::uint64_t product(const ArrayElem& a, std::uint64_t x, std::uint64_t y, const std::string& need) const {
    std::uint64_t r = 0;
    if (__builtin_mul_overflow(x, y, &r)) fail_array(a, need + " is too large");
    return r;
  }

  // expat calls these; an exception must not unwind through its C frames, so it is kept and rethrown
  // once XML_Parse has returned.
  static void XMLCALL on_start(void* user, const XML_Char* name, const XML_Char** atts) {
    auto* self = static_cast<Reader*>(user);
    if (self->stopped_) return;
    try {
      self->start(name, atts);
    } catch (...) {
      self->stop(std::current_exception());
    }
  }
  static void XMLCALL on_end(void* user, const XML_Char*) {
    auto* self = static_cast<Reader*>(user);
    if (!self->stopped_) self->end();
  }
  static void XMLCALL on_text(void* user, const XML_Char* s, int len) {
    auto* self = static_cast<Reader*>(user);
    if (self->stopped_ || !self->current_ || self->stack_.back() != Elem::data_array) return;
    try {
      self->current_->text.append(s, static_cast<std::size_t>(len));
    } catch (...) {
      self->stop(std::current_exception());
    }
  }

  void stop(std::exception_ptr error) {
    pending_ = std::move(error);
    stopped_ = true;
    XML_StopParser(parser_, XML_FALSE);
  }

  void scan();
  void start(std::string_view name, const XML_Char** atts);
  void end();
  void file_attributes(const XML_Char** atts);
  void piece_attributes(const XML_Char** atts);
  void data_array(Elem parent, const XML_Char** atts);
  std::uint64_t count_attribute(const XML_Char** atts, std::string_view element, std::string_view name,
                                std::optional<std::uint64_t> fallback) const;
  void locate_appended();

  ByteStream stream(const ArrayElem& a) const;
  std::uint64_t header_value(const ArrayElem& a, ByteStream& s, std::string_view what) const;
  Payload open(const ArrayElem& a, std::uint64_t count, const std::string& need) const;
  template <class Sink>
  void reals(const Payload& p, Sink&& sink) const;
  template <class Sink>
  void ints(const Payload& p, Sink&& sink) const;
  template <std::size_t N, class Each>
  void binary_values(const char* bytes, std::uint64_t count, Each&& each) const;
  void release(const Payload& p) const;

  void read_points(const PieceElem& piece, std::vector<glm::vec3>& positions) const;
  void read_scalar(const ArrayElem& a, ScalarLocation location, std::uint64_t tuples, std::vector<float>& out) const;
  void read_cells(std::size_t index, std::uint32_t base, const ArrayElem* cell_array, Mesh& mesh,
                  CellCounts& counts) const;
  std::string piece_label(std::size_t index) const {
    return pieces_.size() > 1 ? " of piece " + std::to_string(index + 1) : std::string();
  }

  const std::string path_;
  const MappedFile& file_;
  const std::string_view buf_;
  const MeshReadOptions& options_;

  XML_Parser parser_ = nullptr;
  bool stopped_ = false;
  std::exception_ptr pending_;
  std::vector<Elem> stack_;
  ArrayElem* current_ = nullptr;

  bool big_endian_ = false;
  std::size_t header_size_ = 4;
  bool zlib_ = false;
  bool saw_grid_ = false;
  std::vector<PieceElem> pieces_;
  // Later pieces must carry the array that the first piece renders.
  std::optional<std::pair<std::string, ScalarLocation>> target_;
  bool used_[3] = {};  // indexed by Format

  bool has_appended_ = false, appended_raw_ = true;
  std::uint64_t appended_line_ = 0;
  std::size_t appended_tag_end_ = 0;
  std::string_view appended_;  // after the '_' marker, up to </AppendedData>
  std::vector<std::string> notes_;
};

std::string_view attribute(const XML_Char** atts, std::string_view name) {
  for (const XML_Char** a = atts; *a; a += 2)
    if (name == a[0]) return a[1];
  return {};
}

bool has_attribute(const XML_Char** atts, std::string_view name) {
  for (const XML_Char** a = atts; *a; a += 2)
    if (name == a[0]) return true;
  return false;
}

void Reader::scan() {
  std::unique_ptr<XML_ParserStruct, decltype(&XML_ParserFree)> parser(XML_ParserCreate(nullptr), &XML_ParserFree);
  if (!parser) throw std::bad_alloc();
  parser_ = parser.get();
  XML_SetUserData(parser_, this);
  XML_SetElementHandler(parser_, on_start, on_end);
  XML_SetCharacterDataHandler(parser_, on_text);

  // Small pieces: when parsing stops at AppendedData, expat keeps a copy of the rest of the piece it was
  // given (to resume), which for one large piece would be most of the file.
  constexpr std::size_t kChunk = std::size_t{1} << 16;
  std::size_t pos = 0;
  XML_Status status = XML_STATUS_OK;
  for (;;) {
    const std::size_t n = std::min(kChunk, buf_.size() - pos);
    const bool last = pos + n == buf_.size();
    status = XML_Parse(parser_, buf_.data() + pos, static_cast<int>(n), last);
    pos += n;
    if (status != XML_STATUS_OK || last) break;
  }
  if (pending_) std::rethrow_exception(pending_);
  if (status != XML_STATUS_OK && !has_appended_) {
    const XML_Error code = XML_GetErrorCode(parser_);
    const bool truncated = code == XML_ERROR_NO_ELEMENTS || code == XML_ERROR_UNCLOSED_TOKEN ||
                           code == XML_ERROR_PARTIAL_CHAR || code == XML_ERROR_UNCLOSED_CDATA_SECTION;
    fail_file("line " + std::to_string(XML_GetCurrentLineNumber(parser_)) + ", column " +
              std::to_string(XML_GetCurrentColumnNumber(parser_)) + ": malformed XML: " + XML_ErrorString(code) +
              (truncated ? " (truncated file?)" : ""));
  }
  parser_ = nullptr;
}

void Reader::start(std::string_view name, const XML_Char** atts) {
  const std::optional<Elem> parent = stack_.empty() ? std::nullopt : std::optional<Elem>(stack_.back());
  Elem elem = Elem::other;
  if (!parent) {
    if (name != "VTKFile")
      fail_here("the root element is <" + std::string(name) + ">, not <VTKFile> (not a VTK XML file)");
    file_attributes(atts);
    elem = Elem::file;
  } else if (*parent == Elem::file && name == "UnstructuredGrid") {
    saw_grid_ = true;
    elem = Elem::grid;
  } else if (*parent == Elem::file && name == "AppendedData") {
    const std::string_view encoding = attribute(atts, "encoding");
    if (encoding != "raw" && encoding != "base64")
      fail_here("AppendedData encoding " + quote(encoding) + " is not supported (raw or base64)");
    // Raw appended data is not XML: the scan stops here and the data are located in the buffer.
    has_appended_ = true;
    appended_raw_ = encoding == "raw";
    appended_line_ = XML_GetCurrentLineNumber(parser_);
    appended_tag_end_ = static_cast<std::size_t>(XML_GetCurrentByteIndex(parser_) + XML_GetCurrentByteCount(parser_));
    stopped_ = true;
    XML_StopParser(parser_, XML_FALSE);
  } else if (*parent == Elem::grid && name == "Piece") {
    piece_attributes(atts);
    elem = Elem::piece;
  } else if (*parent == Elem::piece) {
    elem = name == "Points"      ? Elem::points
           : name == "Cells"     ? Elem::cells
           : name == "PointData" ? Elem::point_data
           : name == "CellData"  ? Elem::cell_data
                                 : Elem::other;
  } else if ((*parent == Elem::points || *parent == Elem::cells || *parent == Elem::point_data ||
              *parent == Elem::cell_data) &&
             name == "DataArray") {
    data_array(*parent, atts);
    elem = Elem::data_array;
  }
  stack_.push_back(elem);
}

void Reader::end() {
  if (stack_.back() == Elem::data_array) current_ = nullptr;
  if (stack_.back() == Elem::piece && pieces_.size() == 1)
    if (const ArrayElem* a = pieces_.front().chosen()) target_.emplace(a->name, pieces_.front().chosen_location);
  stack_.pop_back();
}

void Reader::file_attributes(const XML_Char** atts) {
  const std::string_view type = attribute(atts, "type");
  if (type != "UnstructuredGrid")
    fail_here(type.empty() ? std::string("VTKFile has no type attribute")
                           : "VTKFile type " + quote(type) + " is not supported (only UnstructuredGrid)");
  const std::string_view order = attribute(atts, "byte_order");
  if (order == "BigEndian")
    big_endian_ = true;
  else if (!order.empty() && order != "LittleEndian")
    fail_here("unknown byte_order " + quote(order) + " (LittleEndian or BigEndian)");
  const std::string_view header = attribute(atts, "header_type");
  if (header == "UInt64")
    header_size_ = 8;
  else if (!header.empty() && header != "UInt32")
    fail_here("unknown header_type " + quote(header) + " (UInt32 or UInt64)");
  const std::string_view compressor = attribute(atts, "compressor");
  if (compressor == "vtkZLibDataCompressor")
    zlib_ = true;
  else if (!compressor.empty())
    fail_here("compressor " + quote(compressor) + " is not supported (only vtkZLibDataCompressor)");
}

std::uint64_t Reader::count_attribute(const XML_Char** atts, std::string_view element, std::string_view name,
                                      std::optional<std::uint64_t> fallback) const {
  const std::string label = std::string(element) + " " + std::string(name);
  if (!has_attribute(atts, name)) {
    if (fallback) return *fallback;
    fail_here(std::string(element) + " has no " + std::string(name) + " attribute");
  }
  const std::string_view value = trim(attribute(atts, name));
  if (!value.empty() && value.front() == '-') fail_here(label + " " + quote(value) + " is negative");
  std::uint64_t n = 0;
  const std::string_view digits = without_plus(value);
  auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (ec == std::errc::result_out_of_range) fail_here(label + " " + quote(value) + " is too large");
  if (ec != std::errc() || ptr != digits.data() + digits.size())
    fail_here(label + " " + quote(value) + " is not a count");
  return n;
}

void Reader::piece_attributes(const XML_Char** atts) {
  PieceElem piece;
  piece.line = XML_GetCurrentLineNumber(parser_);
  piece.points = count_attribute(atts, "Piece", "NumberOfPoints", std::nullopt);
  piece.cells = count_attribute(atts, "Piece", "NumberOfCells", std::nullopt);
  if (pieces_.empty())
    piece.choice.emplace(options_);
  else if (target_)
    piece.choice.emplace(target_->first, target_->second);
  pieces_.push_back(std::move(piece));
}

void Reader::data_array(Elem parent, const XML_Char** atts) {
  ArrayElem a;
  a.line = XML_GetCurrentLineNumber(parser_);
  a.name = std::string(attribute(atts, "Name"));
  const std::string label = "DataArray '" + a.name + "'";
  a.type_name = std::string(attribute(atts, "type"));
  if (a.type_name.empty()) fail_here(label + " has no type attribute");
  a.type = find_value_type(a.type_name);
  a.components = count_attribute(atts, label, "NumberOfComponents", 1);
  if (a.components == 0) fail_here(label + " has no components");
  const std::string_view format = attribute(atts, "format");
  if (format == "ascii") {
    a.format = Format::ascii;
  } else if (format == "binary") {
    a.format = Format::base64;
  } else if (format == "appended") {
    a.format = Format::appended;
    a.offset = count_attribute(atts, label, "offset", std::nullopt);
  } else {
    fail_here(label + " has format " + quote(format) + " (expected ascii, binary or appended)");
  }

  PieceElem& piece = pieces_.back();
  std::optional<ArrayElem>* slot = nullptr;
  if (parent == Elem::points) {
    // Points holds one array; anything after the first is not the coordinates.
    if (!piece.positions) slot = &piece.positions;
  } else if (parent == Elem::cells) {
    if (a.name == "connectivity") slot = &piece.connectivity;
    if (a.name == "offsets") slot = &piece.offsets;
    if (a.name == "types") slot = &piece.types;
    if (slot && *slot) fail_here("a second " + label + " in Cells");
  }
  if (parent == Elem::points || parent == Elem::cells) {
    if (!slot) return;
    used_[static_cast<int>(a.format)] = true;
    *slot = std::move(a);
    current_ = &**slot;
    return;
  }

  const ScalarLocation location = parent == Elem::point_data ? ScalarLocation::point : ScalarLocation::cell;
  std::vector<ArrayElem>& list = location == ScalarLocation::point ? piece.point_data : piece.cell_data;
  const bool had_choice = piece.chosen();
  const bool keep = a.type && piece.choice && piece.choice->offer(a.name, location);
  if (keep) {
    // Only the array that will be rendered keeps its text.
    if (had_choice)
      std::string().swap(
          (piece.chosen_location == ScalarLocation::point ? piece.point_data : piece.cell_data)[piece.chosen_index]
              .text);
    piece.chosen_location = location;
    piece.chosen_index = list.size();
  }
  if (a.type) used_[static_cast<int>(a.format)] = true;
  list.push_back(std::move(a));
  current_ = keep ? &list.back() : nullptr;
}

void Reader::locate_appended() {
  if (!has_appended_) return;
  std::size_t p = appended_tag_end_;
  while (p < buf_.size() && is_space(buf_[p])) ++p;
  if (p == buf_.size() || buf_[p] != '_')
    fail_line(appended_line_, "the AppendedData content does not start with the '_' marker");
  constexpr std::string_view kClose = "</AppendedData>";
  const std::size_t close = buf_.rfind(kClose);
  if (close == std::string::npos || close <= p)
    fail_line(appended_line_, "the file ends inside AppendedData, without </AppendedData> (truncated file)");
  if (trim(std::string_view(buf_).substr(close + kClose.size())) != "</VTKFile>")
    fail_file("expected </VTKFile> after </AppendedData> (truncated or malformed file)");
  appended_ = std::string_view(buf_).substr(p + 1, close - p - 1);
}

ByteStream Reader::stream(const ArrayElem& a) const {
  if (a.format == Format::base64) return ByteStream::base64(a.text);
  if (!has_appended_) fail_array(a, "format=\"appended\", but the file has no AppendedData element");
  if (a.offset > appended_.size())
    fail_array(a, "appended offset " + std::to_string(a.offset) + " is beyond the " +
                      plural(appended_.size(), appended_raw_ ? "byte" : "character") + " of appended data");
  const std::string_view rest = appended_.substr(static_cast<std::size_t>(a.offset));
  return appended_raw_ ? ByteStream::raw(rest) : ByteStream::base64(rest);
}

std::uint64_t Reader::header_value(const ArrayElem& a, ByteStream& s, std::string_view what) const {
  std::string_view view;
  std::string scratch;
  if (!s.read(header_size_, view, scratch)) fail_array(a, "reading the " + std::string(what) + ": " + s.problem());
  return load_bytes(view.data(), header_size_, big_endian_);
}

// `need` says where `count` comes from (e.g. "4 points x 3 components"), for the messages.
Payload Reader::open(const ArrayElem& a, std::uint64_t count, const std::string& need) const {
  if (!a.type) fail_array(a, "type " + quote(a.type_name) + " holds no numbers");
  Payload p;
  p.array = &a;
  p.count = count;
  if (a.format == Format::ascii) {
    // Every value takes at least a character and a separator.
    if (count > (static_cast<std::uint64_t>(a.text.size()) + 1) / 2)
      fail_array(a, need + " need " + plural(count, "value") + ", but its text of " + plural(a.text.size(), "byte") +
                        " cannot hold that many (truncated data?)");
    p.text = a.text;
    return p;
  }
  const std::uint64_t bytes = product(a, count, a.type->size, need);
  const std::string type = " of " + a.type_name;
  ByteStream s = stream(a);
  std::string_view view;
  if (!zlib_) {
    const std::uint64_t n = header_value(a, s, "byte count");
    if (n != bytes)
      fail_array(a, "holds " + plural(n, "byte") + ", but " + need + type + " need " + std::to_string(bytes));
    if (!s.read(n, view, p.storage)) fail_array(a, s.problem());
    if (s.is_raw()) p.file_bytes = view;
    return p;
  }

  const std::uint64_t blocks = header_value(a, s, "compression header");
  const std::uint64_t block_size = header_value(a, s, "compression header");
  const std::uint64_t last_size = header_value(a, s, "compression header");
  if (blocks > s.capacity() / header_size_)
    fail_array(a, "the compression header declares " + plural(blocks, "block") + ", but only " +
                      plural(s.capacity(), "byte") + " remain (truncated data)");
  if (last_size > block_size)
    fail_array(a, "the last compressed block (" + plural(last_size, "byte") + ") is larger than the block size " +
                      std::to_string(block_size));
  std::vector<std::uint64_t> compressed(static_cast<std::size_t>(blocks));
  {
    std::string scratch;
    if (!s.read(blocks * header_size_, view, scratch)) fail_array(a, "reading the compression header: " + s.problem());
    for (std::size_t i = 0; i < compressed.size(); ++i)
      compressed[i] = load_bytes(view.data() + i * header_size_, header_size_, big_endian_);
  }
  // A last block size of 0 means the last block is full.
  std::uint64_t total = 0;
  if (blocks > 0 && (__builtin_mul_overflow(blocks - 1, block_size, &total) ||
                     __builtin_add_overflow(total, last_size ? last_size : block_size, &total)))
    fail_array(a, "the compressed blocks' sizes overflow");
  if (total != bytes)
    fail_array(a,
               "decompresses to " + plural(total, "byte") + ", but " + need + type + " need " + std::to_string(bytes));
  std::uint64_t compressed_total = 0;
  for (std::uint64_t c : compressed)
    if (__builtin_add_overflow(compressed_total, c, &compressed_total))
      fail_array(a, "the compressed blocks' sizes overflow");
  if (compressed_total > s.capacity())
    fail_array(a, "the compression header declares " + plural(compressed_total, "compressed byte") + ", but only " +
                      plural(s.capacity(), "byte") + " remain (truncated data)");
  for (std::size_t i = 0; i < compressed.size(); ++i) {
    const std::uint64_t size = i + 1 == compressed.size() && last_size ? last_size : block_size;
    if (size > compressed[i] * kMaxInflateRatio)
      fail_array(a, "compressed block " + std::to_string(i) + " claims " + plural(size, "byte") + " from " +
                        std::to_string(compressed[i]) + ", more than zlib can expand (corrupt header)");
  }
  std::string scratch;
  if (!s.read(compressed_total, view, scratch)) fail_array(a, s.problem());
  p.storage.resize(static_cast<std::size_t>(total));
  std::size_t in = 0, out = 0;
  for (std::size_t i = 0; i < compressed.size(); ++i) {
    const std::uint64_t size = i + 1 == compressed.size() && last_size ? last_size : block_size;
    uLongf produced = static_cast<uLongf>(size);
    const int rc = uncompress(reinterpret_cast<Bytef*>(p.storage.data() + out), &produced,
                              reinterpret_cast<const Bytef*>(view.data() + in), static_cast<uLong>(compressed[i]));
    if (rc != Z_OK)
      fail_array(a, "zlib block " + std::to_string(i) + " of " + std::to_string(blocks) + ": " + zError(rc) +
                        " (corrupt compressed data)");
    if (produced != size)
      fail_array(a, "zlib block " + std::to_string(i) + " inflates to " + plural(produced, "byte") + " instead of " +
                        std::to_string(size) + " (corrupt compressed data)");
    in += static_cast<std::size_t>(compressed[i]);
    out += static_cast<std::size_t>(size);
  }
  return p;
}

// Whitespace-separated tokens of an ascii DataArray.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text) {}
  std::optional<std::string_view> next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    if (pos_ == text_.size()) return std::nullopt;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
};

template <class Sink>
void Reader::reals(const Payload& p, Sink&& sink) const {
  const ArrayElem& a = *p.array;
  if (a.format == Format::ascii) {
    Tokens tokens(p.text);
    const bool single = a.type->kind == Kind::real && a.type->size == 4;
    for (std::uint64_t i = 0; i < p.count; ++i) {
      const std::optional<std::string_view> tok = tokens.next();
      if (!tok) fail_array(a, "holds only " + std::to_string(i) + " of " + plural(p.count, "value"));
      double v = 0.0;
      if (!(single ? parse_real<float>(*tok, v) : parse_real<double>(*tok, v)))
        fail_array(a, "value " + std::to_string(i) + ": " + quote(*tok) + " is not a number");
      sink(i, v);
    }
    if (tokens.next()) fail_array(a, "holds more than " + plural(p.count, "value"));
    return;
  }
  const char* bytes = p.bytes();
  switch (a.type->size) {
    case 1: binary_values<1>(bytes, p.count, [&](std::uint64_t i, std::uint64_t b) { sink(i, decode_number(b, a.type->kind, a.type->size)); }); break;
    case 2: binary_values<2>(bytes, p.count, [&](std::uint64_t i, std::uint64_t b) { sink(i, decode_number(b, a.type->kind, a.type->size)); }); break;
    case 4: binary_values<4>(bytes, p.count, [&](std::uint64_t i, std::uint64_t b) { sink(i, decode_number(b, a.type->kind, a.type->size)); }); break;
    default: binary_values<8>(bytes, p.count, [&](std::uint64_t i, std::uint64_t b) { sink(i, decode_number(b, a.type->kind, a.type->size)); }); break;
  }
}

template <class Sink>
void Reader::ints(const Payload& p, Sink&& sink) const {
  const ArrayElem& a = *p.array;
  if (a.type->kind == Kind::real) fail_array(a, "type " + a.type_name + " is not an integer type");
  if (a.format == Format::ascii) {
    Tokens tokens(p.text);
    for (std::uint64_t i = 0; i < p.count; ++i) {
      const std::optional<std::string_view> tok = tokens.next();
      if (!tok) fail_array(a, "holds only " + std::to_string(i) + " of " + plural(p.count, "value"));
      std::int64_t v = 0;
      if (!parse_integer(*tok, v)) fail_array(a, "value " + std::to_string(i) + ": " + quote(*tok) + " is not an integer");
      sink(i, v);
    }
    if (tokens.next()) fail_array(a, "holds more than " + plural(p.count, "value"));
    return;
  }
  const std::size_t size = a.type->size;
  const bool is_signed = a.type->kind == Kind::signed_int;
  const auto each = [&](std::uint64_t i, std::uint64_t bits) {
    if (!is_signed && bits > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      fail_array(a, "value " + std::to_string(i) + " is out of range");
    sink(i, is_signed ? sign_extend(bits, size) : static_cast<std::int64_t>(bits));
  };
  switch (size) {
    case 1: binary_values<1>(p.bytes(), p.count, each); break;
    case 2: binary_values<2>(p.bytes(), p.count, each); break;
    case 4: binary_values<4>(p.bytes(), p.count, each); break;
    default: binary_values<8>(p.bytes(), p.count, each); break;
  }
}

// Fixed-size decoding, so that each value's byte order compiles to one instruction.
// Pages of an array read straight from the file are handed back every few megabytes as it is decoded.
template <std::size_t N, class Each>
void Reader::binary_values(const char* bytes, std::uint64_t count, Each&& each) const {
  constexpr std::uint64_t kChunk = std::uint64_t{1} << 20;
  for (std::uint64_t start = 0; start < count; start += kChunk) {
    const std::uint64_t end = std::min(count, start + kChunk);
    if (big_endian_)
      for (std::uint64_t i = start; i < end; ++i) each(i, load_bytes<N, true>(bytes + i * N));
    else
      for (std::uint64_t i = start; i < end; ++i) each(i, load_bytes<N, false>(bytes + i * N));
    file_.release(std::string_view(bytes + start * N, (end - start) * N));
  }
}

// Hands back the mapped pages of an array read straight from the file, once decoded.
void Reader::release(const Payload& p) const { file_.release(p.file_bytes); }

void Reader::read_points(const PieceElem& piece, std::vector<glm::vec3>& positions) const {
  if (piece.points == 0) return;
  if (!piece.positions)
    fail_line(piece.line, "Piece has " + plural(piece.points, "point") + " but no Points DataArray");
  const ArrayElem& a = *piece.positions;
  if (a.components != 3) fail_array(a, "Points have " + plural(a.components, "component") + " instead of 3");
  const Payload p = open(a, piece.points * 3, plural(piece.points, "point") + " x 3 components");
  const std::size_t base = positions.size();
  positions.resize(base + static_cast<std::size_t>(piece.points));
  reals(p, [&](std::uint64_t i, double v) { positions[base + i / 3][static_cast<int>(i % 3)] = to_float(v); });
  release(p);
}

void Reader::read_scalar(const ArrayElem& a, ScalarLocation location, std::uint64_t tuples,
                         std::vector<float>& out) const {
  const std::string need =
      plural(tuples, location == ScalarLocation::point ? "point" : "cell") + " x " + plural(a.components, "component");
  const std::uint64_t count = product(a, tuples, a.components, need);
  const Payload p = open(a, count, need);
  const std::size_t base = out.size();
  out.resize(base + static_cast<std::size_t>(tuples));
  if (a.components == 1) {
    reals(p, [&](std::uint64_t i, double v) { out[base + i] = to_float(v); });
    return;
  }
  double sum = 0.0;
  reals(p, [&](std::uint64_t i, double v) {
    sum += v * v;
    if ((i + 1) % a.components == 0) {
      out[base + i / a.components] = to_float(std::sqrt(sum));
      sum = 0.0;
    }
  });
}

void Reader::read_cells(std::size_t index, std::uint32_t base, const ArrayElem* cell_array, Mesh& mesh,
                        CellCounts& counts) const {
  const PieceElem& piece = pieces_[index];
  if (piece.cells == 0) return;
  for (const auto& [slot, name] : {std::pair{&piece.connectivity, "connectivity"}, std::pair{&piece.offsets, "offsets"},
                                   std::pair{&piece.types, "types"}})
    if (!*slot)
      fail_line(piece.line, "Piece has " + plural(piece.cells, "cell") + " but no Cells DataArray '" + name + "'");
  const std::string cells_need = "NumberOfCells " + std::to_string(piece.cells);

  // Each cell's kind: an index into vtk::kVolumeCells, or past them into kSkippedCells.
  const Payload types_payload = open(*piece.types, piece.cells, cells_need);
  std::vector<std::uint8_t> kinds(static_cast<std::size_t>(piece.cells));
  ints(types_payload, [&](std::uint64_t i, std::int64_t t) {
    if (const vtk::VolumeCell* cell = vtk::find_volume_cell(t)) {
      kinds[i] = static_cast<std::uint8_t>(cell - std::begin(vtk::kVolumeCells));
      return;
    }
    for (std::size_t k = 0; k < std::size(kSkippedCells); ++k)
      if (kSkippedCells[k].type == t) {
        kinds[i] = static_cast<std::uint8_t>(std::size(vtk::kVolumeCells) + k);
        return;
      }
    fail_array(*piece.types, "cell " + std::to_string(i) + piece_label(index) + " has " + vtk::cell_type_label(t) +
                                 "; supported are " + std::string(vtk::kVolumeCellList) +
                                 ", and vertices, lines, triangles and quads (1, 3, 5, 9) are skipped");
  });
  release(types_payload);

  CellTable table(piece.cells);
  {
    // VTU offsets are where each cell ends.
    const Payload offsets_payload = open(*piece.offsets, piece.cells, cells_need);
    std::uint64_t previous = 0;
    table.offset(0, 0);
    ints(offsets_payload, [&](std::uint64_t i, std::int64_t v) {
      if (v < 0 || static_cast<std::uint64_t>(v) < previous)
        fail_array(*piece.offsets, "offset " + std::to_string(i) + " (" + std::to_string(v) +
                                       ") is less than the previous one (" + std::to_string(previous) + ")");
      previous = static_cast<std::uint64_t>(v);
      table.offset(i + 1, previous);
    });
    release(offsets_payload);
    const Payload conn_payload = open(*piece.connectivity, previous, "the offsets' " + plural(previous, "entry"));
    table.allocate(previous);
    std::uint32_t* conn = table.connectivity();
    ints(conn_payload, [&](std::uint64_t i, std::int64_t v) {
      if (v < 0 || static_cast<std::uint64_t>(v) >= piece.points)
        fail_array(*piece.connectivity, "entry " + std::to_string(i) + piece_label(index) + " refers to point " +
                                            std::to_string(v) + ", but the piece has " + plural(piece.points, "point"));
      conn[i] = base + static_cast<std::uint32_t>(v);
    });
    release(conn_payload);
  }

  std::vector<float> cell_values;
  if (cell_array) read_scalar(*cell_array, ScalarLocation::cell, piece.cells, cell_values);
  std::vector<float>* point_scalars = mesh.scalar_location == ScalarLocation::point ? &mesh.scalars : nullptr;

  // A first piece of plain tetrahedra only becomes the mesh's tetrahedra as it is.
  const bool tetrahedra_only =
      table.uniform_points() == 4 &&
      std::all_of(kinds.begin(), kinds.end(), [](std::uint8_t k) { return k == vtk::kTetra; });
  if (tetrahedra_only && mesh.tets.empty()) {
    counts.volume[vtk::kTetra] += piece.cells;
    mesh.tets = table.take_as_tetrahedra();
    if (cell_array) mesh.scalars = std::move(cell_values);
    return;
  }

  std::uint64_t bound = 0;
  for (std::uint8_t k : kinds)
    if (k < std::size(vtk::kVolumeCells))
      bound += static_cast<std::uint64_t>(max_tetrahedra(vtk::kVolumeCells[k].shape));
  mesh.tets.reserve(mesh.tets.size() + static_cast<std::size_t>(bound));

  const std::uint32_t* conn = table.connectivity();
  for (std::size_t c = 0; c < kinds.size(); ++c) {
    const std::uint64_t begin = table.begin(c);
    const std::uint64_t points = table.points(c);
    const std::uint32_t* v = conn + begin;
    const std::size_t k = kinds[c];
    if (k >= std::size(vtk::kVolumeCells)) {
      ++counts.skipped[k - std::size(vtk::kVolumeCells)];
      continue;
    }
    const vtk::VolumeCell& cell = vtk::kVolumeCells[k];
    if (points != cell.points)
      fail_array(*piece.types, "cell " + std::to_string(c) + piece_label(index) + " has " +
                                   vtk::cell_type_label(cell.type) + " with " + plural(points, "point") +
                                   " instead of " + std::to_string(cell.points));
    ++counts.volume[k];
    const std::size_t before = mesh.tets.size();
    if (cell.shape == CellShape::tetrahedron) {
      mesh.tets.emplace_back(v[0], v[1], v[2], v[3]);
    } else {
      std::uint32_t corners[8];
      for (std::size_t i = 0; i < cell.points; ++i) corners[i] = v[cell.corners[i]];
      split_cell(cell.shape, std::span<const std::uint32_t>(corners, cell.points), mesh.tets, mesh.positions,
                 point_scalars);
      counts.split_tets += mesh.tets.size() - before;
    }
    if (cell_array) mesh.scalars.insert(mesh.scalars.end(), mesh.tets.size() - before, cell_values[c]);
  }
}

Mesh Reader::read(MeshFileInfo* info) {
  scan();
  if (!saw_grid_) fail_file("no UnstructuredGrid element in VTKFile");
  if (pieces_.empty()) fail_file("UnstructuredGrid has no Piece");
  locate_appended();

  const PieceElem& first = pieces_.front();
  std::vector<std::string> available;
  for (const ScalarLocation location : {ScalarLocation::point, ScalarLocation::cell})
    for (const ArrayElem& a : location == ScalarLocation::point ? first.point_data : first.cell_data) {
      if (a.type)
        available.push_back(describe(a, location));
      else
        notes_.push_back("array '" + a.name + "' of type " + a.type_name + " ignored");
    }
  const ArrayElem* chosen = first.chosen();
  if (!chosen) {
    if (options_.scalar.empty()) fail_file("no point or cell data array to render (the file has none)");
    std::string list;
    for (const std::string& a : available) list += (list.empty() ? "" : ", ") + a;
    fail_file("no point or cell array named '" + options_.scalar +
              "' (available: " + (list.empty() ? std::string("none") : list) + ")");
  }
  const ScalarLocation location = first.chosen_location;
  for (std::size_t k = 1; k < pieces_.size(); ++k)
    if (!pieces_[k].chosen())
      fail_line(pieces_[k].line, "piece " + std::to_string(k + 1) + " has no " +
                                     (location == ScalarLocation::point ? "point" : "cell") + " array '" +
                                     chosen->name + "', which the first piece renders");

  std::uint64_t total_points = 0;
  bool overflow = false;
  for (const PieceElem& piece : pieces_) overflow |= __builtin_add_overflow(total_points, piece.points, &total_points);
  if (overflow || total_points > std::numeric_limits<std::uint32_t>::max())
    fail_line(first.line,
              "NumberOfPoints: " +
                  (overflow ? std::string("the pieces' points are") : plural(total_points, "point") + " is") +
                  " more than 32-bit indices can address");

  Mesh mesh;
  mesh.scalar_location = location;
  mesh.scalar_name = chosen->name;
  std::vector<std::uint32_t> bases;
  for (const PieceElem& piece : pieces_) {
    bases.push_back(static_cast<std::uint32_t>(mesh.positions.size()));
    read_points(piece, mesh.positions);
    if (location == ScalarLocation::point) read_scalar(*piece.chosen(), location, piece.points, mesh.scalars);
  }
  CellCounts counts;
  for (std::size_t k = 0; k < pieces_.size(); ++k)
    read_cells(k, bases[k], location == ScalarLocation::cell ? pieces_[k].chosen() : nullptr, mesh, counts);

  if (pieces_.size() > 1) notes_.push_back(std::to_string(pieces_.size()) + " pieces concatenated");
  if (chosen->components > 1)
    notes_.push_back("array '" + chosen->name + "' has " + std::to_string(chosen->components) +
                     " components; rendered as its magnitude");
  if (const std::uint64_t n = counts.volume[vtk::kQuadraticTetra])
    notes_.push_back(plural(n, vtk::kVolumeCells[vtk::kQuadraticTetra].name,
                            vtk::kVolumeCells[vtk::kQuadraticTetra].plural_name) +
                     (n == 1 ? " drawn by its 4 corners" : " drawn by their 4 corners"));
  std::vector<std::string> split;
  for (std::size_t k = vtk::kVoxel; k < std::size(vtk::kVolumeCells); ++k)
    if (counts.volume[k])
      split.push_back(plural(counts.volume[k], vtk::kVolumeCells[k].name, vtk::kVolumeCells[k].plural_name));
  if (!split.empty()) {
    std::string list;
    for (std::size_t i = 0; i < split.size(); ++i)
      list += (i == 0 ? "" : i + 1 == split.size() ? " and " : ", ") + split[i];
    notes_.push_back(list + " split into " + plural(counts.split_tets, "tetrahedron", "tetrahedra"));
  }
  std::string skipped;
  for (std::size_t k = 0; k < std::size(kSkippedCells); ++k)
    if (counts.skipped[k])
      skipped += (skipped.empty() ? "" : ", ") +
                 plural(counts.skipped[k], kSkippedCells[k].name, kSkippedCells[k].plural_name);
  if (!skipped.empty()) notes_.push_back(skipped + " skipped (cells without volume)");

  if (info) {
    const std::string_view formats[] = {"ascii", "inline base64", appended_raw_ ? "appended raw" : "appended base64"};
    std::string format = "VTU";
    bool binary = false;
    for (int i = 0; i < 3; ++i) {
      if (!used_[i]) continue;
      format += (format == "VTU" ? " " : " + ") + std::string(formats[i]);
      binary = binary || i > 0;
    }
    if (zlib_ && binary) format += " zlib";
    info->format = std::move(format);
    info->arrays = std::move(available);
    info->notes.insert(info->notes.end(), notes_.begin(), notes_.end());
  }
  return mesh;
}

}  // namespace

Mesh read_vtu(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info) {
  const MappedFile file(path);
  Reader reader(path.string(), file, options);
  return reader.read(info);
}

}  // namespace strata
