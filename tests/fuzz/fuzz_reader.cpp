// libFuzzer target for one mesh format (STRATA_FUZZ_EXT: ".vtk", ".vtu", ".msh" or ".node"): the input
// becomes a file and goes through read_mesh, as a user's file would. Only strata::Error may come out;
// any other exception, a crash, a sanitizer report, a hang or a huge allocation is a finding.
// For TetGen the input is the .node file, then, after a line "@@ele", the .ele file.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/mesh/mesh_reader.hpp"

namespace {

const std::string& base_path() {
  static const std::string path = "/dev/shm/strata_fuzz_" + std::to_string(getpid());
  return path;
}

void write(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::string ext = STRATA_FUZZ_EXT;
  const std::string path = base_path() + ext;
  if (ext == ".node") {
    constexpr std::string_view kMarker = "\n@@ele\n";
    const std::size_t at = input.find(kMarker);
    write(path, input.substr(0, at));
    write(base_path() + ".ele", at == std::string_view::npos ? std::string_view() : input.substr(at + kMarker.size()));
  } else {
    write(path, input);
  }
  try {
    strata::MeshFileInfo info;
    strata::read_mesh(path, {}, &info);
  } catch (const strata::Error&) {
  }
  return 0;
}
