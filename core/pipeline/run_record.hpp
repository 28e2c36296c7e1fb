#pragma once
#include <cstddef>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/pipeline/image_stage.hpp"
#include "core/scene.hpp"
#include "core/tile_layout.hpp"
#include "core/transfer_function.hpp"

namespace strata {

struct FrameStats {
  std::size_t tets = 0, segments = 0, covered_pixels = 0, longest_list = 0, inversions = 0;
};

// One module as a run record names it: every parameter's value (defaults included), where it ran
// ("host" or "device"; a like-for-like comparison compares modules that ran in the same place) and its
// report.
struct ModuleRecord {
  std::string name;
  nlohmann::json params;
  nlohmann::json report;
  std::string runs_on = "host";
};
template <class Module>
ModuleRecord module_record(const ModuleInstance<Module>& m) {
  ModuleRecord r{m.name, m.params.to_json(), m->report()};
  if constexpr (requires { m->residence(); }) r.runs_on = m->residence() == Residence::device ? "device" : "host";
  if constexpr (requires { m->on_device(); }) r.runs_on = m->on_device() ? "device" : "host";
  return r;
}

// What a run record describes (DESIGN.md "Run record"), gathered by the single-process pipeline or by
// the MPI pipeline's compositor 0; run_record() writes every run's record from it, so the two agree.
struct RunDescription {
  const Scene* scene = nullptr;
  ModuleRecord projector, sorter, compositor;
  bool sorter_bypassed = false;  // a fused compositor sorted the lists itself
  bool sorter_exact = true;
  FrameStats stats;
  PhaseTimes phases;
  double warmup_seconds = 0.0;
  std::size_t batches = 0;
  MeshFileInfo mesh_info;
  std::string scalar_name;
  std::optional<std::size_t> points;  // unknown where no rank holds the whole mesh
  Camera camera;
  const TransferFunction* transfer_function = nullptr;
  int tiles_x = 1, tiles_y = 1;
  nlohmann::json vulkan_device;  // null without Vulkan
  nlohmann::json work;           // work_record's, for a run that used Vulkan; null otherwise
};

// DESIGN.md's `work`: the memory mode and why, and per phase the device's counters (work_counters.hpp).
nlohmann::json work_record(const VulkanContext& vulkan, const PhaseWork& work);

nlohmann::json run_record(const RunDescription& run);

// Writes PREFIX.exr, PREFIX.png and PREFIX.json (DESIGN.md "Run record"), creating PREFIX's folder.
void write_run_outputs(const std::filesystem::path& prefix, const Image& image, const glm::dvec3& background,
                       const nlohmann::json& record);

}  // namespace strata
