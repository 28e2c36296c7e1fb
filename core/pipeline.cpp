#include "pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <glm/geometric.hpp>

#include "config.hpp"
#include "device_lists.hpp"
#include "error.hpp"
#include "mesh_source.hpp"
#include "provenance.hpp"
#include "vulkan_context.hpp"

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

Pipeline::Pipeline(const Scene& scene, VulkanContext* vulkan) : scene_(scene), vulkan_(vulkan) {
  const bool needs_vulkan = ProjectorRegistry::instance().find(scene_.projector.name).needs_vulkan ||
                            SorterRegistry::instance().find(scene_.sorter.name).needs_vulkan ||
                            CompositorRegistry::instance().find(scene_.compositor.name).needs_vulkan;
  if (needs_vulkan && !vulkan_) {
    own_vulkan_ = std::make_unique<VulkanContext>(VulkanContext::Options{scene_.device, scene_.validation});
    vulkan_ = own_vulkan_.get();
  }
  mesh_ = load_mesh(scene_.mesh, &mesh_info_);
  mesh_stats_ = compute_stats(mesh_);
  camera_ = make_camera(scene_.camera, scene_.width, scene_.height, mesh_stats_);
  tf_ = std::make_unique<TransferFunction>(scene_transfer_function(scene_, mesh_stats_));
  layout_ = TileLayout(scene_.width, scene_.height, scene_.tiles_x, scene_.tiles_y, 1, scene_.seed);
  projector_ = create_module<Projector>(scene_.projector.name, scene_.projector.params, scene_.projector.where, vulkan_);
  sorter_ = create_module<Sorter>(scene_.sorter.name, scene_.sorter.params, scene_.sorter.where, vulkan_);
  compositor_ = create_module<Compositor>(scene_.compositor.name, scene_.compositor.params, scene_.compositor.where, vulkan_);
  if (vulkan_) device_lists_ = std::make_unique<DeviceLists>(*vulkan_);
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
  if (record_lengths_) {
    r.list_lengths.resize(layout_.pixel_count());
    for (int y = 0; y < layout_.height(); ++y)
      for (int x = 0; x < layout_.width(); ++x)
        r.list_lengths[static_cast<std::size_t>(y) * layout_.width() + x] =
            static_cast<uint32_t>(lists.list_size(layout_.list_index(x, y)));
  }

  const bool sort_on_device = sorter_->residence() == Residence::device;
  const bool composite_on_device = compositor_->residence() == Residence::device;
  uint64_t max_segments = (sort_on_device || composite_on_device) ? DeviceLists::max_segments(*vulkan_) : UINT64_MAX;
  if (scene_.batch_segments) max_segments = std::min(max_segments, scene_.batch_segments);
  std::vector<Batch> batches = plan_batches(lists, max_segments);
  r.batches = batches.size();
  std::vector<glm::vec4> rgba(lists.list_count(), glm::vec4(0.0f));
  auto timed = [](double& phase, auto&& work) {
    const auto t0 = Clock::now();
    work();
    phase += seconds_since(t0);
  };

  // A compositor that sorts its own lists (fused) leaves the sorter idle.
  const bool fused = compositor_->sorts_lists();
  sorter_->begin_frame();
  compositor_->begin_frame(*tf_);
  for (Batch& batch : batches) {
    batch.device = device_lists_.get();
    if (!fused && sort_on_device) {
      timed(r.phases.upload, [&] { device_lists_->upload(batch); });
      timed(r.phases.sort, [&] { sorter_->sort(batch); });
      // The host lists get the sorted order back: a host compositor needs it, and inversions are
      // counted there (that copy, for the statistics alone, is left out of the phases).
      if (composite_on_device) device_lists_->download(batch);
      else timed(r.phases.upload, [&] { device_lists_->download(batch); });
    } else if (!fused) {
      timed(r.phases.sort, [&] { sorter_->sort(batch); });
    }
    if (composite_on_device && !sort_on_device) timed(r.phases.upload, [&] { device_lists_->upload(batch); });
    timed(r.phases.composite, [&] {
      compositor_->composite(batch, std::span<glm::vec4>(rgba.data() + batch.list_begin, batch.list_count()));
    });
  }
  r.stats.inversions = count_inversions(lists);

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
  // A fused compositor sorted the lists itself; the configured sorter did not run.
  rec["modules"]["sorter"]["bypassed"] = compositor_->sorts_lists();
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
  rec[sorter_.name]["inversions"] = f.stats.inversions;
  rec[sorter_.name]["exact"] = sorter_->exact();
  rec[compositor_.name] = compositor_->report();
  rec["image"] = {{"width", scene_.width}, {"height", scene_.height},
                  {"background", {scene_.background.x, scene_.background.y, scene_.background.z}}};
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
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : tf_->points()) points.push_back({p.s, p.r, p.g, p.b, p.tau});
  rec["transfer_function"] = {{"range", {tf_->range_min(), tf_->range_max()}}, {"points", points}};
  rec["tiles"] = {{"layout", {layout_.tiles_x(), layout_.tiles_y()}}, {"batches", f.batches}};
  nlohmann::json prov = provenance();
  prov["vulkan_device"] = vulkan_ ? vulkan_->describe() : nlohmann::json(nullptr);
  prov["seeds"] = {{"render", scene_.seed}, {"mesh", scene_.mesh.generate.empty() ? 0 : scene_.mesh.lattice.seed}};
  rec["provenance"] = prov;
  return rec;
}

}  // namespace strata
