#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "core/scene.hpp"
#include "viewer/render_worker.hpp"

namespace strata {

class SwapchainWindow;

struct ViewerOptions {
  std::filesystem::path scene_file;
  std::vector<std::string> sets;
  int width = 0, height = 0;  // render size; 0: the scene's
  int frames = 0;             // scripted: this many frames, then the screenshot, then exit
  std::filesystem::path screenshot;
  std::filesystem::path window_shot;  // scripted: also the window as shown, panel included
  std::filesystem::path timings;      // scripted: every finished frame's phases (JSON)
  std::string device = "auto";
  bool validation = false;
};

// strata-view: the scene through the same pipeline as `strata render`, in a window, with orbit (left
// drag), pan (right or middle drag), zoom (wheel), reset (R), screenshot (P), and a panel to switch
// methods and their parameters, edit the transfer function and read the frame's figures. While the view
// moves, frames render at a quarter of the resolution; when it rests, at full resolution.
class ViewerApp {
 public:
  explicit ViewerApp(const ViewerOptions& options);
  ~ViewerApp();
  // Runs until the window closes (or the scripted frames are done); returns the exit status.
  int run();

 private:
  void handle_input();
  void draw_panel();
  void module_panel(const char* kind, const char* key, const std::vector<std::string>& names);
  void transfer_function_panel();
  void request(double scale);
  void set(const std::string& assignment);
  bool save_screenshot(const std::filesystem::path& path);

  ViewerOptions options_;
  toml::table table_;
  Scene scene_;
  std::unique_ptr<SwapchainWindow> window_;
  std::unique_ptr<RenderWorker> worker_;
  CameraConfig home_, view_;
  double full_scale_ = 1.0;
  uint64_t view_version_ = 0, requested_ = UINT64_MAX;
  double last_motion_ = 0.0;
  bool full_done_ = false;
  RenderWorker::Result shown_;
  std::vector<uint8_t> rgba8_;
  std::string panel_error_;
  std::vector<nlohmann::json> timings_;
};

}  // namespace strata
