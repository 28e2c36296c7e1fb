#include "core/mesh/mesh_reader.hpp"

#include <fstream>

#include "core/error.hpp"

namespace strata {

namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The file's first bytes, for telling formats apart when the extension says nothing.
std::string head(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes(512, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

enum class Format { vtk_legacy, vtu, gmsh, tetgen, unknown };

Format detect(const std::filesystem::path& path) {
  const std::string ext = lower(path.extension().string());
  if (ext == ".vtk") return Format::vtk_legacy;
  if (ext == ".vtu") return Format::vtu;
  if (ext == ".msh") return Format::gmsh;
  if (ext == ".node" || ext == ".ele") return Format::tetgen;
  const std::string h = head(path);
  if (h.rfind("# vtk DataFile", 0) == 0) return Format::vtk_legacy;
  if (h.rfind("$MeshFormat", 0) == 0) return Format::gmsh;
  if (h.find("<VTKFile") != std::string::npos && h.find("UnstructuredGrid") != std::string::npos) return Format::vtu;
  return Format::unknown;
}

}  // namespace

Mesh read_mesh(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(path.string() + ": no such mesh file");
  MeshFileInfo local;
  MeshFileInfo& out = info ? *info : local;
  Mesh mesh;
  switch (detect(path)) {
    case Format::vtk_legacy:
      mesh = read_vtk_legacy(path, options, &out);
      break;
    case Format::vtu:
      mesh = read_vtu(path, options, &out);
      break;
    case Format::gmsh:
      mesh = read_gmsh(path, options, &out);
      break;
    case Format::tetgen:
      mesh = read_tetgen(path, options, &out);
      break;
    case Format::unknown:
      throw Error(path.string() + ": unknown mesh format (supported: VTK legacy .vtk, VTK XML .vtu, Gmsh .msh, "
                                  "TetGen .node/.ele)");
  }
  ValidationReport v = validate_mesh(mesh, path.string());
  if (v.zero_volume_removed)
    out.notes.push_back(std::to_string(v.zero_volume_removed) + " zero-volume cells skipped");
  if (v.reoriented) out.notes.push_back(std::to_string(v.reoriented) + " inverted cells re-oriented");
  return mesh;
}

}  // namespace strata
