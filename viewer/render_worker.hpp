#pragma once
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <toml++/toml.h>

#include "core/pipeline/pipeline.hpp"

namespace strata {

class VulkanContext;

// Renders off the UI thread, so the window never freezes on a long frame: the UI posts the latest wish
// (scene table, view, resolution scale), the worker renders the most recent one and publishes the image.
// Pipelines are kept per (modules, size) and share the mesh, so switching method or refining a view costs
// no reload and no shader recompilation.
class RenderWorker {
 public:
  struct Request {
    toml::table scene;  // the scene with the panel's edits
    CameraConfig camera;
    double scale = 1.0;  // resolution scale of this frame
    uint64_t id = 0;
  };
  struct Result {
    Image image;
    FrameResult frame;
    nlohmann::json record;
    std::string error;  // the method's failure, shown in the panel; `image` is then the last good one
    double scale = 1.0;
    uint64_t id = 0;
    glm::dvec3 background{0.0};
  };

  RenderWorker(const Scene& scene, VulkanContext& vulkan);
  ~RenderWorker();

  void post(Request request);
  // The newest finished frame, if one arrived since the last call.
  std::optional<Result> take();
  bool busy() const;
  const MeshStats& mesh_stats() const { return stats_; }

 private:
  void loop();
  Result render(const Request& r);

  std::filesystem::path base_;
  VulkanContext& vulkan_;
  std::shared_ptr<const Mesh> mesh_;
  MeshFileInfo info_;
  MeshStats stats_;
  std::map<std::string, std::unique_ptr<Pipeline>> pipelines_;
  Image last_good_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Request> pending_;
  std::optional<Result> done_;
  bool working_ = false, stop_ = false;
  std::thread thread_;
};

}  // namespace strata
