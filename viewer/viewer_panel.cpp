// The panel of strata-view: docked at the window's left, every section a collapsing header.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <GLFW/glfw3.h>
#include <imgui.h>

#include "core/compositor.hpp"
#include "core/config.hpp"
#include "core/projector.hpp"
#include "core/sorter.hpp"
#include "viewer/colour_maps.hpp"
#include "viewer/view_scene.hpp"
#include "viewer/viewer_app.hpp"

namespace strata {

namespace {

// Whole transfer functions (colour and opacity), beside the colour maps below.
struct Preset {
  const char* name;
  const char* points;
};
constexpr Preset kTransferFunctions[] = {
    {"DESIGN.md example", "[[0.0, 0.05, 0.05, 0.30, 0.0], [0.5, 0.20, 0.90, 0.30, 2.0], [1.0, 1.00, 0.15, 0.05, 8.0]]"},
    {"narrow band", "[[0.0, 0.1, 0.1, 0.6, 0.05], [0.49, 0.1, 0.1, 0.6, 0.05], [0.5, 1.0, 0.2, 0.0, 120.0], [0.51, 0.1, 0.1, 0.6, 0.05], "
                    "[1.0, 0.9, 0.9, 0.2, 0.5]]"},
};

template <class Module>
std::vector<std::string> names() {
  std::vector<std::string> out;
  for (const auto* e : Registry<Module>::instance().entries()) out.push_back(e->name);
  return out;
}

std::string methods_line(const Scene& s) {
  std::string c = s.compositor.name;
  if (const auto* m = s.compositor.params.get("method")) c += " " + m->value_or(std::string());
  if (const auto* f = s.compositor.params.get("fused"); f && f->value_or(false)) c += " fused";
  return s.projector.name + " + " + s.sorter.name + " + " + c;
}

// An array's name from the reader's description, "laplace (point, 1 component)".
std::string array_name(const std::string& described) { return described.substr(0, described.find(" (")); }

void red(const std::string& text) { ImGui::TextColored(ImVec4(1.0f, 0.35f, 0.3f, 1.0f), "%s", text.c_str()); }

}  // namespace

void ViewerApp::draw_panel() {
  if (!panel_visible_) return;
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(0, 0), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(panel_width_, io.DisplaySize.y), ImGuiCond_Appearing);
  ImGui::SetNextWindowSizeConstraints(ImVec2(180.0f, io.DisplaySize.y), ImVec2(std::max(180.0f, io.DisplaySize.x * 0.8f), io.DisplaySize.y));
  ImGui::Begin("strata-view", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoBringToFrontOnFocus);
  const float width = ImGui::GetWindowWidth();
  if (width != panel_width_) panel_width_ = width, changed(false);  // the image area changed: same view, new size
  data_panel();
  methods_panel();
  compare_panel();
  frame_panel();
  transfer_function_panel();
  save_panel();
  ImGui::Separator();
  ImGui::TextWrapped("left drag: orbit, right drag: pan, wheel: zoom, R: reset, P: screenshot, Tab: panel, B: A/B (toggle view)");
  ImGui::End();
}

void ViewerApp::draw_overlay() {
  if (mode_ != CompareMode::split || shown_.width == 0) return;
  const SwapchainWindow::Area area = image_area();
  const float fx = ImGui::GetIO().DisplayFramebufferScale.x > 0 ? ImGui::GetIO().DisplayFramebufferScale.x : 1.0f;
  const float x = (area.x + float(std::lround(divider_ * shown_.width)) * area.w / shown_.width) / fx;
  ImDrawList* d = ImGui::GetBackgroundDrawList();
  d->AddLine(ImVec2(x, 0), ImVec2(x, area.h / fx), IM_COL32(255, 255, 255, 200), 1.0f);
  const float mid = area.h / fx * 0.5f;
  d->AddCircleFilled(ImVec2(x, mid), 5.0f, IM_COL32(255, 255, 255, 200));
  d->AddText(ImVec2(x - 18.0f, mid - 7.0f), IM_COL32(255, 255, 255, 230), "A");
  d->AddText(ImVec2(x + 10.0f, mid - 7.0f), IM_COL32(255, 255, 255, 230), "B");
}

void ViewerApp::data_panel() {
  if (!ImGui::CollapsingHeader("data", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::TextWrapped("%s: %zu cells, %zu points", scene_name_.c_str(), mesh_.mesh->tets.size(), mesh_.stats.points);
  ImGui::SetNextItemWidth(-60);
  const bool enter = ImGui::InputTextWithHint("##path", "mesh or scene file (or drop one)", path_field_, sizeof path_field_,
                                              ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if ((ImGui::Button("open") || enter) && path_field_[0]) open(path_field_);
  const std::string current = mesh_.mesh->scalar_name;
  if (base_scene_.mesh.path.empty()) {
    ImGui::Text("generated: %s", current.c_str());
  } else if (!mesh_.info.arrays.empty() && ImGui::BeginCombo("scalar", current.c_str())) {
    for (const std::string& a : mesh_.info.arrays)
      if (ImGui::Selectable(a.c_str(), array_name(a) == current) && array_name(a) != current)
        open(base_scene_.mesh.path.string(), array_name(a));
    ImGui::EndCombo();
  }
  if (opening_.valid()) ImGui::TextDisabled("%s", panel_note_.c_str());
  if (!panel_error_.empty()) {
    ImGui::PushTextWrapPos(0.0f);
    red(panel_error_);
    ImGui::PopTextWrapPos();
  }
}

void ViewerApp::module_editor(MethodSet& set, const char* id, const char* kind, const std::vector<std::string>& all) {
  const Scene& s = set.scene;
  const std::string key = kind;
  const ModuleChoice& m = key == "projector" ? s.projector : key == "sorter" ? s.sorter : s.compositor;
  ImGui::PushID(id);
  auto apply = [&](const std::string& assignment) {
    try {
      edit_methods(set, assignment);
      panel_error_.clear();
    } catch (const std::exception& e) {
      panel_error_ = e.what();
    }
  };
  if (ImGui::BeginCombo(kind, m.name.c_str())) {
    for (const auto& n : all)
      if (ImGui::Selectable(n.c_str(), n == m.name)) apply(key + "=" + n);
    ImGui::EndCombo();
  }
  const std::vector<ParamSpec>* specs = key == "projector" ? &ProjectorRegistry::instance().find(m.name).params
                                        : key == "sorter"  ? &SorterRegistry::instance().find(m.name).params
                                                           : &CompositorRegistry::instance().find(m.name).params;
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
        if (ImGui::InputDouble(label.c_str(), &v, 0, 0, "%.4g", ImGuiInputTextFlags_EnterReturnsTrue)) assignment = p.name + "=" + std::to_string(v);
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
    if (!assignment.empty()) apply(key + "." + assignment);
  }
  ImGui::Unindent();
  ImGui::PopID();
}

void ViewerApp::methods_panel() {
  if (!ImGui::CollapsingHeader("methods (A)", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::TextWrapped("A: %s", methods_line(a_.scene).c_str());
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
  ImGui::TextWrapped("(%s)", a_label_.c_str());
  ImGui::PopStyleColor();
  auto use = [&](const toml::table& render, const std::string& label) {
    try {
      set_methods(a_, render);
      a_label_ = label;
      budget_.reset();
      last_full_seconds_ = 0.0;
      changed(false);
    } catch (const std::exception& e) {
      panel_error_ = e.what();
    }
  };
  if (ImGui::Button("fastest exact")) {
    toml::table fast = *base_["render"].as_table();
    for (const auto& [k, v] : fast_.render) fast.insert_or_assign(k, v);
    use(fast, fast_.reason);
  }
  ImGui::SameLine();
  if (ImGui::Button("scene's own methods")) use(*base_["render"].as_table(), "the scene's own methods");
  if (ImGui::TreeNode("edit A")) {
    module_editor(a_, "A", "projector", names<Projector>());
    module_editor(a_, "A", "sorter", names<Sorter>());
    module_editor(a_, "A", "compositor", names<Compositor>());
    ImGui::TreePop();
  }
}

void ViewerApp::compare_panel() {
  if (!ImGui::CollapsingHeader("compare (B)", ImGuiTreeNodeFlags_DefaultOpen)) return;
  int mode = static_cast<int>(mode_);
  const char* labels[] = {"off", "split", "toggle", "|A - B|", "|A - exact|", "|B - exact|"};
  bool switched = false;
  for (int i = 0; i < 6; ++i) {
    if (i % 3) ImGui::SameLine();
    switched |= ImGui::RadioButton(labels[i], &mode, i);
  }
  if (switched && mode != static_cast<int>(mode_)) {
    mode_ = static_cast<CompareMode>(mode);
    budget_.reset();
    last_full_seconds_ = 0.0;
    changed(false);
  }
  if (mode_ == CompareMode::off) return;
  ImGui::TextWrapped("B: %s", methods_line(b_.scene).c_str());
  if (ImGui::Button("B = A")) {
    set_methods(b_, a_.render);
    changed(false);
  }
  ImGui::SameLine();
  if (ImGui::Button("B = scene's own")) {
    set_methods(b_, *base_["render"].as_table());
    changed(false);
  }
  if (ImGui::TreeNode("edit B")) {
    module_editor(b_, "B", "projector", names<Projector>());
    module_editor(b_, "B", "sorter", names<Sorter>());
    module_editor(b_, "B", "compositor", names<Compositor>());
    ImGui::TreePop();
  }
  if (mode_ == CompareMode::split) {
    float d = float(divider_);
    if (ImGui::SliderFloat("divider", &d, 0.0f, 1.0f, "%.2f")) divider_ = d, compose_shown();
    ImGui::TextDisabled("A left, B right; drag the line in the image");
  }
  if (mode_ == CompareMode::toggle) ImGui::Text("showing %s (B flips)", show_b_ ? "B" : "A");
  if (shown_.figures) {
    const bool ref = mode_ == CompareMode::a_vs_reference || mode_ == CompareMode::b_vs_reference;
    const char* test = mode_ == CompareMode::b_vs_reference ? "B" : ref ? "A" : "B";
    ImGui::Text("%s against %s, %d x %d:", test, ref ? "the exact reference" : "A", shown_.width, shown_.height);
    ImGui::Text("RMSE %.3g   max %.3g", shown_.figures->rmse, shown_.figures->max_abs);
    ImGui::Text("PSNR %.2f dB   off by > 1/255: %.2f%%", shown_.figures->psnr, 100.0 * shown_.figures->share_off_8bit);
  }
  if (mode_ == CompareMode::difference || mode_ == CompareMode::a_vs_reference || mode_ == CompareMode::b_vs_reference) {
    // The colour bar: the map's colours from 0 to the largest difference in the image.
    ImDrawList* dl = ImGui::GetWindowDrawList();
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float w = ImGui::GetContentRegionAvail().x, h = 12.0f;
    for (int i = 0; i < 64; ++i) {
      uint8_t c[3];
      difference_colour((i + 0.5) / 64.0, c);
      dl->AddRectFilled(ImVec2(p.x + w * i / 64, p.y), ImVec2(p.x + w * (i + 1) / 64 + 1, p.y + h), IM_COL32(c[0], c[1], c[2], 255));
    }
    ImGui::Dummy(ImVec2(w, h));
    ImGui::Text("0");
    ImGui::SameLine(std::max(0.0f, w - 90.0f));
    ImGui::Text("%.3g", shown_.top);
    ImGui::TextDisabled("largest |difference| over R, G, B, A per pixel");
  }
}

void ViewerApp::frame_panel() {
  if (!ImGui::CollapsingHeader("frame", ImGuiTreeNodeFlags_DefaultOpen)) return;
  float budget_ms = float(budget_.budget() * 1e3);
  if (ImGui::InputFloat("budget ms", &budget_ms, 1.0f, 10.0f, "%.0f", ImGuiInputTextFlags_EnterReturnsTrue) && budget_ms > 1.0f)
    budget_.set_budget(budget_ms / 1e3);
  std::vector<float> w = fps_window_;
  std::sort(w.begin(), w.end());
  const float mid = w.empty() ? 0.0f : w[w.size() / 2];
  const char* state = moving_ || dragging_ ? "moving" : refined_ ? "refined" : "refining";
  ImGui::Text("%s, scale %.2f", state, shown_.first.scale);
  if (mid > 0) ImGui::Text("moving: %.1f frames/s (median of the last %zu)", 1.0f / mid, w.size());
  if (shown_.first.frame.image.width == 0) return;
  const Image& im = shown_.first.frame.image;
  const PhaseTimes& p = shown_.first.frame.phases;
  ImGui::Text("%d x %d, %s%.0f ms", im.width, im.height, second_active() ? "A " : "", shown_.first.seconds * 1e3);
  ImGui::Text("project %.1f  upload %.1f  sort %.1f ms", p.project * 1e3, p.upload * 1e3, p.sort * 1e3);
  ImGui::Text("composite %.1f  assemble %.1f ms", p.composite * 1e3, p.assemble * 1e3);
  if (second_active() && shown_.second.frame.image.width > 0) {
    const PhaseTimes& q = shown_.second.frame.phases;
    ImGui::Text("%s %.0f ms: project %.1f sort %.1f composite %.1f", mode_ == CompareMode::a_vs_reference || mode_ == CompareMode::b_vs_reference ? "exact" : "B",
                shown_.second.seconds * 1e3, q.project * 1e3, q.sort * 1e3, q.composite * 1e3);
  }
  const FrameStats& st = shown_.first.frame.stats;
  ImGui::Text("%zu segments, longest list %zu", st.segments, st.longest_list);
  ImGui::Text("inversions left by the sorter: %zu", st.inversions);
  if (!shown_.first.error.empty()) {
    ImGui::PushTextWrapPos(0.0f);
    red(shown_.first.error);
    ImGui::PopTextWrapPos();
  }
}

void ViewerApp::transfer_function_panel() {
  if (!ImGui::CollapsingHeader("transfer function")) return;
  std::vector<ControlPoint> pts = transfer_function().points();
  auto set_points = [&](const std::vector<ControlPoint>& p) {
    try {
      edit_scene("transfer_function.points=" + points_toml(p));
    } catch (const std::exception& e) {
      panel_error_ = e.what();
    }
  };
  if (ImGui::BeginCombo("colour map", "ParaView preset...")) {
    for (const ColourMapPreset& c : colour_map_presets())
      if (ImGui::Selectable(c.name)) {
        try {
          apply_colour_map_preset(c.name);
        } catch (const std::exception& e) {
          panel_error_ = e.what();
        }
      }
    ImGui::EndCombo();
  }
  if (!colour_note_.empty()) ImGui::TextDisabled("%s", colour_note_.c_str());
  if (ImGui::BeginCombo("function", "preset...")) {
    for (const auto& p : kTransferFunctions)
      if (ImGui::Selectable(p.name)) {
        edit_scene(std::string("transfer_function.points=") + p.points);
        colour_note_.clear();
      }
    ImGui::EndCombo();
  }
  const TransferFunction tf = transfer_function();
  ImGui::Text("range %.4g .. %.4g, %zu points", tf.range_min(), tf.range_max(), pts.size());
  bool changed_points = false;
  int remove = -1;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ImGui::PushID(static_cast<int>(i));
    float v[5] = {float(pts[i].s), float(pts[i].r), float(pts[i].g), float(pts[i].b), float(pts[i].tau)};
    ImGui::SetNextItemWidth(60);
    bool edited = ImGui::DragFloat("##s", &v[0], 0.005f, 0.0f, 1.0f, "s %.3f");
    ImGui::SameLine();
    edited |= ImGui::ColorEdit3("##c", &v[1], ImGuiColorEditFlags_NoInputs);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(80);
    edited |= ImGui::DragFloat("##tau", &v[4], 0.05f, 0.0f, 1000.0f, "tau %.2f");
    ImGui::SameLine();
    if (ImGui::SmallButton("x") && pts.size() > 1) remove = static_cast<int>(i);
    if (edited) pts[i] = {v[0], v[1], v[2], v[3], v[4]}, changed_points = true;
    ImGui::PopID();
  }
  if (ImGui::SmallButton("add point")) {
    pts.push_back(pts.back());
    pts.back().s = std::min(1.0, pts.back().s + 0.05);
    changed_points = true;
  }
  if (remove >= 0) pts.erase(pts.begin() + remove), changed_points = true;
  if (changed_points) {
    std::stable_sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.s < b.s; });
    set_points(pts);
    colour_note_.clear();
  }
}

void ViewerApp::save_panel() {
  if (!ImGui::CollapsingHeader("save view")) return;
  ImGui::SetNextItemWidth(-60);
  ImGui::InputText("##save", save_field_, sizeof save_field_);
  ImGui::SameLine();
  if (ImGui::Button("save")) {
    try {
      save_view(save_field_);
      panel_note_ = std::string("saved ") + save_field_ + " and its image";
      panel_error_.clear();
    } catch (const std::exception& e) {
      panel_error_ = e.what();
    }
  }
  ImGui::TextDisabled("a scene that `strata render` reproduces");
  if (!opening_.valid() && !panel_note_.empty()) ImGui::TextDisabled("%s", panel_note_.c_str());
}

}  // namespace strata
