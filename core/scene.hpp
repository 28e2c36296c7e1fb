#pragma once
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <toml++/toml.h>

#include "core/camera.hpp"
#include "core/mesh/mesh_source.hpp"
#include "core/transfer_function.hpp"

namespace strata {

struct ModuleChoice {
  std::string name;
  toml::table params;  // every key of the module's table but "name"
  std::string where;   // config location, e.g. "render.sorter"
  std::string auto_reason;  // why `auto` (core/auto_modules.hpp) picked this module; empty when the scene named it
};

// The [parallel] table: the MPI pipeline's roles and frames.
struct ParallelConfig {
  bool present = false;        // the table exists (or --projectors/--compositors was given)
  int projectors = 1, compositors = 1;
  std::string partition = "contiguous";
  int frames = 1;              // frames rendered, the camera orbiting by `orbit` degrees per frame
  double orbit = 0.0;
  int fail_rank = -1;          // testing: make this rank fail at `fail_stage` (load, project, exchange, composite)
  std::string fail_stage = "project";
  // Each rank's Vulkan device where render.device names none: "local_rank" (the rank's index among the
  // ranks on its node that need one, round-robin over the node's devices) or "auto" (every rank its own
  // auto choice).
  std::string device = "local_rank";
  uint64_t part_segments = uint64_t{1} << 26;  // most segments one exchange message carries (1 GiB)
};

// A scene file (DESIGN.md "Scene file") with its [render] table, after --set overrides.
struct Scene {
  toml::table table;  // the resolved TOML, as written into run records
  MeshSource mesh;
  int width = 512, height = 512;
  glm::dvec3 background{0.0};
  CameraConfig camera;
  std::optional<std::array<double, 2>> tf_range;
  std::optional<std::vector<ControlPoint>> tf_points;
  ModuleChoice projector, sorter, compositor;
  int tiles_x = 1, tiles_y = 1;
  int warmup = 1;
  uint64_t seed = 1;  // for the tile shuffle and anything else random in a run
  std::string device = "auto";  // Vulkan device: "auto", an index, or part of its name
  uint64_t batch_segments = 0;  // most segments per batch; 0: as many as the device can bind
  std::string memory = "auto";  // how kernels' buffers meet the host: auto | mapped | staged (core/vulkan/device_memory.hpp)
  uint64_t device_budget_mib = 0;  // most MiB the kernels' device buffers may hold at once; 0: what the heap has
  uint64_t lose_device_after = 0;  // tests: the Nth Vulkan submission reports a lost device; 0: never
  // A device sort's next batch uploads while this one is sorted and composited; unset: on, but for a CPU
  // device (lavapipe), whose own threads the upload's would compete with for the same cores.
  std::optional<bool> overlap_uploads;
  bool validation = false;      // the Vulkan validation layer (on in debug builds and tests)
  ParallelConfig parallel;
};

// Modules for a scene that names none: `auto`, the fastest exact choice for this machine, which parse_scene
// resolves to a registered module (core/auto_modules.hpp); `strata list` says what it picks here and why.
struct RenderDefaults {
  static constexpr const char* projector = "auto";
  static constexpr const char* sorter = "auto";
  static constexpr const char* compositor = "auto";
};

// Reads `file` and applies `overrides` (each "key=value"). A mesh path in the file is relative to the
// file's folder; one given by --set is relative to the working directory. Throws Error on any unknown
// key, wrong type or bad value, naming it. Modules left to `auto` come back resolved.
Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// The same from an in-memory table (tests, generated scenes); `base` anchors relative mesh paths.
Scene parse_scene(toml::table table, const std::filesystem::path& base);

}  // namespace strata
