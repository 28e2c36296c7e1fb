#include "viewer/render_worker.hpp"

#include <sstream>

#include "core/config.hpp"
#include "core/mesh/mesh_source.hpp"

namespace strata {

RenderWorker::RenderWorker(const Scene& scene, VulkanContext& vulkan) : vulkan_(vulkan) {
  mesh_ = std::make_shared<const Mesh>(load_mesh(scene.mesh, &info_));
  stats_ = compute_stats(*mesh_, false);
  thread_ = std::thread([this] { loop(); });
}

RenderWorker::~RenderWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void RenderWorker::post(Request request) {
  {
    std::lock_guard lock(mutex_);
    pending_ = std::move(request);
  }
  wake_.notify_all();
}

std::optional<RenderWorker::Result> RenderWorker::take() {
  std::lock_guard lock(mutex_);
  std::optional<Result> r = std::move(done_);
  done_.reset();
  return r;
}

bool RenderWorker::busy() const {
  std::lock_guard lock(mutex_);
  return working_ || pending_.has_value();
}

void RenderWorker::loop() {
  for (;;) {
    Request r;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || pending_.has_value(); });
      if (stop_) return;
      r = std::move(*pending_);
      pending_.reset();
      working_ = true;
    }
    Result out = render(r);
    std::lock_guard lock(mutex_);
    done_ = std::move(out);
    working_ = false;
  }
}

RenderWorker::Result RenderWorker::render(const Request& r) {
  Result out;
  out.scale = r.scale;
  out.id = r.id;
  try {
    toml::table t = r.scene;
    const int w = std::max(8, int(t["image"]["width"].value_or(512) * r.scale));
    const int h = std::max(8, int(t["image"]["height"].value_or(512) * r.scale));
    apply_override(t, "image.width=" + std::to_string(w));
    apply_override(t, "image.height=" + std::to_string(h));
    // Fewer tiles than pixels, whatever the scale.
    const int tx = std::min<int>(t["render"]["tiles"][0].value_or(1), w), ty = std::min<int>(t["render"]["tiles"][1].value_or(1), h);
    apply_override(t, "render.tiles=[" + std::to_string(tx) + ", " + std::to_string(ty) + "]");
    const Scene scene = parse_scene(t, ".");
    out.background = scene.background;
    std::ostringstream key;
    key << toml_to_json(*t["render"].as_table()).dump() << " " << w << "x" << h;
    auto it = pipelines_.find(key.str());
    if (it == pipelines_.end()) {
      if (pipelines_.size() >= 4) pipelines_.clear();
      it = pipelines_.emplace(key.str(), std::make_unique<Pipeline>(scene, &vulkan_, mesh_, info_)).first;
    }
    Pipeline& p = *it->second;
    p.set_camera(r.camera);
    p.set_transfer_function(scene_transfer_function(scene, stats_));
    out.frame = p.render(0);
    out.record = p.run_record(out.frame);
    out.image = out.frame.image;
    last_good_ = out.image;
  } catch (const std::exception& e) {
    out.error = e.what();
    out.image = last_good_;
  }
  return out;
}

}  // namespace strata
