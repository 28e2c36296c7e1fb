#include "core/pipeline/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include <glm/geometric.hpp>

#include "core/error.hpp"
#include "core/memory.hpp"
#include "core/mesh/mesh_source.hpp"
#include "core/vulkan/vulkan_context.hpp"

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
  attach_vulkan();
  mesh_ = std::make_shared<const Mesh>(load_mesh(scene_.mesh, &mesh_info_));
  init();
}

Pipeline::Pipeline(const Scene& scene, VulkanContext* vulkan, std::shared_ptr<const Mesh> mesh, const MeshFileInfo& info)
    : scene_(scene), vulkan_(vulkan), mesh_(std::move(mesh)), mesh_info_(info) {
  attach_vulkan();
  init();
}

void Pipeline::attach_vulkan() {
  if (scene_needs_vulkan(scene_) && !vulkan_) {
    own_vulkan_ = std::make_unique<VulkanContext>(vulkan_options(scene_));
    vulkan_ = own_vulkan_.get();
  }
  if (vulkan_ && scene_.memory != "auto" && scene_.memory != to_string(vulkan_->memory_mode()))
    throw Error("render.memory = \"" + scene_.memory + "\", but the Vulkan context this pipeline shares runs " +
                to_string(vulkan_->memory_mode()) + " memory");
}

void Pipeline::set_camera(const CameraConfig& camera) { camera_ = make_camera(camera, scene_.width, scene_.height, mesh_stats_); }

void Pipeline::set_transfer_function(const TransferFunction& tf) { tf_ = std::make_unique<TransferFunction>(tf); }

void Pipeline::init() {
  mesh_stats_ = compute_stats(*mesh_, false);
  camera_ = make_camera(scene_.camera, scene_.width, scene_.height, mesh_stats_);
  tf_ = std::make_unique<TransferFunction>(scene_transfer_function(scene_, mesh_stats_));
  layout_ = TileLayout(scene_.width, scene_.height, scene_.tiles_x, scene_.tiles_y, 1, scene_.seed);
  projector_ = create_module<Projector>(scene_.projector.name, scene_.projector.params, scene_.projector.where, vulkan_);
  stage_ = std::make_unique<ImageStage>(scene_, vulkan_);
}

Pipeline::~Pipeline() = default;

FrameResult Pipeline::render() { return render(scene_.warmup); }

FrameResult Pipeline::render(int warmup) {
  const auto start = Clock::now();
  for (int i = 0; i < warmup; ++i) recycle(std::move(render_frame().image));
  const double warm = seconds_since(start);
  FrameResult r = render_frame();
  r.warmup_seconds = warm;
  return r;
}

void Pipeline::record_lists(const ListStats& ls, const SegmentLists* lists, FrameResult& r) const {
  r.stats.tets = mesh_->tets.size();
  r.stats.segments = ls.segments;
  r.stats.covered_pixels = ls.covered_pixels;
  r.stats.longest_list = ls.longest_list;
  if (record_lengths_ && lists) {
    size_buffer(r.list_lengths, layout_.pixel_count(), "the list lengths of " + frame_name(layout_.width(), layout_.height()));
    for (int y = 0; y < layout_.height(); ++y)
      for (int x = 0; x < layout_.width(); ++x)
        r.list_lengths[static_cast<std::size_t>(y) * layout_.width() + x] =
            static_cast<uint32_t>(lists->list_size(layout_.list_index(x, y)));
  }
}

FrameResult Pipeline::render_frame() {
  FrameResult r;
  auto t = Clock::now();
  std::vector<glm::vec4> rgba;
  if (stage_->whole_frame_on_device(*projector_.impl)) {
    DeviceFrameStats frame;
    rgba = stage_->render_on_device(*projector_->on_device(), *mesh_, camera_, layout_, device_lists_, *tf_, r.phases, r.batches, r.work,
                                    frame, record_lengths_);
    record_lists(frame.stats, record_lengths_ ? &device_lists_ : nullptr, r);
    r.stats.inversions = frame.inversions;
    r.lists = std::string("on the device: projected, sorted and composited there, batch by batch; ") +
              (frame.list_sizes_read ? "the list sizes came back for the host to plan by" : "only the rows' sizes came back");
  } else {
    const WorkCounters w0 = vulkan_ ? vulkan_->work() : WorkCounters{};
    SegmentLists lists = projector_->project(*mesh_, camera_, layout_);
    if (vulkan_) r.work.project += vulkan_->work() - w0;
    r.phases.project = seconds_since(t);
    record_lists(list_stats(lists), &lists, r);
    rgba = stage_->run(lists, *tf_, r.phases, r.batches, &r.work);
    r.stats.inversions = count_inversions(lists);
    if (projector_->on_device())
      r.lists = std::string("downloaded from the device after projection: the ") +
                (stage_->sorter()->residence() == Residence::host && !stage_->compositor()->sorts_lists() ? "sorter" : "compositor") +
                " runs on the host";
    projector_->recycle(std::move(lists));
  }

  t = Clock::now();
  r.image = std::exchange(spare_image_, Image());
  assemble_image(layout_, rgba, r.image);
  stage_->recycle(std::move(rgba));
  r.phases.assemble = seconds_since(t);
  return r;
}

nlohmann::json Pipeline::run_record(const FrameResult& f) const {
  RunDescription run;
  run.scene = &scene_;
  run.projector = module_record(projector_);
  run.sorter = module_record(stage_->sorter());
  run.compositor = module_record(stage_->compositor());
  run.sorter_bypassed = stage_->compositor()->sorts_lists();
  run.sorter_exact = stage_->sorter()->exact();
  run.stats = f.stats;
  run.phases = f.phases;
  run.warmup_seconds = f.warmup_seconds;
  run.batches = f.batches;
  run.mesh_info = mesh_info_;
  run.scalar_name = mesh_->scalar_name;
  run.points = mesh_stats_.points;
  run.camera = camera_;
  run.transfer_function = tf_.get();
  run.tiles_x = layout_.tiles_x(), run.tiles_y = layout_.tiles_y();
  run.vulkan_device = vulkan_ ? vulkan_->describe() : nlohmann::json(nullptr);
  if (vulkan_) {
    run.work = work_record(*vulkan_, f.work);
    if (!f.lists.empty()) run.work["lists"] = f.lists;
  }
  return strata::run_record(run);
}

}  // namespace strata
