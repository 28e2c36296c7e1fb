#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/mesh/cell_split.hpp"
#include "core/mesh/mapped_file.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/mesh/reader_text.hpp"
#include "core/mesh/scalar_choice.hpp"

namespace strata {

namespace {

using namespace reader_text;

enum class Shape : std::uint8_t { point, line, triangle, quadrangle, tetrahedron, hexahedron, prism, pyramid };

struct ElementType {
  int id;
  Shape shape;
  int nodes;
};

// Gmsh's element types (Common/GmshDefines.h), sorted by id. Lower-dimensional ones are listed so that
// their node lists can be stepped over; higher-order volume ones only so that errors can name them.
constexpr ElementType kElementTypes[] = {
    {1, Shape::line, 2},           {2, Shape::triangle, 3},       {3, Shape::quadrangle, 4},
    {4, Shape::tetrahedron, 4},    {5, Shape::hexahedron, 8},     {6, Shape::prism, 6},
    {7, Shape::pyramid, 5},        {8, Shape::line, 3},           {9, Shape::triangle, 6},
    {10, Shape::quadrangle, 9},    {11, Shape::tetrahedron, 10},  {12, Shape::hexahedron, 27},
    {13, Shape::prism, 18},        {14, Shape::pyramid, 14},      {15, Shape::point, 1},
    {16, Shape::quadrangle, 8},    {17, Shape::hexahedron, 20},   {18, Shape::prism, 15},
    {19, Shape::pyramid, 13},      {20, Shape::triangle, 9},      {21, Shape::triangle, 10},
    {22, Shape::triangle, 12},     {23, Shape::triangle, 15},     {24, Shape::triangle, 15},
    {25, Shape::triangle, 21},     {26, Shape::line, 4},          {27, Shape::line, 5},
    {28, Shape::line, 6},          {29, Shape::tetrahedron, 20},  {30, Shape::tetrahedron, 35},
    {31, Shape::tetrahedron, 56},  {36, Shape::quadrangle, 16},   {37, Shape::quadrangle, 25},
    {38, Shape::quadrangle, 36},   {39, Shape::quadrangle, 12},   {40, Shape::quadrangle, 16},
    {41, Shape::quadrangle, 20},   {42, Shape::triangle, 28},     {43, Shape::triangle, 36},
    {44, Shape::triangle, 45},     {45, Shape::triangle, 55},     {46, Shape::triangle, 66},
    {47, Shape::quadrangle, 49},   {48, Shape::quadrangle, 64},   {49, Shape::quadrangle, 81},
    {50, Shape::quadrangle, 100},  {51, Shape::quadrangle, 121},  {52, Shape::triangle, 18},
    {53, Shape::triangle, 21},     {54, Shape::triangle, 24},     {55, Shape::triangle, 27},
    {56, Shape::triangle, 30},     {57, Shape::quadrangle, 24},   {58, Shape::quadrangle, 28},
    {59, Shape::quadrangle, 32},   {60, Shape::quadrangle, 36},   {61, Shape::quadrangle, 40},
    {62, Shape::line, 7},          {63, Shape::line, 8},          {64, Shape::line, 9},
    {65, Shape::line, 10},         {66, Shape::line, 11},         {71, Shape::tetrahedron, 84},
    {72, Shape::tetrahedron, 120}, {73, Shape::tetrahedron, 165}, {74, Shape::tetrahedron, 220},
    {75, Shape::tetrahedron, 286}, {79, Shape::tetrahedron, 34},  {80, Shape::tetrahedron, 40},
    {81, Shape::tetrahedron, 46},  {82, Shape::tetrahedron, 52},  {83, Shape::tetrahedron, 58},
    {90, Shape::prism, 40},        {91, Shape::prism, 75},        {92, Shape::hexahedron, 64},
    {93, Shape::hexahedron, 125},  {94, Shape::hexahedron, 216},  {95, Shape::hexahedron, 343},
    {96, Shape::hexahedron, 512},  {97, Shape::hexahedron, 729},  {98, Shape::hexahedron, 1000},
    {99, Shape::hexahedron, 32},   {100, Shape::hexahedron, 44},  {101, Shape::hexahedron, 56},
    {102, Shape::hexahedron, 68},  {103, Shape::hexahedron, 80},  {104, Shape::hexahedron, 92},
    {105, Shape::hexahedron, 104}, {106, Shape::prism, 126},      {107, Shape::prism, 196},
    {108, Shape::prism, 288},      {109, Shape::prism, 405},      {110, Shape::prism, 550},
    {111, Shape::prism, 24},       {112, Shape::prism, 33},       {113, Shape::prism, 42},
    {114, Shape::prism, 51},       {115, Shape::prism, 60},       {116, Shape::prism, 69},
    {117, Shape::prism, 78},       {118, Shape::pyramid, 30},     {119, Shape::pyramid, 55},
    {120, Shape::pyramid, 91},     {121, Shape::pyramid, 140},    {122, Shape::pyramid, 204},
    {123, Shape::pyramid, 285},    {124, Shape::pyramid, 385},    {125, Shape::pyramid, 21},
    {126, Shape::pyramid, 29},     {127, Shape::pyramid, 37},     {128, Shape::pyramid, 45},
    {129, Shape::pyramid, 53},     {130, Shape::pyramid, 61},     {131, Shape::pyramid, 69},
    {137, Shape::tetrahedron, 16},
};

constexpr int kQuadraticTetra = 11;

const ElementType* find_type(std::int64_t id) {
  const auto it = std::lower_bound(std::begin(kElementTypes), std::end(kElementTypes), id,
                                   [](const ElementType& t, std::int64_t i) { return t.id < i; });
  return it != std::end(kElementTypes) && it->id == id ? &*it : nullptr;
}

bool is_volume(Shape s) { return s >= Shape::tetrahedron; }

std::string_view shape_name(Shape s) {
  switch (s) {
    case Shape::point:
      return "point";
    case Shape::line:
      return "line";
    case Shape::triangle:
      return "triangle";
    case Shape::quadrangle:
      return "quadrangle";
    case Shape::tetrahedron:
      return "tetrahedron";
    case Shape::hexahedron:
      return "hexahedron";
    case Shape::prism:
      return "prism";
    case Shape::pyramid:
      return "pyramid";
  }
  return {};
}

std::string type_name(const ElementType& t) {
  return std::to_string(t.nodes) + "-node " + std::string(shape_name(t.shape));
}

// The volume types read, with their corner nodes: for these linear shapes Gmsh numbers the corners as VTK
// does (hexahedron 0-3 bottom and 4-7 top, prism 0-2 and 3-5, pyramid base 0-3 and apex 4), and a
// second-order tetrahedron lists its corners first.
std::optional<CellShape> cell_shape(int id) {
  switch (id) {
    case 4:
    case kQuadraticTetra:
      return CellShape::tetrahedron;
    case 5:
      return CellShape::hexahedron;
    case 6:
      return CellShape::wedge;
    case 7:
      return CellShape::pyramid;
    default:
      return std::nullopt;
  }
}

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

struct View {
  std::string name;
  ScalarLocation location = ScalarLocation::point;
  std::uint64_t components = 0;
  std::vector<std::int64_t> steps;
};

struct DataHeader {
  std::string name;
  std::int64_t step = 0;
  std::uint64_t components = 0;
  std::uint64_t count = 0;
  std::size_t count_at = 0;
};

// The view being rendered: the first section of the view chosen, plus any later sections with the same
// name and time step (Gmsh writes one per partition).
struct Chosen {
  std::string name;
  ScalarLocation location = ScalarLocation::point;
  std::uint64_t components = 0;
  std::int64_t step = 0;
  std::vector<float> values;  // per node (file order) or per $Elements entry
  std::vector<std::uint8_t> given;
};

class Parser : Cursor {
 public:
  Parser(std::string path, std::string_view data, const MeshReadOptions& options)
      // Positions are line numbers until the header is read.
      : Cursor(std::move(path), data, std::numeric_limits<std::size_t>::max()), options_(options), choice_(options) {}

  Mesh parse(MeshFileInfo* info);

 private:

  // Where the next value starts. Binary values start right where the last one ended (whatever their
  // bytes look like), ASCII ones after whitespace.
  std::size_t here() {
    if (!binary_) skip_space();
    return pos_;
  }

  std::string_view read_line() {
    const std::size_t start = pos_;
    const std::size_t nl = buf_.find('\n', pos_);
    pos_ = nl == std::string::npos ? buf_.size() : nl + 1;
    return std::string_view(buf_).substr(start, (nl == std::string::npos ? buf_.size() : nl) - start);
  }

  [[noreturn]] void truncated(std::string_view what) const {
    fail(pos_, "unexpected end of file in " + std::string(what) + " (truncated file, or fewer entries than declared)");
  }

  // A line of a section's ASCII header, which binary files have too: their binary data starts right after it.
  std::string_view header_line(std::string_view what, std::size_t& at) {
    skip_space();
    if (at_end()) truncated(what);
    at = pos_;
    return trim(read_line());
  }

  std::uint64_t header_count(std::string_view what, std::size_t& at) {
    const std::string_view line = header_line(what, at);
    std::uint64_t n = 0;
    if (!parse_integer(line, n)) fail(at, "expected " + std::string(what) + ", found " + quote(line));
    return n;
  }

  std::string_view token(std::string_view what) {
    skip_space();
    if (at_end()) truncated(what);
    last_at_ = pos_;
    while (pos_ < buf_.size() && !is_space(buf_[pos_])) ++pos_;
    return std::string_view(buf_).substr(last_at_, pos_ - last_at_);
  }

  const char* take(std::size_t n, std::string_view what) {
    if (remaining() < n) truncated(what);
    last_at_ = pos_;
    pos_ += n;
    return buf_.data() + last_at_;
  }

  // Gmsh writes binary data in the byte order of the machine that wrote it; swap_ says it was the other.
  template <class T>
  T load(const char* p) const {
    if constexpr (sizeof(T) == 4) {
      std::uint32_t u = 0;
      std::memcpy(&u, p, 4);
      return std::bit_cast<T>(swap_ ? __builtin_bswap32(u) : u);
    } else {
      std::uint64_t u = 0;
      std::memcpy(&u, p, 8);
      return std::bit_cast<T>(swap_ ? __builtin_bswap64(u) : u);
    }
  }

  // MSH 4.1's size_t fields (counts and tags): 8 bytes in binary files.
  std::uint64_t read_size(std::string_view what) {
    if (binary_) return load<std::uint64_t>(take(8, what));
    const std::string_view tok = token(what);
    std::uint64_t v = 0;
    if (!parse_integer(tok, v)) fail(last_at_, std::string(what) + ": expected an unsigned integer, found " + quote(tok));
    return v;
  }

  // The format's int fields: 4 bytes in binary files.
  std::int64_t read_int(std::string_view what) {
    if (binary_) return load<std::int32_t>(take(4, what));
    const std::string_view tok = token(what);
    std::int64_t v = 0;
    if (!parse_integer(tok, v)) fail(last_at_, std::string(what) + ": expected an integer, found " + quote(tok));
    return v;
  }

  double read_real(std::string_view what) {
    if (binary_) return load<double>(take(8, what));
    const std::string_view tok = token(what);
    double v = 0.0;
    if (!parse_real(tok, v)) fail(last_at_, std::string(what) + ": " + quote(tok) + " is not a number");
    return v;
  }

  // MSH 2.2 node and element tags are ints.
  std::uint64_t read_tag22(std::string_view what) {
    const std::int64_t v = read_int(what);
    if (v < 0) fail(last_at_, std::string(what) + ": tag " + std::to_string(v) + " is negative");
    return static_cast<std::uint64_t>(v);
  }

  std::uint64_t read_node_tag(std::string_view what) { return v41_ ? read_size(what) : read_tag22(what); }

  // Refuses a count that the rest of the file cannot hold before anything is sized by it: binary entries
  // have a known size, ASCII ones at least a character and a separator per value.
  void require(std::uint64_t count, std::uint64_t min_bytes_each, std::string_view section, std::string_view noun,
               std::size_t at, std::string_view nouns = {}) const {
    const std::uint64_t left = remaining() + (binary_ ? 0 : 1);  // no separator after the file's last value
    if (count > left / min_bytes_each)
      fail(at, std::string(section) + " declares " + plural(count, noun, nouns) + ", but only " +
                   plural(remaining(), "byte") + " remain (truncated file)");
  }

  // The least an entry of `ascii_values` values (ASCII) or of `binary_bytes` bytes (binary) takes.
  std::uint64_t min_entry_bytes(std::uint64_t ascii_values, std::uint64_t binary_bytes) const {
    return binary_ ? binary_bytes : 2 * ascii_values;
  }

  void expect_end(std::string_view section) {
    const std::string end = "$End" + std::string(section);
    skip_space();
    const std::size_t at = pos_;
    if (at_end()) fail(at, "unexpected end of file, expected " + end + " (truncated file)");
    const std::string_view line = trim(read_line());
    if (line != end)
      fail(at, "expected " + end + ", found " + quote(line) + " ($" + std::string(section) +
                   " holds more than its counts declare, or a count is wrong)");
  }

  std::uint32_t node_index(std::uint64_t tag) const {
    const auto it = std::lower_bound(node_index_.begin(), node_index_.end(), std::pair{tag, std::uint32_t{0}});
    return it != node_index_.end() && it->first == tag ? it->second : kNone;
  }

  // A type its elements can be read as: a supported volume type or a lower-dimensional one to skip.
  template <class Subject>
  const ElementType& usable_type(std::int64_t id, std::size_t at, Subject&& subject) const {
    const ElementType* t = find_type(id);
    if (!t) fail(at, subject() + " has unknown element type " + std::to_string(id));
    if (is_volume(t->shape) && !cell_shape(t->id))
      fail(at, subject() + " has element type " + std::to_string(id) + " (" + type_name(*t) +
                   "), which is not supported: volume elements must be 4- or 10-node tetrahedra (types 4, 11), "
                   "8-node hexahedra (5), 6-node prisms (6) or 5-node pyramids (7)");
    return *t;
  }

  // ASCII files hold one element per line: values left on it mean a wrong type or number of tags, which
  // is better said here than where the misread values end up.
  void expect_line_end(std::size_t at, std::uint64_t tag, const ElementType& t) const {
    std::size_t p = pos_;
    while (p < buf_.size() && buf_[p] != '\n' && is_space(buf_[p])) ++p;
    if (p < buf_.size() && buf_[p] != '\n')
      fail(at, "element " + std::to_string(tag) + " has more values on its line than its type " + std::to_string(t.id) +
                   " (" + type_name(t) + ") has nodes");
  }

  // One element whose tag and type have been read: reads its node tags, keeping volume cells' corners.
  void element(std::uint64_t tag, const ElementType& t, std::size_t at) {
    const std::optional<CellShape> shape = cell_shape(t.id);
    if (!shape) {
      for (int k = 0; k < t.nodes; ++k) read_node_tag("$Elements");
      if (!binary_) expect_line_end(at, tag, t);
      ++skipped_[t.id];
      elements_.emplace_back(tag, kNone);
      return;
    }
    const int corners = corner_count(*shape);
    for (int k = 0; k < t.nodes; ++k) {
      const std::uint64_t node = read_node_tag("$Elements");
      if (k >= corners) continue;
      const std::uint32_t index = node_index(node);
      if (index == kNone)
        fail(at, "element " + std::to_string(tag) + " refers to node " + std::to_string(node) +
                     ", which $Nodes does not define");
      corners_.push_back(index);
    }
    if (!binary_) expect_line_end(at, tag, t);
    elements_.emplace_back(tag, static_cast<std::uint32_t>(shapes_.size()));
    shapes_.push_back(*shape);
    cell_tags_.push_back(tag);
    if (t.id == kQuadraticTetra) ++quadratic_;
  }

  void parse_format();
  void parse_entities();
  void parse_nodes(std::size_t at);
  void parse_nodes22();
  void parse_nodes41();
  void parse_elements(std::size_t at);
  void parse_elements22();
  void parse_elements41();
  DataHeader parse_data_header(std::string_view section);
  void parse_data(std::size_t at, ScalarLocation location);
  void skip_section(std::size_t at, const std::string& name);
  void index_elements(std::size_t at);
  Mesh finish(MeshFileInfo* info);

  const MeshReadOptions& options_;
  std::size_t last_at_ = 0;  // where the value read last started
  bool swap_ = false;
  bool v41_ = false;
  std::string version_;

  bool have_nodes_ = false, have_elements_ = false, elements_indexed_ = false;
  std::vector<glm::vec3> positions_;
  std::vector<std::uint64_t> node_tags_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> node_index_;  // (tag, index), sorted
  std::vector<CellShape> shapes_;
  std::vector<std::uint32_t> corners_;  // each cell's corner node indices, one cell after another
  std::vector<std::uint64_t> cell_tags_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> elements_;  // (tag, cell or kNone), every element
  std::map<int, std::uint64_t> skipped_;                           // lower-dimensional elements, by type
  std::uint64_t quadratic_ = 0;

  std::vector<View> views_;
  ScalarChoice choice_;
  Chosen chosen_;
  bool other_steps_ = false;
  std::vector<std::string> notes_;
};

void Parser::parse_format() {
  std::size_t at = 0;
  const std::string_view first = header_line("$MeshFormat", at);
  if (first != "$MeshFormat") {
    if (first == "$NOD" || first == "$NOE")
      fail(at, "MSH version 1 is not supported (only 2.2 and 4.1; Gmsh can convert it with -format msh41)");
    fail(at, "not a Gmsh MSH file: expected $MeshFormat, found " + quote(first));
  }
  const std::string_view line = header_line("$MeshFormat", at);
  std::vector<std::string_view> tokens;
  for (std::size_t i = 0; i < line.size();) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  if (tokens.size() != 3)
    fail(at, "malformed $MeshFormat line " + quote(line) + ", expected 'version file-type data-size'");
  version_ = std::string(tokens[0]);
  if (version_ == "4.1")
    v41_ = true;
  else if (version_ != "2.2")
    fail(at, "MSH version " + quote(version_) +
                 " is not supported (only 2.2 and 4.1; Gmsh can convert with -format msh41)");
  if (tokens[1] == "1")
    binary_ = true;
  else if (tokens[1] != "0")
    fail(at, "file type " + quote(tokens[1]) + " is neither 0 (ASCII) nor 1 (binary)");
  std::uint64_t data_size = 0;
  if (!parse_integer(tokens[2], data_size)) fail(at, "data size " + quote(tokens[2]) + " is not a number");
  if (binary_) {
    if (data_size != 8)
      fail(at, "data size " + std::to_string(data_size) + " is not supported (binary reals must be 8-byte doubles)");
    std::uint32_t one = 0;
    std::memcpy(&one, take(4, "the $MeshFormat endianness marker"), 4);
    if (one == 0x01000000u)
      swap_ = true;
    else if (one != 1)
      fail(last_at_, "the binary marker after the $MeshFormat line reads " + std::to_string(one) +
                         " instead of 1 (not a binary MSH file, or damaged)");
  }
  header_end_ = pos_;
  expect_end("MeshFormat");
}

// Step over the geometry's entities (MSH 4.1), whose bounding boxes and physical groups are not needed.
void Parser::parse_entities() {
  constexpr std::string_view kWhat = "$Entities";
  std::uint64_t counts[4];
  for (auto& c : counts) c = read_size(kWhat);
  for (int dim = 0; dim < 4; ++dim) {
    for (std::uint64_t i = 0; i < counts[dim]; ++i) {
      read_int(kWhat);
      for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) read_real(kWhat);
      // Physical groups, then (above points) the bounding entities.
      for (int list = 0; list < (dim == 0 ? 1 : 2); ++list) {
        const std::uint64_t n = read_size(kWhat);
        require(n, min_entry_bytes(1, 4), kWhat, "tag", last_at_);
        for (std::uint64_t k = 0; k < n; ++k) read_int(kWhat);
      }
    }
  }
  expect_end("Entities");
}

void Parser::parse_nodes(std::size_t at) {
  if (have_nodes_) fail(at, "a second $Nodes section");
  have_nodes_ = true;
  if (v41_)
    parse_nodes41();
  else
    parse_nodes22();
  expect_end("Nodes");
  node_index_.resize(node_tags_.size());
  for (std::size_t i = 0; i < node_tags_.size(); ++i) node_index_[i] = {node_tags_[i], static_cast<std::uint32_t>(i)};
  std::sort(node_index_.begin(), node_index_.end());
  const auto dup = std::adjacent_find(node_index_.begin(), node_index_.end(),
                                      [](const auto& a, const auto& b) { return a.first == b.first; });
  if (dup != node_index_.end()) fail(at, "$Nodes: node tag " + std::to_string(dup->first) + " is given twice");
}

void Parser::parse_nodes22() {
  std::size_t at = 0;
  const std::uint64_t n = header_count("the number of nodes", at);
  require(n, min_entry_bytes(4, 4 + 3 * 8), "$Nodes", "node", at);
  if (n > kNone) fail(at, "$Nodes: " + std::to_string(n) + " nodes is more than 32-bit indices can address");
  positions_.resize(n);
  node_tags_.resize(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    node_tags_[i] = read_tag22("$Nodes");
    for (int k = 0; k < 3; ++k) positions_[i][k] = to_float(read_real("$Nodes"));
  }
}

void Parser::parse_nodes41() {
  constexpr std::string_view kWhat = "$Nodes";
  const std::size_t at = here();
  const std::uint64_t blocks = read_size(kWhat), n = read_size(kWhat);
  read_size(kWhat);  // the lowest and highest tags: the tags themselves follow
  read_size(kWhat);
  // Per node: its tag, and its coordinates on a line of their own.
  require(n, min_entry_bytes(4, 8 + 3 * 8), kWhat, "node", at);
  if (n > kNone) fail(at, "$Nodes: " + std::to_string(n) + " nodes is more than 32-bit indices can address");
  positions_.resize(n);
  node_tags_.resize(n);
  std::uint64_t filled = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::size_t block_at = here();
    const std::int64_t dim = read_int(kWhat);
    read_int(kWhat);  // the entity tag
    const std::int64_t parametric = read_int(kWhat);
    const std::uint64_t count = read_size(kWhat);
    const std::string block = "$Nodes block " + std::to_string(b + 1) + " of " + std::to_string(blocks);
    if (dim < 0 || dim > 3) fail(block_at, block + ": entity dimension " + std::to_string(dim) + " is not 0 to 3");
    if (parametric != 0 && parametric != 1)
      fail(block_at, block + ": the parametric flag is " + std::to_string(parametric) + ", not 0 or 1");
    if (count > n - filled)
      fail(block_at, block + " declares " + plural(count, "node") + ", but the header's total of " + std::to_string(n) +
                         " leaves " + std::to_string(n - filled));
    for (std::uint64_t i = 0; i < count; ++i) node_tags_[filled + i] = read_size(kWhat);
    const std::int64_t extra = parametric ? dim : 0;  // parametric coordinates after x y z
    for (std::uint64_t i = 0; i < count; ++i) {
      for (int k = 0; k < 3; ++k) positions_[filled + i][k] = to_float(read_real(kWhat));
      for (std::int64_t k = 0; k < extra; ++k) read_real(kWhat);
    }
    filled += count;
  }
  if (filled != n)
    fail(at, "$Nodes declares " + plural(n, "node") + ", but its " + plural(blocks, "block") + " hold " +
                 std::to_string(filled));
}

void Parser::parse_elements(std::size_t at) {
  if (!have_nodes_) fail(at, "$Elements before $Nodes");
  if (have_elements_) fail(at, "a second $Elements section");
  have_elements_ = true;
  if (v41_)
    parse_elements41();
  else
    parse_elements22();
  expect_end("Elements");
}

void Parser::parse_elements22() {
  constexpr std::string_view kWhat = "$Elements";
  std::size_t at = 0;
  const std::uint64_t n = header_count("the number of elements", at);
  // At least a tag, a type, a tag count and one node (ASCII); a tag and a node (binary, past block headers).
  require(n, min_entry_bytes(4, 8), kWhat, "element", at);
  if (!binary_) {
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::size_t element_at = here();
      const std::uint64_t tag = read_tag22(kWhat);
      const std::int64_t type = read_int(kWhat);
      const std::int64_t tags = read_int(kWhat);
      if (tags < 0) fail(last_at_, "element " + std::to_string(tag) + " has " + std::to_string(tags) + " tags");
      for (std::int64_t k = 0; k < tags; ++k) read_int(kWhat);
      const ElementType& t = usable_type(type, element_at, [&] { return "element " + std::to_string(tag); });
      element(tag, t, element_at);
    }
    return;
  }
  // Binary: blocks of elements of one type, each headed by (type, count, number of tags).
  std::uint64_t done = 0;
  while (done < n) {
    const std::size_t block_at = pos_;
    const std::int64_t type = read_int(kWhat), count = read_int(kWhat), tags = read_int(kWhat);
    const auto subject = [] { return std::string("an $Elements block"); };
    if (count <= 0 || static_cast<std::uint64_t>(count) > n - done)
      fail(block_at, "$Elements block declares " + std::to_string(count) + " elements where " +
                         std::to_string(n - done) + " of the " + std::to_string(n) + " declared remain");
    if (tags < 0) fail(block_at, "$Elements block declares " + std::to_string(tags) + " tags per element");
    const ElementType& t = usable_type(type, block_at, subject);
    require(static_cast<std::uint64_t>(count),
            4 * (1 + static_cast<std::uint64_t>(tags) + static_cast<std::uint64_t>(t.nodes)), kWhat, "element",
            block_at);
    for (std::int64_t i = 0; i < count; ++i) {
      const std::size_t element_at = pos_;
      const std::uint64_t tag = read_tag22(kWhat);
      take(4 * static_cast<std::size_t>(tags), kWhat);
      element(tag, t, element_at);
    }
    done += static_cast<std::uint64_t>(count);
  }
}

void Parser::parse_elements41() {
  constexpr std::string_view kWhat = "$Elements";
  const std::size_t at = here();
  const std::uint64_t blocks = read_size(kWhat), n = read_size(kWhat);
  read_size(kWhat);  // the lowest and highest tags
  read_size(kWhat);
  require(n, min_entry_bytes(2, 16), kWhat, "element", at);
  std::uint64_t done = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::size_t block_at = here();
    read_int(kWhat);  // the entity's dimension and tag
    read_int(kWhat);
    const std::int64_t type = read_int(kWhat);
    const std::uint64_t count = read_size(kWhat);
    const std::string block = "$Elements block " + std::to_string(b + 1) + " of " + std::to_string(blocks);
    const ElementType& t = usable_type(type, block_at, [&] { return block; });
    if (count > n - done)
      fail(block_at, block + " declares " + plural(count, "element") + ", but the header's total of " +
                         std::to_string(n) + " leaves " + std::to_string(n - done));
    require(count,
            min_entry_bytes(1 + static_cast<std::uint64_t>(t.nodes), 8 * (1 + static_cast<std::uint64_t>(t.nodes))),
            block, "element", block_at);
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::size_t element_at = here();
      element(read_size(kWhat), t, element_at);
    }
    done += count;
  }
  if (done != n)
    fail(at, "$Elements declares " + plural(n, "element") + ", but its " + plural(blocks, "block") + " hold " +
                 std::to_string(done));
}

// $ElementData is matched to elements by tag, which must then be unique; the index is built only for it.
void Parser::index_elements(std::size_t at) {
  if (elements_indexed_) return;
  elements_indexed_ = true;
  std::sort(elements_.begin(), elements_.end());
  const auto dup = std::adjacent_find(elements_.begin(), elements_.end(),
                                      [](const auto& a, const auto& b) { return a.first == b.first; });
  if (dup != elements_.end())
    fail(at, "$ElementData cannot be matched to elements: element tag " + std::to_string(dup->first) +
                 " is given twice in $Elements");
}

DataHeader Parser::parse_data_header(std::string_view section) {
  DataHeader h;
  std::size_t at = 0;
  const std::string s(section);
  const std::uint64_t strings = header_count("the number of string tags of " + s, at);
  for (std::uint64_t i = 0; i < strings; ++i) {
    const std::string_view tag = header_line("the string tags of " + s, at);
    if (i > 0) continue;
    // The view's name, quoted.
    h.name =
        std::string(tag.size() >= 2 && tag.front() == '"' && tag.back() == '"' ? tag.substr(1, tag.size() - 2) : tag);
  }
  const std::uint64_t reals = header_count("the number of real tags of " + s, at);
  for (std::uint64_t i = 0; i < reals; ++i) header_line("the real tags of " + s, at);
  const std::uint64_t ints = header_count("the number of integer tags of " + s, at);
  const std::size_t ints_at = at;
  std::int64_t values[3] = {0, 0, 0};
  for (std::uint64_t i = 0; i < ints; ++i) {
    const std::string_view line = header_line("the integer tags of " + s, at);
    std::int64_t v = 0;
    if (!parse_integer(line, v)) fail(at, s + ": integer tag " + quote(line) + " is not an integer");
    if (i < 3) values[i] = v;
    if (i == 2) h.count_at = at;
  }
  if (ints < 3)
    fail(ints_at, s + " has " + plural(ints, "integer tag") +
                      "; at least 3 are needed (time step, number of components, number of entries)");
  h.step = values[0];
  // Each component takes bytes of its own, so a count beyond the file's size is damage (and would overflow
  // the entry sizes below).
  if (values[1] < 1 || static_cast<std::uint64_t>(values[1]) > remaining())
    fail(ints_at, s + " declares " + std::to_string(values[1]) + " components");
  if (values[2] < 0) fail(h.count_at, s + " declares " + std::to_string(values[2]) + " entries");
  h.components = static_cast<std::uint64_t>(values[1]);
  h.count = static_cast<std::uint64_t>(values[2]);
  return h;
}

void Parser::parse_data(std::size_t at, ScalarLocation location) {
  const bool point = location == ScalarLocation::point;
  const std::string section = point ? "$NodeData" : "$ElementData";
  if (point ? !have_nodes_ : !have_elements_) fail(at, section + " before " + (point ? "$Nodes" : "$Elements"));
  if (!point) index_elements(at);
  const DataHeader h = parse_data_header(section);

  auto view = std::find_if(views_.begin(), views_.end(),
                           [&](const View& v) { return v.name == h.name && v.location == location; });
  if (view == views_.end()) view = views_.insert(views_.end(), View{h.name, location, h.components, {}});
  if (std::find(view->steps.begin(), view->steps.end(), h.step) == view->steps.end()) view->steps.push_back(h.step);

  const bool same_view = choice_.made() && h.name == chosen_.name && location == chosen_.location;
  bool keep = false;
  if (choice_.offer(h.name, location)) {
    const std::size_t size = point ? positions_.size() : elements_.size();
    chosen_ = Chosen{h.name, location, h.components, h.step, std::vector<float>(size), std::vector<std::uint8_t>(size)};
    keep = true;
  } else if (same_view && h.step == chosen_.step) {
    if (h.components != chosen_.components)
      fail(h.count_at, section + " view '" + h.name + "' has " + plural(h.components, "component") + " here but " +
                           std::to_string(chosen_.components) + " in an earlier section");
    keep = true;
  } else if (same_view) {
    other_steps_ = true;
  }

  const std::uint64_t per_entry = min_entry_bytes(1 + h.components, 4 + 8 * h.components);
  require(h.count, per_entry, section, "entry", h.count_at, "entries");
  const std::string label = section + " view '" + h.name + "'";
  if (!keep) {
    if (binary_)
      pos_ += h.count * per_entry;
    else
      for (std::uint64_t i = 0; i < h.count * (1 + h.components); ++i) token(label);
    expect_end(section.substr(1));
    return;
  }
  for (std::uint64_t i = 0; i < h.count; ++i) {
    const std::size_t entry_at = here();
    const std::int64_t tag = read_int(label);
    std::uint32_t index = kNone;
    if (point) {
      index = tag < 0 ? kNone : node_index(static_cast<std::uint64_t>(tag));
      if (index == kNone) fail(entry_at, label + ": node " + std::to_string(tag) + " is not in $Nodes");
    } else {
      const auto it = std::lower_bound(elements_.begin(), elements_.end(),
                                       std::pair{static_cast<std::uint64_t>(tag), std::uint32_t{0}});
      if (tag < 0 || it == elements_.end() || it->first != static_cast<std::uint64_t>(tag))
        fail(entry_at, label + ": element " + std::to_string(tag) + " is not in $Elements");
      index = static_cast<std::uint32_t>(it - elements_.begin());
    }
    double sum = 0.0, first = 0.0;
    for (std::uint64_t k = 0; k < h.components; ++k) {
      const double v = read_real(label);
      if (k == 0) first = v;
      sum += v * v;
    }
    chosen_.values[index] = to_float(h.components == 1 ? first : std::sqrt(sum));
    chosen_.given[index] = 1;
  }
  expect_end(section.substr(1));
}

void Parser::skip_section(std::size_t at, const std::string& name) {
  const std::string end = "$End" + name;
  // The end marker is sought at the start of a line, so binary data is unlikely to mimic it.
  for (std::size_t p = pos_;; ++p) {
    p = buf_.find(end, p);
    if (p == std::string::npos) fail(at, "section $" + name + " has no " + end + " (truncated file)");
    const std::size_t after = p + end.size();
    if ((p == 0 || is_space(buf_[p - 1])) && (after == buf_.size() || is_space(buf_[after]))) {
      pos_ = after;
      break;
    }
  }
  if (name == "ElementNodeData")
    notes_.push_back("$ElementNodeData view ignored (only $NodeData and $ElementData are read)");
}

Mesh Parser::finish(MeshFileInfo* info) {
  if (!have_nodes_) fail_file("no $Nodes section (truncated file?)");
  if (!have_elements_) fail_file("no $Elements section (truncated file?)");
  if (shapes_.empty())
    fail_file("no volume elements (tetrahedra, hexahedra, prisms, pyramids): the file holds " +
              plural(elements_.size(), "lower-dimensional element") + " only (was the volume meshed, gmsh -3?)");

  std::vector<std::string> available;
  for (const View& v : views_)
    available.push_back(v.name + " (" + (v.location == ScalarLocation::point ? "point" : "cell") + ", " +
                        plural(v.components, "component") +
                        (v.steps.size() > 1 ? ", " + plural(v.steps.size(), "time step") : std::string()) + ")");
  if (!choice_.made()) {
    if (views_.empty())
      fail_file(
          "no $NodeData or $ElementData view to render (the file has none; strata needs a scalar per node or "
          "per element)");
    std::string list;
    for (const std::string& a : available) list += (list.empty() ? "" : ", ") + a;
    fail_file("no $NodeData or $ElementData view named '" + options_.scalar + "' (available: " + list + ")");
  }
  const bool point = chosen_.location == ScalarLocation::point;
  const std::string label = std::string(point ? "$NodeData" : "$ElementData") + " view '" + chosen_.name + "'";

  // Nodes no volume cell uses (mid-edge nodes, those of surface-only entities) are dropped, so that a
  // view need not give them values.
  std::vector<std::uint8_t> used(positions_.size(), 0);
  for (std::uint32_t c : corners_) used[c] = 1;
  std::vector<std::uint32_t> remap(positions_.size(), kNone);
  Mesh mesh;
  for (std::size_t i = 0; i < positions_.size(); ++i) {
    if (!used[i]) continue;
    remap[i] = static_cast<std::uint32_t>(mesh.positions.size());
    mesh.positions.push_back(positions_[i]);
    if (!point) continue;
    if (!chosen_.given[i])
      fail_file(label + " has no value for node " + std::to_string(node_tags_[i]) + ", which a volume element uses");
    mesh.scalars.push_back(chosen_.values[i]);
  }
  const std::size_t kept_nodes = mesh.positions.size();

  // Cell values were stored per $Elements entry, in tag order: find each cell's.
  std::vector<std::uint32_t> cell_entry;
  if (!point) {
    cell_entry.resize(shapes_.size());
    for (std::size_t e = 0; e < elements_.size(); ++e)
      if (elements_[e].second != kNone) cell_entry[elements_[e].second] = static_cast<std::uint32_t>(e);
  }

  std::uint64_t split_counts[4] = {0, 0, 0, 0};
  std::vector<float>* point_scalars = point ? &mesh.scalars : nullptr;
  mesh.tets.reserve(shapes_.size());
  std::size_t offset = 0;
  for (std::size_t c = 0; c < shapes_.size(); ++c) {
    const int k = corner_count(shapes_[c]);
    std::uint32_t v[8];
    for (int j = 0; j < k; ++j) v[j] = remap[corners_[offset + static_cast<std::size_t>(j)]];
    offset += static_cast<std::size_t>(k);
    const std::size_t before = mesh.tets.size();
    split_cell(shapes_[c], std::span<const std::uint32_t>(v, static_cast<std::size_t>(k)), mesh.tets, mesh.positions,
               point_scalars);
    ++split_counts[static_cast<int>(shapes_[c])];
    if (point) continue;
    const std::uint32_t entry = cell_entry[c];
    if (!chosen_.given[entry]) fail_file(label + " has no value for element " + std::to_string(cell_tags_[c]));
    mesh.scalars.insert(mesh.scalars.end(), mesh.tets.size() - before, chosen_.values[entry]);
  }

  std::string skipped;
  for (const auto& [id, count] : skipped_)
    skipped += (skipped.empty() ? "" : ", ") + std::to_string(count) + " of type " + std::to_string(id) + " (" +
               type_name(*find_type(id)) + ")";
  if (!skipped.empty()) notes_.push_back("lower-dimensional elements skipped (only volumes are rendered): " + skipped);
  if (quadratic_)
    notes_.push_back(plural(quadratic_, "10-node tetrahedron", "10-node tetrahedra") +
                     " read by their corners (mid-edge nodes ignored)");
  std::string split;
  const auto add_split = [&](CellShape s, std::string_view one, std::string_view many) {
    const std::uint64_t n = split_counts[static_cast<int>(s)];
    if (n) split += (split.empty() ? "" : ", ") + std::to_string(n) + " " + std::string(n == 1 ? one : many);
  };
  add_split(CellShape::hexahedron, "hexahedron", "hexahedra");
  add_split(CellShape::wedge, "prism", "prisms");
  add_split(CellShape::pyramid, "pyramid", "pyramids");
  if (!split.empty())
    notes_.push_back(split + " split into tetrahedra (" + plural(mesh.tets.size(), "tetrahedron", "tetrahedra") +
                     " in all)");
  if (mesh.positions.size() > kept_nodes)
    notes_.push_back(plural(mesh.positions.size() - kept_nodes, "centre vertex", "centre vertices") +
                     " added to hexahedra whose faces' diagonals admit no split on their corners");
  if (kept_nodes < positions_.size())
    notes_.push_back(plural(positions_.size() - kept_nodes, "node") + " used by no volume element dropped");
  if (chosen_.components > 1)
    notes_.push_back("view '" + chosen_.name + "' has " + std::to_string(chosen_.components) +
                     " components; rendered as its magnitude");
  if (other_steps_)
    notes_.push_back("view '" + chosen_.name + "' has several time steps; the first in the file (step " +
                     std::to_string(chosen_.step) + ") is rendered");
  if (swap_) notes_.push_back("binary data byte-swapped (the file was written on a machine of the other byte order)");

  mesh.scalar_location = chosen_.location;
  mesh.scalar_name = chosen_.name;
  if (info) {
    info->format = "Gmsh MSH " + version_ + (binary_ ? " binary" : " ASCII");
    info->arrays = std::move(available);
    info->notes.insert(info->notes.end(), notes_.begin(), notes_.end());
  }
  return mesh;
}

Mesh Parser::parse(MeshFileInfo* info) {
  parse_format();
  for (;;) {
    skip_space();
    if (at_end()) break;
    const std::size_t at = pos_;
    const std::string_view line = trim(read_line());
    if (line.size() < 2 || line.front() != '$') fail(at, "expected a section such as $Nodes, found " + quote(line));
    const std::string name(line.substr(1));
    if (name.starts_with("End")) fail(at, quote(line) + " without a matching $" + name.substr(3));
    if (name == "MeshFormat")
      fail(at, "a second $MeshFormat section");
    else if (name == "Nodes")
      parse_nodes(at);
    else if (name == "Elements")
      parse_elements(at);
    else if (name == "NodeData")
      parse_data(at, ScalarLocation::point);
    else if (name == "ElementData")
      parse_data(at, ScalarLocation::cell);
    else if (name == "Entities" && v41_)
      parse_entities();
    else
      skip_section(at, name);  // $PhysicalNames, $Periodic, $PartitionedEntities, ...: nothing to render
  }
  return finish(info);
}

}  // namespace

Mesh read_gmsh(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info) {
  const MappedFile file(path);
  Parser parser(path.string(), file.bytes(), options);
  return parser.parse(info);
}

}  // namespace strata
