#pragma once
#include <memory>
#include <vector>

#include <glm/vec4.hpp>

#include "core/compositor.hpp"
#include "core/image.hpp"
#include "core/list_gather.hpp"
#include "core/scene.hpp"
#include "core/sorter.hpp"
#include "core/transfer_function.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata {

class AsyncUpload;
class DeviceLists;
class DeviceProjection;
class ListInversions;
class Projector;

// Wall seconds per phase of one frame (DESIGN.md "Run record"); a phase a configuration lacks is 0.
// `build`: copying the lists out of an MPI compositor's received shares in a host pass (list_gather.hpp),
// which one process has none of; it is a step of the run record's `ranks`, not one of its phases.
struct PhaseTimes {
  double project = 0.0, upload = 0.0, sort = 0.0, composite = 0.0, assemble = 0.0, build = 0.0;
  double total() const { return project + upload + sort + composite + assemble + build; }
};

// The device's work in each phase that has any (DESIGN.md "Run record", `work`), and in what only the
// frame's statistics need (the copy back of sorted lists, or their inversions counted on the device),
// outside every phase, as its time is.
struct PhaseWork {
  WorkCounters project, upload, sort, composite, statistics_copy;
  // Batches whose upload ran beside the device's work on the batch before (render.overlap_uploads).
  uint64_t overlapped_uploads = 0;
  // The device's submissions that waited on those uploads' copies (a timeline semaphore, staged mode).
  uint64_t upload_waits = 0;
};

// A whole-device frame's statistics (ImageStage::render_on_device), counted on the device, and whether its
// list sizes came to the host.
struct DeviceFrameStats {
  ListStats stats;
  uint64_t inversions = 0;
  bool list_sizes_read = false;
};

// Whether any module the scene names needs a Vulkan device.
bool scene_needs_vulkan(const Scene& scene);
// The Vulkan context a scene asks for: its device, validation and memory mode.
VulkanContext::Options vulkan_options(const Scene& scene);

// The paper's image-space stage in one process: the lists of a frame, batch by batch, through the sorter
// and the compositor, moved between host and device as their residences ask.
class ImageStage {
 public:
  ImageStage(const Scene& scene, VulkanContext* vulkan);
  ~ImageStage();

  // One premultiplied RGBA per list of `lists`, in list order; the lists end sorted. Adds to `phases`,
  // and to `work` when the stage has a Vulkan device. With `gather`, the lists' offsets are final but
  // their segments are still to be copied from it, batch by batch, as each batch is first read; the
  // lists end holding them, sorted.
  std::vector<glm::vec4> run(SegmentLists& lists, const TransferFunction& tf, PhaseTimes& phases, std::size_t& batches,
                             PhaseWork* work = nullptr, const ListGather* gather = nullptr);

  // Whether a frame from `projector` can stay on the device from projection to colours: a projector that
  // keeps its lists there, a device sorter and a device compositor that does not sort for itself.
  bool whole_frame_on_device(Projector& projector) const;
  // The whole frame of `mesh` seen by `camera` (whole_frame_on_device()): counted on the device, then each
  // batch projected into the device's lists, sorted and composited there. The list sizes come to the host
  // only where a module reads them there or `list_sizes_wanted`; then `lists` ends holding the frame's
  // offsets (in the memory of the frame before), else its layout and no offsets. The count and the fills
  // are `phases.project` and `work.project`; `frame` gets the frame's statistics, counted on the device.
  std::vector<glm::vec4> render_on_device(DeviceProjection& projection, const Mesh& mesh, const Camera& camera, const TileLayout& layout,
                                          SegmentLists& lists, const TransferFunction& tf, PhaseTimes& phases, std::size_t& batches,
                                          PhaseWork& work, DeviceFrameStats& frame, bool list_sizes_wanted = false);

  // Hands a frame's colours back once they are assembled: the next frame composites into their memory
  // rather than faulting in fresh pages (16 MB at 1024², tens of milliseconds on a virtual machine).
  void recycle(std::vector<glm::vec4>&& rgba) { spare_rgba_ = std::move(rgba); }

  const ModuleInstance<Sorter>& sorter() const { return sorter_; }
  const ModuleInstance<Compositor>& compositor() const { return compositor_; }

 private:
  // The frame's batches of at most `max_segments` (or the scene's batch_segments), and room for its colours
  // (zeros, in the frame before's memory where it was recycled).
  std::vector<Batch> plan(SegmentLists& lists, uint64_t max_segments, std::size_t& batch_count, std::vector<glm::vec4>& rgba);
  // The same, the batches from `planner(max_segments)`.
  template <class Planner>
  std::vector<Batch> plan(const TileLayout& layout, Planner planner, uint64_t max_segments, std::size_t& batch_count,
                          std::vector<glm::vec4>& rgba);
  // The most segments a device batch may hold: what the device has left when a frame of this size first
  // comes (`now`), kept for the frames after it, which find the first frame's batch buffers still held
  // and reuse them; a budgeted run (render.device_budget) would otherwise plan ever smaller batches.
  uint64_t device_capacity(uint64_t now, std::size_t list_count, bool whole_device);

  const Scene& scene_;
  VulkanContext* vulkan_;
  ModuleInstance<Sorter> sorter_;
  ModuleInstance<Compositor> compositor_;
  std::unique_ptr<DeviceLists> device_lists_;
  // The second set of lists and the upload that fills it while the device works on the first
  // (render.overlap_uploads), made when a frame first needs several batches.
  std::unique_ptr<DeviceLists> next_lists_;
  std::unique_ptr<AsyncUpload> uploader_;
  std::unique_ptr<ListInversions> inversions_;
  std::vector<glm::vec4> spare_rgba_;
  struct Capacity {
    std::size_t list_count = 0;
    bool whole_device = false;
    uint64_t segments = 0;
  } capacity_;
};

// The image from per-list colours in list order (tile by tile); into `image`, whose pixels are all
// written, in its own memory where its size is the layout's.
void assemble_image(const TileLayout& layout, const std::vector<glm::vec4>& rgba, Image& image);
Image assemble_image(const TileLayout& layout, const std::vector<glm::vec4>& rgba);

}  // namespace strata
