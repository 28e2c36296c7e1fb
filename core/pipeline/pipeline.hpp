#pragma once
#include <memory>

#include <nlohmann/json.hpp>

#include "core/camera.hpp"
#include "core/compositor.hpp"
#include "core/image.hpp"
#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/pipeline/image_stage.hpp"
#include "core/pipeline/run_record.hpp"
#include "core/projector.hpp"
#include "core/scene.hpp"
#include "core/sorter.hpp"
#include "core/transfer_function.hpp"

namespace strata {

struct FrameResult {
  Image image;
  FrameStats stats;
  PhaseTimes phases;
  PhaseWork work;  // the device's, where the frame used one
  double warmup_seconds = 0.0;
  std::size_t batches = 0;
  std::vector<uint32_t> list_lengths;  // per pixel, row-major; only when Pipeline::record_list_lengths is set
  // Where the lists lived between projection and colours (the run record's `work.lists`).
  std::string lists;
};

class VulkanContext;

// The single-process pipeline: projector → tiles → sorter → compositor → assembled image. Lists move
// between host and device as the sorter's and compositor's residence asks, batch by batch.
class Pipeline {
 public:
  // `vulkan`: a context to share (tests share one); otherwise one is made when a module needs it.
  explicit Pipeline(const Scene& scene, VulkanContext* vulkan = nullptr);
  // The same, over a mesh already loaded (an interactive viewer rebuilds pipelines, not meshes).
  Pipeline(const Scene& scene, VulkanContext* vulkan, std::shared_ptr<const Mesh> mesh, const MeshFileInfo& info);
  ~Pipeline();

  // `warmup` untimed frames (the scene's, by default), then one timed frame.
  FrameResult render();
  FrameResult render(int warmup);

  // Hands a frame's image back once its caller is done with it: the next frame is assembled in its memory
  // rather than in fresh pages (16 MB at 1024², tens of milliseconds of page faults on a virtual machine).
  // Warm-up frames hand theirs back themselves.
  void recycle(Image&& image) { spare_image_ = std::move(image); }

  // DESIGN.md's run record for a frame this pipeline rendered.
  nlohmann::json run_record(const FrameResult& frame) const;

  const Scene& scene() const { return scene_; }
  const Mesh& mesh() const { return *mesh_; }
  const MeshStats& mesh_stats() const { return mesh_stats_; }
  const Camera& camera() const { return camera_; }
  const TransferFunction& transfer_function() const { return *tf_; }
  const TileLayout& layout() const { return layout_; }
  // The Vulkan context in use, or null when every module runs on the host.
  VulkanContext* vulkan() const { return vulkan_; }
  // A new view or transfer function for the next frames (the viewer's interaction).
  void set_camera(const CameraConfig& camera);
  void set_transfer_function(const TransferFunction& tf);
  // Keep each pixel's list length (depth complexity) in the frame result.
  void record_list_lengths(bool on) { record_lengths_ = on; }

 private:
  FrameResult render_frame();
  // The frame's statistics, and its list lengths from `lists`' offsets where they are wanted (its segments
  // may be on the device).
  void record_lists(const ListStats& stats, const SegmentLists* lists, FrameResult& r) const;
  void attach_vulkan();
  void init();

  Scene scene_;
  std::unique_ptr<VulkanContext> own_vulkan_;
  VulkanContext* vulkan_ = nullptr;
  bool record_lengths_ = false;
  std::shared_ptr<const Mesh> mesh_;
  MeshFileInfo mesh_info_;
  MeshStats mesh_stats_;
  Camera camera_;
  std::unique_ptr<TransferFunction> tf_;
  TileLayout layout_;
  ModuleInstance<Projector> projector_;
  std::unique_ptr<ImageStage> stage_;
  SegmentLists device_lists_;  // a whole-device frame's offsets, their memory kept for the next
  Image spare_image_;
};

// The transfer function a scene asks for; missing parts take DESIGN.md's defaults: range = the field's
// min and max over the whole mesh, points = TransferFunction::default_points() with tau scaled as if the
// mesh's bounding box had the diagonal of the cube [−1, 1]³.
TransferFunction scene_transfer_function(const Scene& scene, const MeshStats& stats);

}  // namespace strata
