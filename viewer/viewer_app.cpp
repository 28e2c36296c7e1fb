#include "viewer/viewer_app.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include <GLFW/glfw3.h>
#include <glm/geometric.hpp>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>

#include "core/compositor.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/pipeline/provenance.hpp"
#include "core/projector.hpp"
#include "core/sorter.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "viewer/swapchain_window.hpp"

namespace strata {

namespace {

// Transfer-function presets (normalised s, r, g, b, tau).
struct Preset {
  const char* name;
  const char* points;
};
constexpr Preset kPresets[] = {
    {"DESIGN.md example", "[[0.0, 0.05, 0.05, 0.30, 0.0], [0.5, 0.20, 0.90, 0.30, 2.0], [1.0, 1.00, 0.15, 0.05, 8.0]]"},
    {"narrow band", "[[0.0, 0.1, 0.1, 0.6, 0.05], [0.49, 0.1, 0.1, 0.6, 0.05], [0.5, 1.0, 0.2, 0.0, 120.0], [0.51, 0.1, 0.1, 0.6, 0.05], "
                    "[1.0, 0.9, 0.9, 0.2, 0.5]]"},
    {"grey ramp", "[[0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0, 4.0]]"},
    {"hot", "[[0.0, 0.0, 0.0, 0.0, 0.0], [0.4, 0.8, 0.1, 0.0, 1.0], [0.7, 1.0, 0.7, 0.0, 3.0], [1.0, 1.0, 1.0, 0.9, 8.0]]"},
};

std::vector<uint8_t> to_rgba8(const Image& image, const glm::dvec3& background) {
  const std::vector<uint8_t> rgb = to_rgb8(image, background);
  std::vector<uint8_t> out(rgb.size() / 3 * 4);
  for (std::size_t i = 0, j = 0; i < rgb.size(); i += 3, j += 4) out[j] = rgb[i], out[j + 1] = rgb[i + 1], out[j + 2] = rgb[i + 2], out[j + 3] = 255;
  return out;
}

template <class Module>
std::vector<std::string> names() {
  std::vector<std::string> out;
  for (const auto* e : Registry<Module>::instance().entries()) out.push_back(e->name);
  return out;
}

}  // namespace

ViewerApp::ViewerApp(const ViewerOptions& o) : options_(o) {
  scene_ = load_scene(o.scene_file, o.sets);
  table_ = scene_.table;
  if (o.width > 0) set("image.width=" + std::to_string(o.width));
  if (o.height > 0) set("image.height=" + std::to_string(o.height));
  window_ = std::make_unique<SwapchainWindow>(scene_.width, scene_.height + 0, "strata-view: " + o.scene_file.filename().string(),
                                              o.device, o.validation);
  worker_ = std::make_unique<RenderWorker>(scene_, window_->vulkan());
  const Camera c = make_camera(scene_.camera, scene_.width, scene_.height, worker_->mesh_stats());
  home_.target = c.target;
  home_.direction = c.direction;
  home_.up = scene_.camera.up;
  home_.height = c.world_height;
  view_ = home_;
  request(full_scale_);
}

ViewerApp::~ViewerApp() {
  worker_.reset();
  window_.reset();
}

void ViewerApp::set(const std::string& assignment) {
  toml::table t = table_;
  apply_override(t, assignment);
  scene_ = parse_scene(t, ".");  // a bad edit throws before it replaces anything
  table_ = std::move(t);
}

void ViewerApp::request(double scale) {
  const bool full = scale >= full_scale_;
  const uint64_t id = view_version_ * 2 + (full ? 1 : 0);
  if (id == requested_) return;
  requested_ = id;
  worker_->post({table_, view_, scale, id});
}

void ViewerApp::handle_input() {
  ImGuiIO& io = ImGui::GetIO();
  bool moved = false;
  const double now = glfwGetTime();
  if (!io.WantCaptureMouse) {
    const glm::dvec3 right = glm::normalize(glm::cross(view_.direction, view_.up));
    const glm::dvec3 up = glm::cross(right, view_.direction);
    const double per_pixel = *view_.height / std::max(1.0f, io.DisplaySize.y);
    if (io.MouseDown[0] && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      // Orbit about the target: around the scene's up for horizontal motion, around the right axis for
      // vertical motion, never over the pole.
      glm::dvec3 d = rotate_about(view_.direction, glm::normalize(view_.up), -0.008 * io.MouseDelta.x);
      const glm::dvec3 tilted = rotate_about(d, glm::normalize(glm::cross(d, view_.up)), -0.008 * io.MouseDelta.y);
      if (std::abs(glm::dot(glm::normalize(tilted), glm::normalize(view_.up))) < 0.995) d = tilted;
      view_.direction = glm::normalize(d);
      moved = true;
    }
    if ((io.MouseDown[1] || io.MouseDown[2]) && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      *view_.target += (-double(io.MouseDelta.x) * right + double(io.MouseDelta.y) * up) * per_pixel;
      moved = true;
    }
    if (io.MouseWheel != 0) {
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
  static bool r_was = false, p_was = false;
  const bool r_pressed = pressed(GLFW_KEY_R, r_was), p_pressed = pressed(GLFW_KEY_P, p_was);
  if (!io.WantCaptureKeyboard) {
    if (r_pressed) view_ = home_, moved = true;
    if (p_pressed) {
      const std::string name = "strata-view-" + std::to_string(static_cast<long>(std::time(nullptr))) + ".png";
      save_screenshot(name);
    }
  }
  if (moved) {
    ++view_version_;
    last_motion_ = now;
    request(full_scale_ * 0.25);
  } else if (now - last_motion_ > 0.25) {
    request(full_scale_);
  }
}

void ViewerApp::module_panel(const char* kind, const char* key, const std::vector<std::string>& all) {
  const ModuleChoice& m = std::string(key) == "projector" ? scene_.projector : std::string(key) == "sorter" ? scene_.sorter : scene_.compositor;
  if (ImGui::BeginCombo(kind, m.name.c_str())) {
    for (const auto& n : all)
      if (ImGui::Selectable(n.c_str(), n == m.name)) {
        try {
          set(std::string("render.") + key + "=" + n);
          ++view_version_;
          panel_error_.clear();
        } catch (const std::exception& e) {
          panel_error_ = e.what();
        }
      }
    ImGui::EndCombo();
  }
  const std::vector<ParamSpec>* specs = nullptr;
  if (std::string(key) == "projector") specs = &ProjectorRegistry::instance().find(m.name).params;
  else if (std::string(key) == "sorter") specs = &SorterRegistry::instance().find(m.name).params;
  else specs = &CompositorRegistry::instance().find(m.name).params;
  ImGui::Indent();
  for (const ParamSpec& p : *specs) {
    const std::string label = p.name + "##" + key;
    const toml::node* given = m.params.get(p.name);
    std::string assignment;
    switch (p.default_value.index()) {
      case 0: {
        bool v = given && given->value<bool>() ? *given->value<bool>() : std::get<bool>(p.default_value);
        if (ImGui::Checkbox(label.c_str(), &v)) assignment = p.name + "=" + (v ? "true" : "false");
        break;
      }
      case 1: {
        int v = static_cast<int>(given && given->value<int64_t>() ? *given->value<int64_t>() : std::get<int64_t>(p.default_value));
        if (ImGui::InputInt(label.c_str(), &v, 1, 8, ImGuiInputTextFlags_EnterReturnsTrue)) assignment = p.name + "=" + std::to_string(v);
        break;
      }
      case 2: {
        double v = given && given->value<double>() ? *given->value<double>() : std::get<double>(p.default_value);
        if (ImGui::InputDouble(label.c_str(), &v, 0, 0, "%.4g", ImGuiInputTextFlags_EnterReturnsTrue))
          assignment = p.name + "=" + std::to_string(v);
        break;
      }
      case 3: {
        const std::string v = given && given->value<std::string>() ? *given->value<std::string>() : std::get<std::string>(p.default_value);
        if (!p.choices.empty() && ImGui::BeginCombo(label.c_str(), v.c_str())) {
          for (const auto& c : p.choices)
            if (ImGui::Selectable(c.c_str(), c == v)) assignment = p.name + "=\"" + c + "\"";
          ImGui::EndCombo();
        }
        break;
      }
    }
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", p.help.c_str());
    if (!assignment.empty()) {
      try {
        set(std::string("render.") + key + "." + assignment);
        ++view_version_;
        panel_error_.clear();
      } catch (const std::exception& e) {
        panel_error_ = e.what();
      }
    }
  }
  ImGui::Unindent();
}

void ViewerApp::transfer_function_panel() {
  if (ImGui::BeginCombo("preset", "choose...")) {
    for (const auto& p : kPresets)
      if (ImGui::Selectable(p.name)) {
        set(std::string("transfer_function.points=") + p.points);
        ++view_version_;
      }
    ImGui::EndCombo();
  }
  std::vector<ControlPoint> pts = scene_.tf_points ? *scene_.tf_points : TransferFunction::default_points();
  bool changed = false;
  int remove = -1;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ImGui::PushID(static_cast<int>(i));
    float v[5] = {float(pts[i].s), float(pts[i].r), float(pts[i].g), float(pts[i].b), float(pts[i].tau)};
    ImGui::SetNextItemWidth(60);
    changed |= ImGui::DragFloat("##s", &v[0], 0.005f, 0.0f, 1.0f, "s %.3f");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(150);
    changed |= ImGui::ColorEdit3("##c", &v[1], ImGuiColorEditFlags_NoInputs);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(80);
    changed |= ImGui::DragFloat("##tau", &v[4], 0.05f, 0.0f, 1000.0f, "tau %.2f");
    ImGui::SameLine();
    if (ImGui::SmallButton("x") && pts.size() > 1) remove = static_cast<int>(i);
    pts[i] = {v[0], v[1], v[2], v[3], v[4]};
    ImGui::PopID();
  }
  if (ImGui::SmallButton("add point")) {
    pts.push_back(pts.back());
    pts.back().s = std::min(1.0, pts.back().s + 0.05);
    changed = true;
  }
  if (remove >= 0) pts.erase(pts.begin() + remove), changed = true;
  if (changed) {
    std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.s < b.s; });
    std::string text = "[";
    for (std::size_t i = 0; i < pts.size(); ++i) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s[%.6g, %.6g, %.6g, %.6g, %.6g]", i ? ", " : "", pts[i].s, pts[i].r, pts[i].g, pts[i].b, pts[i].tau);
      text += buf;
    }
    try {
      set("transfer_function.points=" + text + "]");
      ++view_version_;
    } catch (const std::exception& e) {
      panel_error_ = e.what();
    }
  }
}

void ViewerApp::draw_panel() {
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(370, std::max(200.0f, ImGui::GetIO().DisplaySize.y - 16)), ImGuiCond_FirstUseEver);
  ImGui::Begin("strata");
  if (ImGui::CollapsingHeader("methods", ImGuiTreeNodeFlags_DefaultOpen)) {
    module_panel("projector", "projector", names<Projector>());
    module_panel("sorter", "sorter", names<Sorter>());
    module_panel("compositor", "compositor", names<Compositor>());
    float s = static_cast<float>(full_scale_);
    if (ImGui::SliderFloat("resolution", &s, 0.25f, 1.0f, "%.2f")) full_scale_ = s, ++view_version_;
  }
  if (ImGui::CollapsingHeader("transfer function")) transfer_function_panel();
  if (ImGui::CollapsingHeader("frame", ImGuiTreeNodeFlags_DefaultOpen) && shown_.image.width > 0) {
    const PhaseTimes& p = shown_.frame.phases;
    ImGui::Text("%d x %d%s", shown_.image.width, shown_.image.height, shown_.scale < full_scale_ ? " (moving)" : "");
    ImGui::Text("project %.1f  upload %.1f  sort %.1f ms", p.project * 1e3, p.upload * 1e3, p.sort * 1e3);
    ImGui::Text("composite %.1f  assemble %.1f  total %.1f ms", p.composite * 1e3, p.assemble * 1e3, p.total() * 1e3);
    const FrameStats& st = shown_.frame.stats;
    ImGui::Text("%zu segments, longest list %zu", st.segments, st.longest_list);
    ImGui::Text("inversions left by the sorter: %zu", st.inversions);
  }
  const std::string error = !panel_error_.empty() ? panel_error_ : shown_.error;
  if (!error.empty()) ImGui::TextColored(ImVec4(1.0f, 0.35f, 0.3f, 1.0f), "%s", error.c_str());
  ImGui::TextDisabled("left drag: orbit, right drag: pan, wheel: zoom, R: reset, P: screenshot");
  ImGui::End();
}

bool ViewerApp::save_screenshot(const std::filesystem::path& path) {
  if (shown_.image.width == 0) return false;
  write_png(path, shown_.image, shown_.background);
  write_exr(std::filesystem::path(path).replace_extension(".exr"), shown_.image);
  return true;
}

int ViewerApp::run() {
  int frame = 0;
  while (!window_->should_close()) {
    glfwPollEvents();
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    if (options_.frames == 0) handle_input();
    // Scripted: the first frame as if the view were moving (reduced), then at rest (full).
    else request(timings_.empty() ? full_scale_ * 0.25 : full_scale_);
    if (auto r = worker_->take()) {
      if (!r->error.empty() || r->image.width > 0) {
        const PhaseTimes& p = r->frame.phases;
        timings_.push_back({{"width", r->image.width}, {"height", r->image.height}, {"scale", r->scale},
                            {"phases", {{"project", p.project}, {"upload", p.upload}, {"sort", p.sort}, {"composite", p.composite},
                                        {"assemble", p.assemble}}},
                            {"total", p.total()}});
      }
      if (r->image.width > 0) {
        shown_ = std::move(*r);
        rgba8_ = to_rgba8(shown_.image, shown_.background);
        full_done_ = shown_.id == view_version_ * 2 + 1;
      } else {
        shown_.error = r->error;
      }
    }
    draw_panel();
    ImGui::Render();
    window_->present(rgba8_, shown_.image.width, shown_.image.height);
    ++frame;
    if (options_.frames > 0 && frame >= options_.frames && full_done_ && !worker_->busy()) {
      if (!shown_.error.empty()) {
        std::fprintf(stderr, "strata-view: error: %s\n", shown_.error.c_str());
        return 1;
      }
      if (!options_.screenshot.empty() && !save_screenshot(options_.screenshot)) return 1;
      if (!options_.timings.empty()) {
        nlohmann::json j = {{"scene", options_.scene_file.string()}, {"frames", timings_}, {"provenance", provenance()}};
        j["provenance"]["vulkan_device"] = window_->vulkan().describe();
        std::ofstream(options_.timings) << j.dump(2) << "\n";
      }
      if (!options_.window_shot.empty() && frame > 0) {
        // One more frame, captured as shown.
        window_->capture_next_frame(options_.window_shot.string());
        glfwPollEvents();
        ImGui_ImplVulkan_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        draw_panel();
        ImGui::Render();
        window_->present(rgba8_, shown_.image.width, shown_.image.height);
      }
      break;
    }
  }
  if (options_.validation && window_->vulkan().validation_messages() > 0) {
    std::fprintf(stderr, "strata-view: the Vulkan validation layer reported %zu message(s)\n", window_->vulkan().validation_messages());
    return 3;
  }
  return 0;
}

}  // namespace strata
