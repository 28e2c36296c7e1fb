#include "core/pipeline/image_stage.hpp"

#include <algorithm>
#include <chrono>

#include "core/memory.hpp"
#include "core/projector.hpp"
#include "core/vulkan/device_lists.hpp"
#include "core/vulkan/list_inversions.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

namespace {
using Clock = std::chrono::steady_clock;

// Each step's wall seconds into its phase, and the device's work (counters before and after) into the
// phase's work.
struct PhaseClock {
  VulkanContext* vulkan;
  void counted(WorkCounters& phase_work, auto&& step) const {
    const WorkCounters w0 = vulkan ? vulkan->work() : WorkCounters{};
    step();
    if (vulkan) phase_work += vulkan->work() - w0;
  }
  void timed(double& phase, WorkCounters& phase_work, auto&& step) const {
    const auto t0 = Clock::now();
    counted(phase_work, step);
    phase += std::chrono::duration<double>(Clock::now() - t0).count();
  }
};
}  // namespace

VulkanContext::Options vulkan_options(const Scene& scene) {
  VulkanContext::Options o;
  o.device = scene.device;
  o.validation = scene.validation;
  o.fill_new_buffers = scene.validation;
  o.memory = scene.memory;
  o.budget_bytes = scene.device_budget_mib << 20;
  o.lose_device_after = scene.lose_device_after;
  return o;
}

bool scene_needs_vulkan(const Scene& scene) {
  return ProjectorRegistry::instance().find(scene.projector.name).needs_vulkan ||
         SorterRegistry::instance().find(scene.sorter.name).needs_vulkan ||
         CompositorRegistry::instance().find(scene.compositor.name).needs_vulkan;
}

ImageStage::ImageStage(const Scene& scene, VulkanContext* vulkan) : scene_(scene), vulkan_(vulkan) {
  sorter_ = create_module<Sorter>(scene.sorter.name, scene.sorter.params, scene.sorter.where, vulkan);
  compositor_ = create_module<Compositor>(scene.compositor.name, scene.compositor.params, scene.compositor.where, vulkan);
  if (vulkan) device_lists_ = std::make_unique<DeviceLists>(*vulkan);
}

ImageStage::~ImageStage() = default;

std::vector<glm::vec4> ImageStage::run(SegmentLists& lists, const TransferFunction& tf, PhaseTimes& phases, std::size_t& batch_count,
                                       PhaseWork* work, const ListGather* gather) {
  const bool sort_on_device = sorter_->residence() == Residence::device;
  const bool composite_on_device = compositor_->residence() == Residence::device;
  // A compositor that sorts its own lists (fused) leaves the sorter idle.
  const bool fused = compositor_->sorts_lists();
  // Gathered segments go where the batch is first read: the device's upload when the device sorts it, a
  // fused compositor or a host sorter that gathers as it loads each list; else a host pass before the sorter.
  const bool gather_in_module = gather && (fused ? compositor_->gathers_lists() : sort_on_device || sorter_->gathers_lists());
  std::vector<glm::vec4> rgba;
  const uint64_t capacity = (sort_on_device || composite_on_device)
                                ? device_capacity(DeviceLists::max_segments(*vulkan_), lists.list_count(), false)
                                : UINT64_MAX;
  std::vector<Batch> batches = plan(lists, capacity, batch_count, rgba);
  // A frame of several batches uploads the next while the device sorts and composites this one, each in
  // a set of lists of its own, so each batch gets half of what the device could hold.
  const bool overlap = scene_.overlap_uploads.value_or(vulkan_ && vulkan_->properties().deviceType != VK_PHYSICAL_DEVICE_TYPE_CPU) &&
                       !fused && sort_on_device && batches.size() > 1 &&
                       (vulkan_->memory_mode() == MemoryMode::mapped || vulkan_->timeline_semaphores());
  if (overlap && std::any_of(batches.begin(), batches.end(), [&](const Batch& b) { return b.segment_count() > capacity / 2; }))
    batches = plan(lists, std::max<uint64_t>(1, capacity / 2), batch_count, rgba);
  if (overlap && !next_lists_) next_lists_ = std::make_unique<DeviceLists>(*vulkan_);
  if (overlap && !uploader_) uploader_ = std::make_unique<AsyncUpload>(*vulkan_);
  // An upload still running when the frame ends in an error must not outlive the batches it reads.
  struct Abandon {
    AsyncUpload* upload;
    ~Abandon() {
      if (upload) upload->abandon();
    }
  } abandon_on_exit{overlap ? uploader_.get() : nullptr};
  for (std::size_t i = 0; i < batches.size(); ++i) batches[i].device = overlap && i % 2 ? next_lists_.get() : device_lists_.get();
  PhaseWork local;
  PhaseWork& pw = work ? *work : local;
  const PhaseClock clock{vulkan_};
  auto counted = [&](WorkCounters& w, auto&& step) { clock.counted(w, step); };
  auto timed = [&](double& phase, WorkCounters& w, auto&& step) { clock.timed(phase, w, step); };
  const uint64_t waits_before = vulkan_ ? vulkan_->semaphore_waits() : 0;
  sorter_->begin_frame();
  compositor_->begin_frame(tf);
  for (std::size_t i = 0; i < batches.size(); ++i) {
    Batch& batch = batches[i];
    if (gather_in_module) {
      batch.gather = gather;
    } else if (gather) {
      const auto t0 = Clock::now();
      gather->gather(batch.segment_begin, batch.segment_count(), lists.segments.data() + batch.segment_begin);
      phases.build += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    if (!fused && sort_on_device) {
      // With overlap, `upload` is the time the frame waited on an upload: the first batch's, and what is
      // left of each later one's when the device is done with the batch before it.
      timed(phases.upload, pw.upload, [&] { i > 0 && overlap ? uploader_->finish() : batch.device->upload(batch); });
      if (overlap && i + 1 < batches.size()) {
        Batch& next = batches[i + 1];
        if (gather_in_module) next.gather = gather;
        uploader_->start(*next.device, next);
        ++pw.overlapped_uploads;
      }
      timed(phases.sort, pw.sort, [&] { sorter_->sort(batch); });
      // The host lists get the sorted order back: a host compositor needs it, and inversions are
      // counted there (that copy, for the statistics alone, is left out of the phases).
      if (composite_on_device) counted(pw.statistics_copy, [&] { batch.device->download(batch); });
      else timed(phases.upload, pw.upload, [&] { batch.device->download(batch); });
      batch.gather = nullptr;  // the host lists hold the batch now, sorted
    } else if (!fused) {
      timed(phases.sort, pw.sort, [&] { sorter_->sort(batch); });
      batch.gather = nullptr;  // a sorter that gathers has put the batch in the host lists
    }
    if (composite_on_device && !sort_on_device) timed(phases.upload, pw.upload, [&] { batch.device->upload(batch); });
    timed(phases.composite, pw.composite, [&] {
      compositor_->composite(batch, std::span<glm::vec4>(rgba.data() + batch.list_begin, batch.list_count()));
    });
  }
  if (vulkan_) pw.upload_waits += vulkan_->semaphore_waits() - waits_before;
  return rgba;
}

std::vector<Batch> ImageStage::plan(SegmentLists& lists, uint64_t max_segments, std::size_t& batch_count,
                                    std::vector<glm::vec4>& rgba) {
  return plan(lists.layout, [&](uint64_t max) { return plan_batches(lists, max); }, max_segments, batch_count, rgba);
}

template <class Planner>
std::vector<Batch> ImageStage::plan(const TileLayout& layout, Planner planner, uint64_t max_segments, std::size_t& batch_count,
                                    std::vector<glm::vec4>& rgba) {
  if (scene_.batch_segments) max_segments = std::min(max_segments, scene_.batch_segments);
  std::vector<Batch> batches = planner(max_segments);
  batch_count = batches.size();
  if (rgba.empty()) rgba = std::move(spare_rgba_);
  rgba.clear();
  size_buffer(rgba, layout.pixel_count(), "the composited colours of " + frame_name(layout.width(), layout.height()), glm::vec4(0.0f));
  return batches;
}

uint64_t ImageStage::device_capacity(uint64_t now, std::size_t list_count, bool whole_device) {
  if (capacity_.segments == 0 || capacity_.list_count != list_count || capacity_.whole_device != whole_device)
    capacity_ = {list_count, whole_device, now};
  return capacity_.segments;
}

bool ImageStage::whole_frame_on_device(Projector& projector) const {
  return projector.on_device() && sorter_->residence() == Residence::device && compositor_->residence() == Residence::device &&
         !compositor_->sorts_lists();
}

std::vector<glm::vec4> ImageStage::render_on_device(DeviceProjection& projection, const Mesh& mesh, const Camera& camera,
                                                    const TileLayout& layout, SegmentLists& lists, const TransferFunction& tf,
                                                    PhaseTimes& phases, std::size_t& batch_count, PhaseWork& work, DeviceFrameStats& frame,
                                                    bool list_sizes_wanted) {
  const PhaseClock clock{vulkan_};
  sorter_->begin_frame();
  compositor_->begin_frame(tf);
  // The frame counted on the device; its list sizes come back only for a module that reads them on the
  // host, and then size `lists` (the frame's offsets); else the batches are planned from its rows alone.
  const DeviceFrameShape* shape = nullptr;
  clock.timed(phases.project, work.project, [&] {
    shape = &projection.count(mesh, camera, layout, sorter_->reads_arrival_order());
    const std::size_t longest = shape->stats.longest_list;
    frame.list_sizes_read = list_sizes_wanted || sorter_->reads_list_sizes(longest) || compositor_->reads_list_sizes(longest);
    if (frame.list_sizes_read) {
      SegmentLists fresh;
      fresh.allocate_offsets(layout, projection.list_sizes(), std::move(lists), 0);
      lists = std::move(fresh);
    } else {
      lists.layout = layout;
      lists.offsets.clear();
    }
  });
  frame.stats = shape->stats;
  const uint64_t capacity =
      device_capacity(std::min(DeviceLists::max_segments(*vulkan_), projection.max_batch_segments()), layout.pixel_count(), true);
  std::vector<glm::vec4> rgba;
  std::vector<Batch> batches =
      frame.list_sizes_read
          ? plan(lists, capacity, batch_count, rgba)
          : plan(layout, [&](uint64_t max) { return plan_batches(layout, shape->row_starts, max); }, capacity, batch_count, rgba);
  if (!inversions_) inversions_ = std::make_unique<ListInversions>(*vulkan_);
  frame.inversions = 0;
  for (Batch& batch : batches) {
    batch.device = device_lists_.get();
    batch.longest_list = shape->stats.longest_list;
    if (!batch.lists)
      batch.row_longest = std::span(shape->row_longest).subspan(static_cast<std::size_t>(batch.rows.data() - layout.rows().data()),
                                                               batch.rows.size());
    clock.timed(phases.project, work.project, [&] {
      device_lists_->reserve(batch);
      projection.fill(batch, *device_lists_);
    });
    clock.timed(phases.sort, work.sort, [&] { sorter_->sort(batch); });
    clock.counted(work.statistics_copy, [&] { frame.inversions += inversions_->count(*device_lists_); });
    clock.timed(phases.composite, work.composite, [&] {
      compositor_->composite(batch, std::span<glm::vec4>(rgba.data() + batch.list_begin, batch.list_count()));
    });
  }
  return rgba;
}

void assemble_image(const TileLayout& layout, const std::vector<glm::vec4>& rgba, Image& image) {
  if (image.width != layout.width() || image.height != layout.height() || image.pixels.size() != layout.pixel_count())
    image = Image(layout.width(), layout.height());
  for (int tile = 0; tile < layout.tile_count(); ++tile) {
    const TileRect rect = layout.tile(tile);
    std::size_t k = layout.tile_begin(tile);
    for (int y = rect.y0; y < rect.y1; ++y)
      for (int x = rect.x0; x < rect.x1; ++x) image.at(x, y) = rgba[k++];
  }
}

Image assemble_image(const TileLayout& layout, const std::vector<glm::vec4>& rgba) {
  Image image;
  assemble_image(layout, rgba, image);
  return image;
}

}  // namespace strata
