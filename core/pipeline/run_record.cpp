#include "core/pipeline/run_record.hpp"

#include <fstream>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/provenance.hpp"

namespace strata {

nlohmann::json run_record(const RunDescription& run) {
  using json = nlohmann::json;
  const Scene& scene = *run.scene;
  auto module = [](const ModuleRecord& m) {
    return json{{"name", m.name}, {"params", m.params}, {"report", m.report}, {"runs_on", m.runs_on}};
  };
  json rec;
  rec["scene"] = toml_to_json(scene.table);
  rec["modules"] = {{"projector", module(run.projector)}, {"sorter", module(run.sorter)}, {"compositor", module(run.compositor)}};
  // A module the scene left to `auto`: why it was picked (core/auto_modules.hpp).
  const std::pair<const char*, const ModuleChoice*> choices[] = {
      {"projector", &scene.projector}, {"sorter", &scene.sorter}, {"compositor", &scene.compositor}};
  for (const auto& [kind, choice] : choices)
    if (!choice->auto_reason.empty()) rec["modules"][kind]["auto"] = choice->auto_reason;
  // Each module's report in its own entry, so two modules of one name keep both. A sorter a fused
  // compositor bypassed did not run: it says so and reports nothing.
  json& sorter = rec["modules"]["sorter"];
  sorter["bypassed"] = run.sorter_bypassed;
  if (run.sorter_bypassed) {
    sorter.erase("report");
  } else {
    sorter["report"]["inversions"] = run.stats.inversions;
    sorter["report"]["exact"] = run.sorter_exact;
  }
  rec["stats"] = {{"tets", run.stats.tets},
                  {"segments", run.stats.segments},
                  {"covered_pixels", run.stats.covered_pixels},
                  {"longest_list", run.stats.longest_list},
                  {"inversions", run.stats.inversions}};
  rec["phases"] = {{"project", run.phases.project},
                   {"upload", run.phases.upload},
                   {"sort", run.phases.sort},
                   {"composite", run.phases.composite},
                   {"assemble", run.phases.assemble}};
  rec["warmup"] = scene.warmup;
  rec["warmup_s"] = run.warmup_seconds;
  rec["image"] = {{"width", scene.width}, {"height", scene.height},
                  {"background", {scene.background.x, scene.background.y, scene.background.z}}};
  rec["mesh"] = {{"source", scene.mesh.generate.empty() ? scene.mesh.path.string() : scene.mesh.generate},
                 {"format", run.mesh_info.format},
                 {"scalar", run.scalar_name},
                 {"points", run.points ? json(*run.points) : json(nullptr)},
                 {"notes", run.mesh_info.notes}};
  const Camera& c = run.camera;
  rec["camera"] = {{"target", {c.target.x, c.target.y, c.target.z}},
                   {"direction", {c.direction.x, c.direction.y, c.direction.z}},
                   {"up", {c.up.x, c.up.y, c.up.z}},
                   {"height", c.world_height},
                   {"width", c.world_width}};
  json points = json::array();
  for (const auto& p : run.transfer_function->points()) points.push_back({p.s, p.r, p.g, p.b, p.tau});
  rec["transfer_function"] = {{"range", {run.transfer_function->range_min(), run.transfer_function->range_max()}}, {"points", points}};
  rec["tiles"] = {{"layout", {run.tiles_x, run.tiles_y}}, {"batches", run.batches}};
  json prov = provenance();
  prov["vulkan_device"] = run.vulkan_device;
  prov["seeds"] = {{"render", scene.seed}, {"mesh", scene.mesh.generate.empty() ? 0 : scene.mesh.lattice.seed}};
  rec["provenance"] = prov;
  if (!run.work.is_null()) rec["work"] = run.work;
  return rec;
}

nlohmann::json work_record(const VulkanContext& vulkan, const PhaseWork& w) {
  return {{"memory", to_string(vulkan.memory_mode())},
          {"memory_reason", vulkan.memory_reason()},
          {"phases",
           {{"project", w.project.to_json()}, {"upload", w.upload.to_json()}, {"sort", w.sort.to_json()}, {"composite", w.composite.to_json()}}},
          {"statistics_copy", w.statistics_copy.to_json()},
          {"uploads",
           {{"overlapped_batches", w.overlapped_uploads}, {"semaphore_waits", w.upload_waits}, {"transfer_queue", vulkan.transfer().kind}}}};
}

void write_run_outputs(const std::filesystem::path& prefix, const Image& image, const glm::dvec3& background,
                       const nlohmann::json& record) {
  if (prefix.has_parent_path()) std::filesystem::create_directories(prefix.parent_path());
  const std::string p = prefix.string();
  write_exr(p + ".exr", image);
  write_png(p + ".png", image, background);
  std::ofstream out(p + ".json");
  out << record.dump(2) << "\n";
  if (!out) throw Error(p + ".json: cannot write");
}

}  // namespace strata
