#pragma once
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "core/image.hpp"
#include "core/scene.hpp"
#include "viewer/comparison.hpp"
#include "viewer/fast_methods.hpp"
#include "viewer/frame_budget.hpp"
#include "viewer/render_worker.hpp"
#include "viewer/swapchain_window.hpp"

namespace strata {

struct ViewerOptions {
  std::filesystem::path scene_file;
  std::vector<std::string> sets;
  int width = 0, height = 0;  // the window; 0: the scene's image beside the panel
  int frames = 0;             // scripted: at least this many window frames of the scene's view, refined, then exit
  int orbit = 0;              // scripted: this many moving frames orbiting, then rest until refined, then exit
  double orbit_degrees = 3.0;
  double budget_ms = 66.0;
  std::filesystem::path screenshot;   // scripted: the refined image of the scene's own view and size
  std::filesystem::path window_shot;  // scripted: the window as shown, panel included
  std::filesystem::path timings;      // scripted: the frames' times (JSON)
  std::filesystem::path save_view;    // scripted: the final view as a scene, and its image beside it
  std::vector<std::string> compare;   // B's keys over A's, as --set takes them
  std::string view;                   // how B is shown (comparison.hpp); default split when B is given
  double divider = 0.5;               // split view: the divider's place across the image
  bool scene_methods = false;         // start on the scene's own methods
  std::string colour_map;             // a colour-map preset to start with
  std::string open;                   // scripted: open this file once the first view is refined
  bool interrupt = false;             // scripted: one more orbit step while the refinement runs
  std::string device = "auto";
  bool validation = false;
};

// strata-view: the scene through the same pipeline as `strata render`, in a window, with the panel docked
// at its left (resizable, Tab hides it) and the image fitted to the rest. Left drag orbits, right or middle
// drag pans, the wheel zooms, R resets the view, P writes a screenshot. While the view moves, frames are
// rendered at the resolution scale that keeps the frame-time budget; at rest the view refines to full
// resolution, and a new interaction cancels the refinement. A second method set B is shown beside A
// (split, toggle, difference map, or either against the exact reference) with the pair's figures.
class ViewerApp {
 public:
  explicit ViewerApp(const ViewerOptions& options);
  ~ViewerApp();
  // Runs until the window closes (or the scripted run is done); returns the exit status.
  int run();

 private:
  struct MethodSet {
    toml::table render;  // a whole [render] table
    Scene scene;         // the scene with it, for the panel
  };
  struct Opened {
    toml::table scene;
    LoadedMesh mesh;
    bool scene_file = false;
  };
  struct Shown {
    RenderWorker::Result first, second;  // `second` empty unless B or a reference is rendered
    std::vector<uint8_t> rgba8;
    int width = 0, height = 0;
    std::optional<Accuracy> figures;
    double top = 0.0;  // the difference map's largest difference
  };

  // Scene and methods.
  void adopt(Opened opened);
  void open(const std::string& path, const std::string& scalar = "");
  void finish_open();
  toml::table compose(const toml::table& render) const;
  Scene parse(const toml::table& render) const;
  void set_methods(MethodSet& set, const toml::table& render);
  void edit_methods(MethodSet& set, const std::string& assignment);
  void edit_scene(const std::string& assignment);
  void apply_colour_map_preset(const std::string& name);
  toml::table reference_of(const toml::table& render) const;
  TransferFunction transfer_function() const;

  // Frames.
  void changed(bool interaction);
  void handle_input(double now);
  void schedule(double now);
  void post(double scale, bool refine, double now);
  void collect(double now);
  bool workers_idle() const;
  void display(RenderWorker::Result first, std::optional<RenderWorker::Result> second, double now);
  void compose_shown();
  SwapchainWindow::Area image_area() const;
  bool second_active() const { return mode_ != CompareMode::off; }

  // Panel.
  void draw_panel();
  void draw_overlay();
  void data_panel();
  void methods_panel();
  void module_editor(MethodSet& set, const char* id, const char* kind, const std::vector<std::string>& names);
  void compare_panel();
  void frame_panel();
  void transfer_function_panel();
  void save_panel();

  // Output.
  bool save_screenshot(const std::filesystem::path& path);
  void save_view(const std::filesystem::path& path);
  nlohmann::json timings_json() const;
  int finish_scripted();

  ViewerOptions options_;
  std::unique_ptr<SwapchainWindow> window_;
  toml::table base_;          // the scene with the panel's edits; its [render] is the scene's own
  Scene base_scene_;
  std::string scene_name_;
  FastMethods fast_;
  MethodSet a_, b_;
  std::string a_label_;
  LoadedMesh mesh_;
  std::unique_ptr<RenderWorker> first_, second_;
  std::future<Opened> opening_;
  std::string opening_what_;

  CameraConfig home_, view_;
  CompareMode mode_ = CompareMode::off;
  double divider_ = 0.5;
  bool show_b_ = false, dragging_divider_ = false;
  FrameBudget budget_;
  double last_full_seconds_ = 0.0;  // the last full frame's phases, its pipeline already built (0: none since the methods changed)

  uint64_t version_ = 0, serial_ = 0;
  bool moving_ = false, dragging_ = false, refined_ = false;
  double last_change_ = 0.0;
  struct Posted {
    uint64_t version = UINT64_MAX, serial = 0;
    double scale = 0.0, when = 0.0;
    bool refine = false;
  } posted_;
  std::vector<std::pair<uint64_t, double>> post_times_;  // recent requests and when they were posted
  uint64_t displayed_id_ = 0;
  std::vector<double> plan_;  // refinement scales still to post for this version
  std::optional<RenderWorker::Result> got_first_, got_second_;
  Shown shown_;
  double last_display_ = 0.0, last_present_ = 0.0;

  // The panel.
  float panel_width_ = 340.0f;
  bool panel_visible_ = true;
  std::string panel_error_, panel_note_, colour_note_;
  char path_field_[1024] = {};
  char save_field_[1024] = "strata-view.toml";
  std::vector<float> fps_window_;

  // Scripted runs.
  enum class Script { none, settle, orbit, rest, done } script_ = Script::none;
  int orbit_done_ = 0, frames_seen_ = 0;
  bool opened_ = false, interrupted_ = false;
  double last_move_ = 0.0, rest_start_ = 0.0, refined_after_ = -1.0, refine_time_ = -1.0;
  std::vector<nlohmann::json> timings_;
  std::array<double, 3> load_before_{};
};

}  // namespace strata
