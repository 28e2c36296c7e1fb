#include <charconv>
#include <cstdint>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/mesh/mapped_file.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/mesh/reader_text.hpp"

namespace strata {

namespace {

using namespace reader_text;

struct Noun {
  std::string_view one, many;
};
constexpr Noun kPoint{"point", "points"};
constexpr Noun kTetrahedron{"tetrahedron", "tetrahedra"};

// One TetGen file, line by line, without comments ('#' to the end of the line) and blank lines.
class File {
 public:
  explicit File(const std::filesystem::path& path) : path_(path.string()), file_(path), buf_(file_.bytes()) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_ + ": line " + std::to_string(line_) + ": " + what);
  }
  [[noreturn]] void fail_file(const std::string& what) const { throw Error(path_ + ": " + what); }

  const std::string& path() const { return path_; }
  std::size_t remaining() const { return buf_.size() - pos_; }

  // The next line holding values, split into `tokens`; false at the end of the file.
  bool next(std::vector<std::string_view>& tokens) {
    while (pos_ < buf_.size()) {
      const std::size_t nl = buf_.find('\n', pos_);
      const std::size_t end = nl == std::string::npos ? buf_.size() : nl;
      std::string_view line = std::string_view(buf_).substr(pos_, end - pos_);
      pos_ = nl == std::string::npos ? buf_.size() : nl + 1;
      ++line_;
      line = line.substr(0, line.find('#'));
      tokens.clear();
      for (std::size_t i = 0; i < line.size();) {
        while (i < line.size() && is_space(line[i])) ++i;
        const std::size_t start = i;
        while (i < line.size() && !is_space(line[i])) ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
      }
      if (!tokens.empty()) return true;
    }
    return false;
  }

  std::uint64_t count(std::string_view tok, std::string_view what) const {
    std::uint64_t v = 0;
    if (!parse_integer(tok, v)) fail("expected the " + std::string(what) + ", found " + quote(tok));
    return v;
  }

  std::int64_t integer(std::string_view tok, std::string_view what) const {
    std::int64_t v = 0;
    if (!parse_integer(tok, v)) fail(std::string(what) + ": " + quote(tok) + " is not an integer");
    return v;
  }

  double real(std::string_view tok, std::string_view what) const {
    double v = 0.0;
    if (!parse_real(tok, v)) fail(std::string(what) + ": " + quote(tok) + " is not a number");
    return v;
  }

  // Refuses a declared count that the rest of the file cannot hold before anything is sized by it:
  // every value takes at least a character and a separator.
  void require(std::uint64_t lines, std::uint64_t values_per_line, Noun noun) const {
    if (lines > (remaining() + 1) / (2 * values_per_line))
      fail("the header declares " + plural(lines, noun.one, noun.many) + " of " + std::to_string(values_per_line) +
           " values, but only " + plural(remaining(), "byte") + " remain (truncated file)");
  }

  // After the declared lines: anything more means a count is wrong.
  void expect_end(std::uint64_t declared, Noun noun) {
    std::vector<std::string_view> tokens;
    if (next(tokens))
      fail("more lines than the " + plural(declared, noun.one, noun.many) + " the header declares (found " +
           quote(tokens[0]) + "...)");
  }

  [[noreturn]] void truncated(std::uint64_t read, std::uint64_t declared, Noun noun) const {
    fail_file("unexpected end of file after line " + std::to_string(line_) + ": " + std::to_string(read) + " of the " +
              plural(declared, noun.one, noun.many) + " declared (truncated file)");
  }

 private:
  std::string path_;
  MappedFile file_;
  std::string_view buf_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

struct Nodes {
  std::vector<glm::vec3> positions;
  std::uint64_t attributes = 0;
  std::vector<float> values;  // the attribute asked for, if the file has it
  std::int64_t base = 0;
};

Nodes read_nodes(File& f, std::optional<std::uint64_t> attribute) {
  std::vector<std::string_view> t;
  if (!f.next(t)) f.fail_file("empty file: expected the header '<points> <dimension> <attributes> <boundary markers>'");
  if (t.size() > 4) f.fail("malformed header, expected '<points> <dimension> <attributes> <boundary markers>'");
  const std::uint64_t n = f.count(t[0], "number of points");
  const std::uint64_t dimension = t.size() > 1 ? f.count(t[1], "dimension") : 3;
  Nodes nodes;
  nodes.attributes = t.size() > 2 ? f.count(t[2], "number of attributes") : 0;
  const std::uint64_t markers = t.size() > 3 ? f.count(t[3], "boundary marker flag") : 0;
  if (dimension != 3) f.fail("dimension " + std::to_string(dimension) + " is not supported (only 3)");
  if (markers > 1) f.fail("the boundary marker flag is " + std::to_string(markers) + ", not 0 or 1");
  if (nodes.attributes > (f.remaining() + 1) / 2) f.fail("the header declares more attributes than the file can hold");
  const std::uint64_t per_line = 4 + nodes.attributes + markers;
  f.require(n, per_line, kPoint);
  if (n > std::numeric_limits<std::uint32_t>::max())
    f.fail(std::to_string(n) + " points is more than 32-bit indices can address");
  const bool keep = attribute && *attribute < nodes.attributes;
  nodes.positions.resize(n);
  if (keep) nodes.values.resize(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    if (!f.next(t)) f.truncated(i, n, kPoint);
    if (t.size() != per_line)
      f.fail("a point line has " + plural(t.size(), "value") + ", expected " + std::to_string(per_line) +
             " (index, x y z, " + plural(nodes.attributes, "attribute") + ", " + plural(markers, "boundary marker") +
             ")");
    const std::int64_t index = f.integer(t[0], "point index");
    if (i == 0) {
      if (index != 0 && index != 1)
        f.fail("the first point is numbered " + std::to_string(index) + " (TetGen numbers from 0 or 1)");
      nodes.base = index;
    } else if (index != nodes.base + static_cast<std::int64_t>(i)) {
      f.fail("point numbered " + std::to_string(index) + ", expected " +
             std::to_string(nodes.base + static_cast<std::int64_t>(i)) + " (points must be numbered consecutively)");
    }
    for (int k = 0; k < 3; ++k)
      nodes.positions[i][k] = to_float(f.real(t[1 + static_cast<std::size_t>(k)], "coordinate"));
    for (std::uint64_t a = 0; a < nodes.attributes; ++a) {
      const double v = f.real(t[4 + a], "attribute");
      if (keep && a == *attribute) nodes.values[i] = to_float(v);
    }
    if (markers) f.integer(t[4 + nodes.attributes], "boundary marker");
  }
  f.expect_end(n, kPoint);
  return nodes;
}

struct Elements {
  std::vector<glm::uvec4> tets;
  std::uint64_t nodes_per_tet = 4;
  std::uint64_t attributes = 0;
  std::vector<float> values;  // the region attribute asked for, if the file has it
};

Elements read_elements(File& f, const Nodes& nodes, std::optional<std::uint64_t> attribute) {
  std::vector<std::string_view> t;
  if (!f.next(t)) f.fail_file("empty file: expected the header '<tetrahedra> <nodes per tetrahedron> <attributes>'");
  if (t.size() > 3) f.fail("malformed header, expected '<tetrahedra> <nodes per tetrahedron> <attributes>'");
  const std::uint64_t n = f.count(t[0], "number of tetrahedra");
  Elements e;
  e.nodes_per_tet = t.size() > 1 ? f.count(t[1], "number of nodes per tetrahedron") : 4;
  e.attributes = t.size() > 2 ? f.count(t[2], "number of attributes") : 0;
  if (e.nodes_per_tet != 4 && e.nodes_per_tet != 10)
    f.fail(std::to_string(e.nodes_per_tet) +
           " nodes per tetrahedron is not supported (only 4, or 10 for second order)");
  if (e.attributes > (f.remaining() + 1) / 2) f.fail("the header declares more attributes than the file can hold");
  const std::uint64_t per_line = 1 + e.nodes_per_tet + e.attributes;
  f.require(n, per_line, kTetrahedron);
  const bool keep = attribute && *attribute < e.attributes;
  e.tets.resize(n);
  if (keep) e.values.resize(n);
  const std::uint64_t points = nodes.positions.size();
  for (std::uint64_t i = 0; i < n; ++i) {
    if (!f.next(t)) f.truncated(i, n, kTetrahedron);
    if (t.size() != per_line)
      f.fail("a tetrahedron line has " + plural(t.size(), "value") + ", expected " + std::to_string(per_line) +
             " (index, " + std::to_string(e.nodes_per_tet) + " nodes, " + plural(e.attributes, "attribute") + ")");
    const std::int64_t index = f.integer(t[0], "tetrahedron index");
    for (std::uint64_t k = 0; k < e.nodes_per_tet; ++k) {
      const std::int64_t node = f.integer(t[1 + k], "node index");
      const std::int64_t local = node - nodes.base;
      if (local < 0 || static_cast<std::uint64_t>(local) >= points)
        f.fail("tetrahedron " + std::to_string(index) + " refers to node " + std::to_string(node) +
               ", but the .node file has " + plural(points, "point") + " numbered from " + std::to_string(nodes.base));
      // Second-order tetrahedra list their corners first.
      if (k < 4) e.tets[i][static_cast<int>(k)] = static_cast<std::uint32_t>(local);
    }
    for (std::uint64_t a = 0; a < e.attributes; ++a) {
      const double v = f.real(t[1 + e.nodes_per_tet + a], "attribute");
      if (keep && a == *attribute) e.values[i] = to_float(v);
    }
  }
  f.expect_end(n, kTetrahedron);
  return e;
}

std::string region_name(std::uint64_t k) { return k == 0 ? "region" : "region" + std::to_string(k); }

// "<prefix><k>" (and for `region`, the bare prefix for k = 0).
std::optional<std::uint64_t> suffix_index(std::string_view name, std::string_view prefix, bool bare) {
  if (!name.starts_with(prefix)) return std::nullopt;
  name.remove_prefix(prefix.size());
  if (name.empty()) return bare ? std::optional<std::uint64_t>(0) : std::nullopt;
  std::uint64_t k = 0;
  if (name.front() == '+' || !parse_integer(name, k)) return std::nullopt;
  return k;
}

}  // namespace

Mesh read_tetgen(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info) {
  const std::string ext = path.extension().string();
  if (ext != ".node" && ext != ".ele")
    throw Error(path.string() + ": not a TetGen file name (expected X.node or X.ele, read as a pair)");
  std::filesystem::path node_path = path, ele_path = path;
  node_path.replace_extension(".node");
  ele_path.replace_extension(".ele");

  // Empty: the first node attribute. Names follow the info listing: attr0, attr1, ... and region.
  std::optional<std::uint64_t> point_attribute, cell_attribute;
  if (options.scalar.empty())
    point_attribute = 0;
  else if (!(point_attribute = suffix_index(options.scalar, "attr", false)))
    cell_attribute = suffix_index(options.scalar, "region", true);

  File node_file(node_path);
  Nodes nodes = read_nodes(node_file, point_attribute);
  File ele_file(ele_path);
  Elements elements = read_elements(ele_file, nodes, cell_attribute);

  std::vector<std::string> available;
  for (std::uint64_t a = 0; a < nodes.attributes; ++a)
    available.push_back("attr" + std::to_string(a) + " (point, 1 component)");
  for (std::uint64_t a = 0; a < elements.attributes; ++a) available.push_back(region_name(a) + " (cell, 1 component)");

  Mesh mesh;
  if (point_attribute && *point_attribute < nodes.attributes) {
    mesh.scalars = std::move(nodes.values);
    mesh.scalar_location = ScalarLocation::point;
    mesh.scalar_name = "attr" + std::to_string(*point_attribute);
  } else if (cell_attribute && *cell_attribute < elements.attributes) {
    mesh.scalars = std::move(elements.values);
    mesh.scalar_location = ScalarLocation::cell;
    mesh.scalar_name = region_name(*cell_attribute);
  } else if (options.scalar.empty()) {
    throw Error(node_path.string() + ": TetGen nodes carry no attribute to render (the header declares none)" +
                (elements.attributes ? "; the .ele region attribute can be chosen as the cell array 'region'" : ""));
  } else {
    std::string list;
    for (const std::string& a : available) list += (list.empty() ? "" : ", ") + a;
    throw Error(node_path.string() + ": no attribute named '" + options.scalar +
                "' (available: " + (list.empty() ? std::string("none") : list) + ")");
  }
  mesh.positions = std::move(nodes.positions);
  mesh.tets = std::move(elements.tets);
  if (info) {
    info->format = "TetGen .node/.ele";
    info->arrays = std::move(available);
    if (elements.nodes_per_tet == 10)
      info->notes.push_back("10-node tetrahedra read by their corners (mid-edge nodes ignored)");
  }
  return mesh;
}

}  // namespace strata
