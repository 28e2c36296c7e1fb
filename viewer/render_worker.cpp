#include "viewer/render_worker.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <utility>

#include "core/config.hpp"
#include "core/mesh/mesh_source.hpp"
#include "core/parallel_for.hpp"

namespace strata {

namespace {
// A handful of moving scales (the budget's ladder moves a level at a time); full size for a method set and
// the one before it (A/B, or a switch and back).
constexpr std::size_t kKeptMoving = 4, kKeptFull = 2;
}  // namespace

LoadedMesh load_shared_mesh(const MeshSource& source) {
  LoadedMesh m;
  m.mesh = std::make_shared<const Mesh>(load_mesh(source, &m.info));
  m.stats = compute_stats(*m.mesh, false);
  return m;
}

RenderWorker::RenderWorker(LoadedMesh mesh, VulkanContext& vulkan, std::function<void()> wake)
    : mesh_(std::move(mesh)), vulkan_(vulkan), wake_ui_(std::move(wake)) {
  thread_ = std::thread([this] { loop(); });
}

RenderWorker::~RenderWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    cancel_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void RenderWorker::post(Request request) {
  {
    std::lock_guard lock(mutex_);
    if (working_ != 0 && working_refine_) cancel_ = true;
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
  return working_ != 0 || pending_.has_value();
}

uint64_t RenderWorker::working_on() const {
  std::lock_guard lock(mutex_);
  return working_;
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
      working_ = r.id;
      working_refine_ = r.refine;
      cancel_ = false;
    }
    std::optional<Result> out;
    try {
      const CancelScope scope(&cancel_);
      out = render(r);
    } catch (const Cancelled&) {
      ++cancelled_;
    }
    {
      std::lock_guard lock(mutex_);
      if (out) {
        if (done_) spare_image_ = std::move(done_->frame.image);  // never taken: a newer frame replaces it
        done_ = std::move(*out);
      }
      working_ = 0;
    }
    if (out) wake_ui_();
  }
}

void RenderWorker::recycle(Image&& image) {
  std::lock_guard lock(mutex_);
  spare_image_ = std::move(image);
}

RenderWorker::Result RenderWorker::render(const Request& r) {
  const auto start = std::chrono::steady_clock::now();
  Result out;
  out.scale = r.scale;
  out.refine = r.refine;
  out.id = r.id;
  try {
    toml::table t = r.scene;
    apply_override(t, "image.width=" + std::to_string(r.width));
    apply_override(t, "image.height=" + std::to_string(r.height));
    // Fewer tiles than pixels, whatever the size.
    const int tx = std::min<int>(t["render"]["tiles"][0].value_or(1), r.width);
    const int ty = std::min<int>(t["render"]["tiles"][1].value_or(1), r.height);
    apply_override(t, "render.tiles=[" + std::to_string(tx) + ", " + std::to_string(ty) + "]");
    const Scene scene = parse_scene(t, ".");
    out.background = scene.background;
    const std::string key = toml_to_json(*t["render"].as_table()).dump() + " " + std::to_string(r.width) + "x" + std::to_string(r.height);
    auto it = std::find_if(pipelines_.begin(), pipelines_.end(), [&](const Kept& k) { return k.key == key; });
    if (it == pipelines_.end()) {
      const bool full = r.scale == 1.0;
      const auto same = [full](const Kept& k) { return k.full == full; };
      if (std::size_t(std::count_if(pipelines_.begin(), pipelines_.end(), same)) >= (full ? kKeptFull : kKeptMoving))
        pipelines_.erase(std::prev(std::find_if(pipelines_.rbegin(), pipelines_.rend(), same).base()));
      pipelines_.push_front({key, full, std::make_unique<Pipeline>(scene, &vulkan_, mesh_.mesh, mesh_.info)});
      out.set_up = true;
    } else {
      pipelines_.splice(pipelines_.begin(), pipelines_, it);
    }
    Pipeline& p = *pipelines_.front().pipeline;
    p.set_camera(r.camera);
    p.set_transfer_function(scene_transfer_function(scene, mesh_.stats));
    {
      std::lock_guard lock(mutex_);
      p.recycle(std::exchange(spare_image_, Image()));
    }
    out.frame = p.render(0);
  } catch (const Cancelled&) {
    throw;
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace strata
