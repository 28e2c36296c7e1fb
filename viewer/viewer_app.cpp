#include "viewer/viewer_app.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <GLFW/glfw3.h>
#include <glm/geometric.hpp>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>

#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/provenance.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "viewer/colour_maps.hpp"
#include "viewer/view_scene.hpp"

namespace strata {

namespace {

// After the last wheel step or edit, the view counts as moving this long (a drag ends on release).
constexpr double kRestDelay = 0.15;
// The refinement goes through half resolution first when the last full frame (of a pipeline already built)
// took longer than this many budgets: the user then sees a sharper image well before the exact one.
constexpr double kProgressiveBudgets = 15.0;

// Paths dropped on the window, collected by GLFW's callback during glfwPollEvents (same thread).
std::vector<std::string> g_dropped;

std::array<double, 3> load_average() {
  std::array<double, 3> l{};
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf %lf %lf", &l[0], &l[1], &l[2]) != 3) l = {};
    std::fclose(f);
  }
  return l;
}

bool names_module(const std::string& assignment) {
  for (const char* k : {"render.projector", "render.sorter", "render.compositor"})
    if (assignment.rfind(k, 0) == 0) return true;
  return false;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

ViewerApp::ViewerApp(const ViewerOptions& o) : options_(o), fast_(fastest_exact_methods()), budget_(o.budget_ms / 1000.0) {
  load_before_ = load_average();
  Scene scene = load_scene(o.scene_file, o.sets);
  scene_name_ = o.scene_file.filename().string();
  const int ww = o.width > 0 ? o.width : scene.width + 340, wh = o.height > 0 ? o.height : scene.height;
  panel_width_ = std::min(340.0f, 0.45f * float(ww));
  window_ = std::make_unique<SwapchainWindow>(ww, wh, "strata-view: " + scene_name_, o.device, o.validation);
  glfwSetDropCallback(window_->window(), [](GLFWwindow*, int n, const char** paths) {
    for (int i = 0; i < n; ++i) g_dropped.emplace_back(paths[i]);
  });
  Opened first;
  first.mesh = load_shared_mesh(scene.mesh);
  first.scene = scene.table;
  first.scene_file = true;
  const bool scene_methods = o.scene_methods || std::any_of(o.sets.begin(), o.sets.end(), names_module);
  adopt(std::move(first));
  if (scene_methods) {
    set_methods(a_, *base_["render"].as_table());
    a_label_ = "the scene's own methods";
  }
  divider_ = std::clamp(o.divider, 0.0, 1.0);
  if (!o.compare.empty()) {
    toml::table t = compose(a_.render);
    for (std::string c : o.compare) apply_override(t, c.rfind("render.", 0) == 0 ? c : "render." + c);
    set_methods(b_, *t["render"].as_table());
    mode_ = CompareMode::split;
  }
  if (!o.view.empty()) mode_ = parse_compare_mode(o.view);
  if (!o.colour_map.empty()) apply_colour_map_preset(o.colour_map);
  if (o.orbit > 0 || o.frames > 0) script_ = Script::settle;
  changed(false);
}

ViewerApp::~ViewerApp() {
  if (opening_.valid()) opening_.wait();
  first_.reset();
  second_.reset();
  window_.reset();
}

// ---------------------------------------------------------------------------------------------------------
// Scene and methods

toml::table ViewerApp::compose(const toml::table& render) const {
  toml::table t = base_;
  t.insert_or_assign("render", render);
  return t;
}

Scene ViewerApp::parse(const toml::table& render) const { return parse_scene(compose(render), "."); }

void ViewerApp::set_methods(MethodSet& set, const toml::table& render) {
  Scene s = parse(render);  // throws before anything is replaced
  set.render = render;
  set.scene = std::move(s);
}

void ViewerApp::edit_methods(MethodSet& set, const std::string& assignment) {
  toml::table t = compose(set.render);
  apply_override(t, "render." + assignment);
  set_methods(set, *t["render"].as_table());
  if (&set == &a_) a_label_ = "methods edited in the panel";
  budget_.reset();
  last_full_seconds_ = 0.0;
  changed(true);
}

void ViewerApp::edit_scene(const std::string& assignment) {
  toml::table t = base_;
  apply_override(t, assignment);
  Scene s = parse_scene(t, ".");
  base_ = std::move(t);
  base_scene_ = std::move(s);
  changed(true);
}

void ViewerApp::apply_colour_map_preset(const std::string& name) {
  std::string valid;
  for (const ColourMapPreset& c : colour_map_presets()) {
    if (name == c.name) {
      const ResampledColours r = apply_colour_map(c, transfer_function().points());
      edit_scene("transfer_function.points=" + points_toml(r.points));
      char note[160];
      std::snprintf(note, sizeof note, "%s: %zu points, colour within %.2f/255 of ParaView's", c.name, r.points.size(), r.error * 255.0);
      colour_note_ = note;
      return;
    }
    valid += (valid.empty() ? "" : ", ") + std::string(c.name);
  }
  throw Error("unknown colour map '" + name + "' (valid: " + valid + ")");
}

toml::table ViewerApp::reference_of(const toml::table& render) const {
  toml::table r = render;
  r.insert_or_assign("sorter", "cpu");
  r.insert_or_assign("compositor", "reference");
  return r;
}

TransferFunction ViewerApp::transfer_function() const { return scene_transfer_function(base_scene_, mesh_.stats); }

void ViewerApp::adopt(Opened o) {
  const bool first_scene = !first_;
  first_.reset();
  second_.reset();
  mesh_ = std::move(o.mesh);
  base_ = std::move(o.scene);
  base_scene_ = parse_scene(base_, ".");
  const toml::table own = *base_["render"].as_table();
  // A scene's own [render] keeps its other keys (tiles, memory, device) under the fast methods too.
  toml::table fast = own;
  for (const auto& [k, v] : fast_.render) fast.insert_or_assign(k, v);
  if (first_scene || a_label_ != "methods edited in the panel") {
    set_methods(a_, fast);
    a_label_ = fast_.reason;
  } else {
    set_methods(a_, a_.render);
  }
  set_methods(b_, first_scene ? own : b_.render);
  auto wake = [] { glfwPostEmptyEvent(); };
  first_ = std::make_unique<RenderWorker>(mesh_, window_->vulkan(), wake);
  second_ = std::make_unique<RenderWorker>(mesh_, window_->vulkan(), wake);
  const Camera c = make_camera(base_scene_.camera, base_scene_.width, base_scene_.height, mesh_.stats);
  home_.target = c.target;
  home_.direction = c.direction;
  home_.up = base_scene_.camera.up;
  home_.height = c.world_height;
  view_ = home_;
  got_first_.reset();
  got_second_.reset();
  budget_.reset();
  last_full_seconds_ = 0.0;
}

void ViewerApp::open(const std::string& path, const std::string& scalar) {
  if (opening_.valid()) return;
  std::filesystem::path p = std::filesystem::absolute(path).lexically_normal();
  const bool scene_file = p.extension() == ".toml";
  toml::table t = base_;
  if (!scene_file) {
    toml::table mesh{{"path", p.string()}};
    if (!scalar.empty()) mesh.insert("scalar", scalar);
    t.insert_or_assign("mesh", std::move(mesh));
    // The old view and range belong to the old mesh: fit the camera and take the new field's range.
    t.erase("camera");
    if (auto* tf = t["transfer_function"].as_table()) tf->erase("range");
  }
  opening_what_ = p.string();
  panel_note_ = "opening " + opening_what_ + " ...";
  opening_ = std::async(std::launch::async, [p, t, scene_file] {
    Opened o;
    o.scene_file = scene_file;
    const Scene s = scene_file ? load_scene(p) : parse_scene(t, ".");
    o.mesh = load_shared_mesh(s.mesh);
    o.scene = s.table;
    return o;
  });
}

void ViewerApp::finish_open() {
  if (!opening_.valid() || opening_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  try {
    Opened o = opening_.get();
    adopt(std::move(o));
    scene_name_ = std::filesystem::path(opening_what_).filename().string();
    glfwSetWindowTitle(window_->window(), ("strata-view: " + scene_name_).c_str());
    panel_error_.clear();
    panel_note_ = "opened " + opening_what_;
    changed(false);
  } catch (const std::exception& e) {
    panel_error_ = std::string("cannot open: ") + e.what() + " (the last good scene stays)";
    panel_note_.clear();
  }
}

// ---------------------------------------------------------------------------------------------------------
// Frames

void ViewerApp::changed(bool interaction) {
  ++version_;
  moving_ = interaction;
  last_change_ = glfwGetTime();
  refined_ = false;
  plan_.clear();
}

SwapchainWindow::Area ViewerApp::image_area() const {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_->window(), &fw, &fh);
  const float sx = ImGui::GetIO().DisplayFramebufferScale.x;
  const int left = panel_visible_ ? std::min(fw - 8, int(std::lround(panel_width_ * (sx > 0 ? sx : 1.0f)))) : 0;
  return {left, 0, std::max(8, fw - left), std::max(8, fh)};
}

void ViewerApp::post(double scale, bool refine, double now) {
  const SwapchainWindow::Area area = image_area();
  RenderWorker::Request r;
  r.camera = view_;
  r.width = std::max(8, int(std::lround(area.w * scale)));
  r.height = std::max(8, int(std::lround(area.h * scale)));
  r.scale = scale;
  r.refine = refine;
  r.id = ++serial_;
  posted_ = {version_, serial_, scale, now, refine};
  post_times_.emplace_back(serial_, now);
  if (post_times_.size() > 16) post_times_.erase(post_times_.begin());
  // The first worker renders A (B in b-reference); the second B or the reference of the pair.
  const MethodSet& shown = mode_ == CompareMode::b_vs_reference ? b_ : a_;
  r.scene = compose(shown.render);
  if (second_active()) {
    RenderWorker::Request s = r;
    s.scene = compose(mode_ == CompareMode::a_vs_reference || mode_ == CompareMode::b_vs_reference ? reference_of(shown.render) : b_.render);
    second_->post(std::move(s));
  }
  first_->post(std::move(r));
}

bool ViewerApp::workers_idle() const { return !first_->busy() && (!second_active() || !second_->busy()); }

void ViewerApp::schedule(double now) {
  if (opening_.valid()) return;
  const bool resting = !moving_ || (!dragging_ && now - last_change_ > kRestDelay);
  if (!resting) {
    // A and B get each request together, when both are free (so their frames pair up), or at once when
    // they are refining: the refinement is cancelled.
    if (posted_.version != version_ && (workers_idle() || posted_.refine)) post(budget_.next_scale(), false, now);
    return;
  }
  moving_ = false;
  if (posted_.version != version_ || (!posted_.refine && plan_.empty() && !refined_)) {
    // At rest: refine this version, through half resolution first when a full frame is long.
    plan_.clear();
    if (last_full_seconds_ > kProgressiveBudgets * budget_.budget() && shown_.first.scale < 0.5) plan_.push_back(0.5);
    plan_.push_back(1.0);
    rest_start_ = now;
    const double s = plan_.front();
    plan_.erase(plan_.begin());
    post(s, true, now);
  }
}

void ViewerApp::collect(double now) {
  if (auto r = first_->take()) got_first_ = std::move(*r);
  if (second_active())
    if (auto r = second_->take()) got_second_ = std::move(*r);
  if (!got_first_) return;
  if (second_active()) {
    if (!got_second_) return;
    // Frames pair by request; the older of two unpaired ones will never be matched.
    if (got_first_->id < got_second_->id) return got_first_.reset();
    if (got_second_->id < got_first_->id) return got_second_.reset();
  }
  RenderWorker::Result a = std::move(*got_first_);
  std::optional<RenderWorker::Result> b;
  if (second_active()) b = std::move(*got_second_);
  got_first_.reset();
  got_second_.reset();
  if (a.id <= displayed_id_) return;
  display(std::move(a), std::move(b), now);
}

void ViewerApp::display(RenderWorker::Result a, std::optional<RenderWorker::Result> b, double now) {
  const double interval = now - last_display_;
  const bool moving = !a.refine;
  displayed_id_ = a.id;
  double posted_at = last_display_;
  for (const auto& [id, when] : post_times_)
    if (id == a.id) posted_at = when;
  // What this frame cost the user: since the previous one was shown, or since it was asked for. A frame
  // that built its pipeline (first touch of its buffers included) cost up to three times a steady one at
  // the same scale; kept in the fit, it would hold the scale down for the fit's whole window.
  if (moving && !a.set_up && !(b && b->set_up)) budget_.record(a.scale, now - std::max(last_display_, posted_at));
  const std::string error = !a.error.empty() ? a.error : b && !b->error.empty() ? b->error : "";
  if (script_ == Script::orbit || script_ == Script::rest) {
    nlohmann::json f = {{"total", interval}, {"scale", a.scale}, {"moving", moving}, {"width", a.frame.image.width},
                        {"height", a.frame.image.height}, {"render_s", std::max(a.seconds, b ? b->seconds : 0.0)}, {"set_up", a.set_up || (b && b->set_up)},
                        {"phases", {{"project", a.frame.phases.project}, {"upload", a.frame.phases.upload}, {"sort", a.frame.phases.sort},
                                    {"composite", a.frame.phases.composite}, {"assemble", a.frame.phases.assemble}}}};
    if (b) f["render_b_s"] = b->seconds;
    timings_.push_back(std::move(f));
  }
  last_display_ = now;
  if (moving) {
    fps_window_.push_back(float(interval));
    if (fps_window_.size() > 10) fps_window_.erase(fps_window_.begin());
  }
  if (!error.empty()) {
    // The last good image stays; the failure shows in the panel.
    shown_.first.error = error;
    plan_.clear();
    refined_ = true;
    return;
  }
  if (a.refine && a.scale == 1.0) {
    const double full = std::max(a.frame.phases.total(), b ? b->frame.phases.total() : 0.0);
    // A pipeline's first frame pays the first touch of its buffers (twice a later frame's cost on the
    // default scene at 460x640): it would put a needless half-resolution step before the exact image.
    if (!a.set_up && !(b && b->set_up)) last_full_seconds_ = full;
    // Until moving frames have been measured, the full frame's cost predicts theirs.
    if (budget_.predict(1.0) == 0.0) budget_.record(1.0, full);
  }
  first_->recycle(std::move(shown_.first.frame.image));
  if (second_ && shown_.second.frame.image.width > 0) second_->recycle(std::move(shown_.second.frame.image));
  shown_.first = std::move(a);
  shown_.second = b ? std::move(*b) : RenderWorker::Result{};
  compose_shown();
  if (shown_.first.refine) {
    if (!plan_.empty()) {
      const double s = plan_.front();
      plan_.erase(plan_.begin());
      post(s, true, now);
    } else {
      refined_ = true;
      if (script_ == Script::rest && refined_after_ < 0.0) refined_after_ = now - last_move_, refine_time_ = now - rest_start_;
    }
  }
}

void ViewerApp::compose_shown() {
  const Image& a = shown_.first.frame.image;
  shown_.width = a.width, shown_.height = a.height;
  shown_.figures.reset();
  const bool pair = second_active() && shown_.second.frame.image.width == a.width && shown_.second.frame.image.height == a.height;
  if (!pair) {
    shown_.rgba8 = to_rgba8(a, shown_.first.background);
    return;
  }
  const Image& b = shown_.second.frame.image;
  const bool against_reference = mode_ == CompareMode::a_vs_reference || mode_ == CompareMode::b_vs_reference;
  // The figures of B against A, or of A (or B) against the reference: the truth comes first.
  shown_.figures = against_reference ? compare_images(b, a) : compare_images(a, b);
  switch (mode_) {
    case CompareMode::split:
      shown_.rgba8 = split_rgba8(to_rgba8(a, shown_.first.background), to_rgba8(b, shown_.second.background), a.width,
                                 int(std::lround(divider_ * a.width)));
      break;
    case CompareMode::toggle:
      shown_.rgba8 = show_b_ ? to_rgba8(b, shown_.second.background) : to_rgba8(a, shown_.first.background);
      break;
    default: {
      const std::vector<float> d = against_reference ? difference(b, a) : difference(a, b);
      shown_.top = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
      shown_.rgba8 = difference_rgba8(d, shown_.top);
    }
  }
}

void ViewerApp::handle_input(double now) {
  ImGuiIO& io = ImGui::GetIO();
  bool moved = false;
  const SwapchainWindow::Area area = image_area();
  const float fx = io.DisplayFramebufferScale.x > 0 ? io.DisplayFramebufferScale.x : 1.0f;
  const double mx = io.MousePos.x * fx;
  const bool over_image = !io.WantCaptureMouse && mx >= area.x;
  const double divider_x = area.x + divider_ * area.w;
  if (mode_ == CompareMode::split && over_image && io.MouseClicked[0] && std::abs(mx - divider_x) <= 6.0) dragging_divider_ = true;
  if (!io.MouseDown[0]) dragging_divider_ = false;
  if (dragging_divider_) {
    divider_ = std::clamp((mx - area.x) / area.w, 0.0, 1.0);
    compose_shown();
  } else if (over_image || dragging_) {
    const glm::dvec3 right = glm::normalize(glm::cross(view_.direction, view_.up));
    const glm::dvec3 up = glm::cross(right, view_.direction);
    const double per_pixel = *view_.height / std::max(1.0f, io.DisplaySize.y);
    const bool any_down = io.MouseDown[0] || io.MouseDown[1] || io.MouseDown[2];
    if (over_image && (io.MouseClicked[0] || io.MouseClicked[1] || io.MouseClicked[2])) dragging_ = true;
    if (!any_down) dragging_ = false;
    if (dragging_ && io.MouseDown[0] && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      // Orbit about the target: around the scene's up for horizontal motion, around the right axis for
      // vertical motion, never over the pole.
      glm::dvec3 d = rotate_about(view_.direction, glm::normalize(view_.up), -0.008 * io.MouseDelta.x);
      const glm::dvec3 tilted = rotate_about(d, glm::normalize(glm::cross(d, view_.up)), -0.008 * io.MouseDelta.y);
      if (std::abs(glm::dot(glm::normalize(tilted), glm::normalize(view_.up))) < 0.995) d = tilted;
      view_.direction = glm::normalize(d);
      moved = true;
    }
    if (dragging_ && (io.MouseDown[1] || io.MouseDown[2]) && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      *view_.target += (-double(io.MouseDelta.x) * right + double(io.MouseDelta.y) * up) * per_pixel;
      moved = true;
    }
    if (over_image && io.MouseWheel != 0) {
      *view_.height *= std::pow(0.9, io.MouseWheel);
      moved = true;
    }
  }
  // Key presses as edges of GLFW's key state (this Dear ImGui predates named keys).
  auto pressed = [&](int key, bool& was) {
    const bool down = glfwGetKey(window_->window(), key) == GLFW_PRESS;
    const bool edge = down && !was;
    was = down;
    return edge;
  };
  static bool r_was = false, p_was = false, tab_was = false, b_was = false;
  const bool r = pressed(GLFW_KEY_R, r_was), p = pressed(GLFW_KEY_P, p_was), tab = pressed(GLFW_KEY_TAB, tab_was),
             b = pressed(GLFW_KEY_B, b_was);
  if (!io.WantTextInput) {
    if (r) view_ = home_, moved = true;
    if (p) save_screenshot("strata-view-" + std::to_string(static_cast<long>(std::time(nullptr))) + ".png");
    if (tab) panel_visible_ = !panel_visible_, changed(false);
    if (b && mode_ == CompareMode::toggle) show_b_ = !show_b_, compose_shown();
  }
  if (moved) changed(true);
  (void)now;
}

// ---------------------------------------------------------------------------------------------------------
// Output

bool ViewerApp::save_screenshot(const std::filesystem::path& path) {
  if (shown_.first.frame.image.width == 0) return false;
  write_png(path, shown_.first.frame.image, shown_.first.background);
  write_exr(std::filesystem::path(path).replace_extension(".exr"), shown_.first.frame.image);
  return true;
}

void ViewerApp::save_view(const std::filesystem::path& path) {
  const Image& image = shown_.first.frame.image;
  if (image.width == 0) throw Error("nothing rendered yet to save");
  const MethodSet& shown = mode_ == CompareMode::b_vs_reference ? b_ : a_;
  write_view_scene(path, view_scene(compose(shown.render), view_, image.width, image.height, transfer_function()));
  std::filesystem::path picture = path;
  save_screenshot(picture.replace_extension(".png"));
}

nlohmann::json ViewerApp::timings_json() const {
  std::vector<double> moving, scales;
  for (const auto& f : timings_)
    if (f["moving"].get<bool>()) moving.push_back(f["total"].get<double>()), scales.push_back(f["scale"].get<double>());
  int fw = 0, fh = 0;
  glfwGetWindowSize(window_->window(), &fw, &fh);
  const SwapchainWindow::Area area = image_area();
  nlohmann::json j = {
      {"scene", options_.scene_file.string()},
      {"window", {fw, fh}},
      {"image_area", {area.x, area.y, area.w, area.h}},
      {"budget_s", budget_.budget()},
      {"orbit_degrees", options_.orbit_degrees},
      {"frames", timings_},
      {"moving_frames", moving.size()},
      {"median_moving_s", median(moving)},
      {"median_moving_scale", median(scales)},
      {"refined_after_s", refined_after_},
      {"refine_s", refine_time_},
      {"cancelled_refinements", first_->cancelled() + second_->cancelled()},
      {"panel_error", panel_error_},
      {"colour_map", colour_note_},
      {"methods", {{"A", toml_to_json(a_.render)}, {"A_label", a_label_}}},
      {"view", to_string(mode_)},
      {"load_average", {{"before", load_before_}, {"after", load_average()}}},
      {"provenance", provenance()},
  };
  j["provenance"]["vulkan_device"] = window_->vulkan().describe();
  if (second_active()) {
    j["methods"]["B"] = toml_to_json(b_.render);
    j["divider_px"] = area.x + int(std::lround(divider_ * shown_.width)) * area.w / std::max(1, shown_.width);
    j["divider_image_px"] = int(std::lround(divider_ * shown_.width));
    if (shown_.figures) {
      const bool ref = mode_ == CompareMode::a_vs_reference || mode_ == CompareMode::b_vs_reference;
      j["comparison"] = to_json(*shown_.figures);
      j["comparison"]["truth"] = ref ? "reference" : "A";
      j["comparison"]["test"] = mode_ == CompareMode::b_vs_reference ? "B" : ref ? "A" : "B";
      j["comparison"]["difference_top"] = shown_.top;
      j["comparison"]["width"] = shown_.width;
      j["comparison"]["height"] = shown_.height;
    }
  }
  j["camera"] = {{"target", {view_.target->x, view_.target->y, view_.target->z}},
                 {"direction", {view_.direction.x, view_.direction.y, view_.direction.z}},
                 {"up", {view_.up.x, view_.up.y, view_.up.z}},
                 {"height", *view_.height}};
  return j;
}

// The scripted run's outputs once the view is refined; the exit status.
int ViewerApp::finish_scripted() {
  if (!shown_.first.error.empty()) {
    std::fprintf(stderr, "strata-view: error: %s\n", shown_.first.error.c_str());
    return 1;
  }
  if (!options_.save_view.empty()) save_view(options_.save_view);
  if (!options_.timings.empty()) std::ofstream(options_.timings) << timings_json().dump(2) << "\n";
  if (!options_.window_shot.empty()) {
    // One more frame, captured as shown.
    window_->capture_next_frame(options_.window_shot.string());
    glfwPollEvents();
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    draw_panel();
    draw_overlay();
    ImGui::Render();
    window_->present(shown_.rgba8, shown_.width, shown_.height, image_area());
  }
  if (!options_.screenshot.empty()) {
    // The scene's own view at the scene's own size, refined, as `strata render` would write it.
    RenderWorker::Request r;
    r.scene = compose(a_.render);
    r.camera = home_;
    r.width = base_scene_.width;
    r.height = base_scene_.height;
    r.refine = true;
    r.id = ++serial_;
    first_->take();
    first_->post(std::move(r));
    std::optional<RenderWorker::Result> got;
    while (!(got = first_->take())) glfwWaitEventsTimeout(0.1);
    if (!got->error.empty()) {
      std::fprintf(stderr, "strata-view: error: %s\n", got->error.c_str());
      return 1;
    }
    write_png(options_.screenshot, got->frame.image, got->background);
    write_exr(std::filesystem::path(options_.screenshot).replace_extension(".exr"), got->frame.image);
  }
  return 0;
}

int ViewerApp::run() {
  int status = 0;
  while (!window_->should_close()) {
    const bool busy = moving_ || dragging_ || script_ != Script::none || opening_.valid() || !refined_;
    // Sleep until an event (the workers post one with each frame) rather than spin: the two cores are
    // the renderer's.
    glfwWaitEventsTimeout(busy ? 0.02 : 0.25);
    const double now = glfwGetTime();
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    finish_open();
    if (script_ == Script::none) {
      handle_input(now);
      for (const std::string& p : g_dropped) open(p);
      g_dropped.clear();
    }
    const uint64_t shown_before = displayed_id_;
    collect(now);
    const bool new_frame = displayed_id_ != shown_before;
    ++frames_seen_;
    // Scripted: settle on the scene's view first, then orbit a step per displayed frame (as a drag
    // would), then let go and rest until refined.
    if (script_ == Script::settle && !options_.open.empty() && !opened_ && refined_ && !opening_.valid()) {
      open(options_.open);
      opened_ = true;
    }
    if (script_ == Script::settle && refined_ && !opening_.valid() && frames_seen_ >= std::max(1, options_.frames)) {
      if (options_.orbit > 0) {
        script_ = Script::orbit;
        timings_.clear();
      } else {
        script_ = Script::done;
      }
    }
    if (script_ == Script::orbit && (new_frame || orbit_done_ == 0)) {
      if (orbit_done_ < options_.orbit) {
        const Camera c = orbit(make_camera(view_, 64, 64, mesh_.stats), options_.orbit_degrees);
        view_.direction = c.direction;
        changed(true);
        dragging_ = true;
        ++orbit_done_;
        last_move_ = now;
      } else if (new_frame) {
        dragging_ = false;  // let go
        moving_ = false;
        script_ = Script::rest;
      }
    }
    if (script_ == Script::rest && options_.interrupt && !interrupted_ && posted_.refine && plan_.empty() &&
        first_->working_on() == posted_.serial) {
      // A new move while the refinement runs: it must be cancelled, and the next one still right.
      const Camera c = orbit(make_camera(view_, 64, 64, mesh_.stats), options_.orbit_degrees);
      view_.direction = c.direction;
      changed(true);
      dragging_ = true;
      last_move_ = now;
      interrupted_ = true;
      script_ = Script::orbit;
    }
    if (script_ == Script::rest && refined_) script_ = Script::done;
    schedule(now);
    draw_panel();
    draw_overlay();
    ImGui::Render();
    // Present only what changed, and input at most 30 times a second: on lavapipe every present is CPU
    // work taken from the renderer.
    const ImGuiIO& io = ImGui::GetIO();
    bool input = io.MouseDelta.x != 0 || io.MouseDelta.y != 0 || io.MouseWheel != 0 || io.InputQueueCharacters.Size > 0;
    for (bool down : io.MouseDown) input |= down;
    for (bool down : io.KeysDown) input |= down;
    if (new_frame || (input && now - last_present_ >= 1.0 / 30.0) || now - last_present_ >= 0.25) {
      window_->present(shown_.rgba8, shown_.width, shown_.height, image_area());
      last_present_ = now;
    }
    if (script_ == Script::done) {
      status = finish_scripted();
      break;
    }
  }
  if (options_.validation && window_->vulkan().validation_messages() > 0) {
    std::fprintf(stderr, "strata-view: the Vulkan validation layer reported %zu message(s)\n", window_->vulkan().validation_messages());
    return 3;
  }
  return status;
}

}  // namespace strata
