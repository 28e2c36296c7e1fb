#include "pipeline.hpp"

#include <chrono>
#include <cmath>

#include <glm/geometric.hpp>

#include "config.hpp"
#include "error.hpp"
#include "mesh_source.hpp"
#include "provenance.hpp"

namespace strata {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

TransferFunction scene_transfer_function(const Scene& scene, const MeshStats& stats) {
  const double lo = scene.tf_range ? (*scene.tf_range)[0] : stats.scalar_min;
  const double hi = scene.tf_range ? (*scene.tf_range)[1] : stats.scalar_max;
  if (scene.tf_points) return TransferFunction(*scene.tf_points, lo, hi);
  auto points = TransferFunction::default_points();
  const double diagonal = glm::length(stats.bounds_max - stats.bounds_min);
  const double scale = diagonal > 0.0 ? 2.0 * std::sqrt(3.0) / diagonal : 1.0;
  for (auto& p : points) p.tau *= scale;
  return TransferFunction(points, lo, hi);
}

Pipeline::Pipeline(const Scene& scene) : scene_(scene) {
  mesh_ = load_mesh(scene_.mesh, &mesh_info_);
  mesh_stats_ = compute_stats(mesh_);
  camera_ = make_camera(scene_.camera, scene_.width, scene_.height, mesh_stats_);
  tf_ = std::make_unique<TransferFunction>(scene_transfer_function(scene_, mesh_stats_));
  layout_ = TileLayout(scene_.width, scene_.height, scene_.tiles_x, scene_.tiles_y, 1, scene_.seed);
  projector_ = create_module<Projector>(scene_.projector.name, scene_.projector.params, scene_.projector.where, nullptr);
  sorter_ = create_module<Sorter>(scene_.sorter.name, scene_.sorter.params, scene_.sorter.where, nullptr);
  compositor_ = create_module<Compositor>(scene_.compositor.name, scene_.compositor.params, scene_.compositor.where, nullptr);
}

Pipeline::~Pipeline() = default;

FrameResult Pipeline::render() { return render(scene_.warmup); }

FrameResult Pipeline::render(int warmup) {
  const auto start = Clock::now();
  for (int i = 0; i < warmup; ++i) render_frame();
  const double warm = seconds_since(start);
  FrameResult r = render_frame();
  r.warmup_seconds = warm;
  return r;
}

FrameResult Pipeline::render_frame() {
  FrameResult r;
  auto t = Clock::now();
  SegmentLists lists = projector_->project(mesh_, camera_, layout_);
  r.phases.project = seconds_since(t);

  const ListStats ls = list_stats(lists);
  r.stats.tets = mesh_.tets.size();
  r.stats.segments = ls.segments;
  r.stats.covered_pixels = ls.covered_pixels;
  r.stats.longest_list = ls.longest_list;

  // Host modules take the whole frame as one batch; device modules will split it to fit their limits.
  Batch batch{&lists, 0, layout_.tile_count(), 0, lists.list_count(), 0, lists.segments.size()};
  std::vector<glm::vec4> rgba(lists.list_count(), glm::vec4(0.0f));

  sorter_->begin_frame();
  t = Clock::now();
  sorter_->sort(batch);
  r.phases.sort = seconds_since(t);
  r.stats.inversions = count_inversions(lists);

  compositor_->begin_frame(*tf_);
  t = Clock::now();
  compositor_->composite(batch, rgba);
  r.phases.composite = seconds_since(t);

  t = Clock::now();
  r.image = Image(layout_.width(), layout_.height());
  for (int tile = 0; tile < layout_.tile_count(); ++tile) {
    const TileRect rect = layout_.tile(tile);
    std::size_t k = layout_.tile_begin(tile);
    for (int y = rect.y0; y < rect.y1; ++y)
      for (int x = rect.x0; x < rect.x1; ++x) r.image.at(x, y) = rgba[k++];
  }
  r.phases.assemble = seconds_since(t);
  return r;
}

nlohmann::json Pipeline::run_record(const FrameResult& f) const {
  auto module = [](const auto& m) {
    nlohmann::json j = m.params.to_json();
    return nlohmann::json{{"name", m.name}, {"params", j}};
  };
  nlohmann::json rec;
  rec["scene"] = toml_to_json(scene_.table);
  rec["modules"] = {{"projector", module(projector_)}, {"sorter", module(sorter_)}, {"compositor", module(compositor_)}};
  rec["stats"] = {{"tets", f.stats.tets},
                  {"segments", f.stats.segments},
                  {"covered_pixels", f.stats.covered_pixels},
                  {"longest_list", f.stats.longest_list},
                  {"inversions", f.stats.inversions}};
  rec["phases"] = {{"project", f.phases.project},
                   {"upload", f.phases.upload},
                   {"sort", f.phases.sort},
                   {"composite", f.phases.composite},
                   {"assemble", f.phases.assemble}};
  rec["warmup"] = scene_.warmup;
  rec["warmup_s"] = f.warmup_seconds;
  rec[projector_.name] = projector_->report();
  rec[sorter_.name] = sorter_->report();
  rec[compositor_.name] = compositor_->report();
  rec["mesh"] = {{"source", scene_.mesh.generate.empty() ? scene_.mesh.path.string() : scene_.mesh.generate},
                 {"format", mesh_info_.format},
                 {"scalar", mesh_.scalar_name},
                 {"points", mesh_stats_.points},
                 {"notes", mesh_info_.notes}};
  rec["camera"] = {{"target", {camera_.target.x, camera_.target.y, camera_.target.z}},
                   {"direction", {camera_.direction.x, camera_.direction.y, camera_.direction.z}},
                   {"up", {camera_.up.x, camera_.up.y, camera_.up.z}},
                   {"height", camera_.world_height},
                   {"width", camera_.world_width}};
  rec["transfer_function"] = {{"range", {tf_->range_min(), tf_->range_max()}}};
  nlohmann::json prov = provenance();
  prov["vulkan_device"] = nullptr;
  prov["seeds"] = {{"render", scene_.seed}, {"mesh", scene_.mesh.generate.empty() ? 0 : scene_.mesh.lattice.seed}};
  rec["provenance"] = prov;
  return rec;
}

}  // namespace strata
