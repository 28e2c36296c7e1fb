#include "mesh_reader.hpp"

#include <fstream>

#include "error.hpp"

namespace strata {

namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool starts_with_vtk_header(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  return line.rfind("# vtk DataFile", 0) == 0;
}

}  // namespace

Mesh read_mesh(const std::filesystem::path& path, const MeshReadOptions& options, MeshFileInfo* info) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(path.string() + ": no such mesh file");
  MeshFileInfo local;
  MeshFileInfo& out = info ? *info : local;
  const std::string ext = lower(path.extension().string());
  Mesh mesh;
  if (ext == ".vtk" || starts_with_vtk_header(path))
    mesh = read_vtk_legacy(path, options, &out);
  else
    throw Error(path.string() + ": unknown mesh format (supported: VTK legacy .vtk)");
  ValidationReport v = validate_mesh(mesh, path.string());
  if (v.zero_volume_removed)
    out.notes.push_back(std::to_string(v.zero_volume_removed) + " zero-volume cells skipped");
  if (v.reoriented) out.notes.push_back(std::to_string(v.reoriented) + " inverted cells re-oriented");
  return mesh;
}

}  // namespace strata
