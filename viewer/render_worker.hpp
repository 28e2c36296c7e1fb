#pragma once
#include <atomic>
#include <condition_variable>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <toml++/toml.h>

#include "core/pipeline/pipeline.hpp"

namespace strata {

class VulkanContext;

// A mesh read once and shared by every worker and pipeline that renders it.
struct LoadedMesh {
  std::shared_ptr<const Mesh> mesh;
  MeshFileInfo info;
  MeshStats stats;
};
LoadedMesh load_shared_mesh(const MeshSource& source);

// Renders one method set off the UI thread, so the window never freezes on a long frame: the UI posts the
// latest wish (scene table, view, size), the worker renders the most recent one and publishes the image.
// A refinement in progress is cancelled by the next post (within one parallel_for chunk of CPU modules,
// at the end of a phase on Vulkan ones), a moving frame is not: the user must see something move.
// Pipelines are kept per (methods, size) and share the mesh, so switching method or size again costs no
// reload, no shader compilation and no first touch of the frame's buffers.
class RenderWorker {
 public:
  struct Request {
    toml::table scene;  // the whole scene, with the panel's edits and this worker's methods
    CameraConfig camera;
    int width = 0, height = 0;
    double scale = 1.0;  // of the view's full size, for the panel and the budget
    bool refine = false;  // at rest: cancellable
    uint64_t id = 0;
  };
  struct Result {
    FrameResult frame;  // frame.image is empty on failure
    std::string error;  // the method's failure, shown in the panel
    double scale = 1.0;
    bool refine = false;
    uint64_t id = 0;
    double seconds = 0.0;  // wall time in the worker, pipeline set-up included
    bool set_up = false;   // this frame built its pipeline (a new method set or size): a one-off cost
    glm::dvec3 background{0.0};
  };

  // `wake` is called from the worker thread when a result is ready (the UI's event loop sleeps).
  RenderWorker(LoadedMesh mesh, VulkanContext& vulkan, std::function<void()> wake);
  ~RenderWorker();
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  void post(Request request);
  // The newest finished frame, if one arrived since the last call.
  std::optional<Result> take();
  // Hands back a shown frame's image once the UI has replaced it: the next frame is assembled in its memory
  // (Pipeline::recycle) rather than in fresh pages, which cost tens of ms a frame at full size on a VM.
  void recycle(Image&& image);
  // A request is pending or being rendered.
  bool busy() const;
  // The id of the request being rendered, 0 when none is.
  uint64_t working_on() const;
  // Refinements abandoned for a newer request so far.
  int cancelled() const { return cancelled_; }

 private:
  void loop();
  Result render(const Request& r);

  LoadedMesh mesh_;
  VulkanContext& vulkan_;
  std::function<void()> wake_ui_;
  // Most recently used first. Full-size pipelines and those of the moving scales are kept apart, so that a
  // drag through a few scales never evicts the full-size one the refinement at rest needs next.
  struct Kept {
    std::string key;
    bool full = false;
    std::unique_ptr<Pipeline> pipeline;
  };
  std::list<Kept> pipelines_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Request> pending_;
  std::optional<Result> done_;
  Image spare_image_;
  bool working_refine_ = false, stop_ = false;
  uint64_t working_ = 0;
  std::atomic<bool> cancel_{false};
  std::atomic<int> cancelled_{0};
  std::thread thread_;
};

}  // namespace strata
