#include "core/distributed/mesh_partition.hpp"

#include <algorithm>
#include <numeric>

#include "core/error.hpp"
#include "core/mesh/lattice_generator.hpp"
#include "core/mesh/mesh_source.hpp"

namespace strata {

namespace {

uint64_t hash_cell(uint64_t seed, uint64_t cell) {
  uint64_t x = seed * 0x9e3779b97f4a7c15ull + cell;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

Partition parse_partition(const std::string& name) {
  if (name == "contiguous") return Partition::contiguous;
  if (name == "random") return Partition::random;
  if (name == "spatial") return Partition::spatial;
  throw Error("parallel.partition = \"" + name + "\" is unknown (valid: contiguous, random, spatial)");
}

const char* to_string(Partition p) {
  return p == Partition::contiguous ? "contiguous" : p == Partition::random ? "random" : "spatial";
}

Mesh extract_cells(const Mesh& mesh, const std::vector<uint32_t>& cells) {
  Mesh out;
  out.scalar_name = mesh.scalar_name;
  out.scalar_location = mesh.scalar_location;
  std::vector<uint32_t> local(mesh.positions.size(), UINT32_MAX);
  auto point = [&](uint32_t g) {
    if (local[g] == UINT32_MAX) {
      local[g] = static_cast<uint32_t>(out.positions.size());
      out.positions.push_back(mesh.positions[g]);
      if (mesh.scalar_location == ScalarLocation::point) out.scalars.push_back(mesh.scalars[g]);
    }
    return local[g];
  };
  out.tets.reserve(cells.size());
  for (uint32_t c : cells) {
    const glm::uvec4 t = mesh.tets[c];
    out.tets.emplace_back(point(t.x), point(t.y), point(t.z), point(t.w));
    if (mesh.scalar_location == ScalarLocation::cell) out.scalars.push_back(mesh.scalars[c]);
  }
  return out;
}

Mesh load_mesh_part(const MeshSource& source, Partition partition, int index, int parts, uint64_t seed, MeshFileInfo* info) {
  if (parts < 1 || index < 0 || index >= parts) throw Error("internal: part " + std::to_string(index) + " of " + std::to_string(parts));
  if (!source.generate.empty()) {
    const LatticeOptions& o = source.lattice;
    const uint64_t total = lattice_cell_count(o);
    const uint64_t c0 = total * index / parts, c1 = total * (index + 1) / parts;
    const int nx = o.cells[0];
    const int i0 = static_cast<int>(int64_t(nx) * index / parts), i1 = static_cast<int>(int64_t(nx) * (index + 1) / parts);
    Mesh m = generate_lattice(o, [&](uint64_t cell, int i, int, int) {
      switch (partition) {
        case Partition::contiguous: return cell >= c0 && cell < c1;
        case Partition::random: return static_cast<int>(hash_cell(seed, cell) % parts) == index;
        case Partition::spatial: return i >= i0 && i < i1;
      }
      return false;
    });
    validate_mesh(m, "generated lattice");
    if (info) {
      info->format = "generated lattice";
      info->arrays = {m.scalar_name + " (point, 1 component)"};
    }
    return m;
  }
  const Mesh full = load_mesh(source, info);
  const std::size_t n = full.tets.size();
  std::vector<uint32_t> cells;
  switch (partition) {
    case Partition::contiguous:
      for (std::size_t c = n * index / parts; c < n * (index + 1) / parts; ++c) cells.push_back(static_cast<uint32_t>(c));
      break;
    case Partition::random:
      for (std::size_t c = 0; c < n; ++c)
        if (static_cast<int>(hash_cell(seed, c) % parts) == index) cells.push_back(static_cast<uint32_t>(c));
      break;
    case Partition::spatial: {
      std::vector<uint32_t> order(n);
      std::iota(order.begin(), order.end(), 0u);
      std::vector<float> x(n);
      for (std::size_t c = 0; c < n; ++c) {
        const glm::uvec4 t = full.tets[c];
        x[c] = full.positions[t.x].x + full.positions[t.y].x + full.positions[t.z].x + full.positions[t.w].x;
      }
      std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return x[a] < x[b]; });
      cells.assign(order.begin() + n * index / parts, order.begin() + n * (index + 1) / parts);
      std::sort(cells.begin(), cells.end());  // a part keeps mesh order, as any part does
      break;
    }
  }
  return extract_cells(full, cells);
}

}  // namespace strata
