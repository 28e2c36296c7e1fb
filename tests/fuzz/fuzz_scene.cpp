// libFuzzer target for scene files: the input becomes a .toml file and goes through load_scene with a
// few --set overrides, as `strata render` would. Only strata::Error may come out.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "core/error.hpp"
#include "core/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/dev/shm/strata_fuzz_scene_" + std::to_string(getpid()) + ".toml";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    strata::load_scene(path);
  } catch (const strata::Error&) {
  }
  try {
    strata::load_scene(path, {"image.width=33", "render.sorter.name=radix", "camera.direction=[1, 0, 0]"});
  } catch (const strata::Error&) {
  }
  return 0;
}
