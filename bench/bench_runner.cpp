#include "bench/bench_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "bench/copy_bandwidth.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/image.hpp"
#include "core/mesh/mesh_reader.hpp"
#include "core/mesh/mesh_source.hpp"
#include "core/pipeline/pipeline.hpp"
#include "core/pipeline/provenance.hpp"
#include "core/vulkan/vulkan_context.hpp"

namespace strata::bench {

namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;
namespace fs = std::filesystem;

// A file-name-safe name for a run or scene.
std::string slug(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

// Peak resident memory since the last reset (Linux: VmHWM, reset by writing 5 to clear_refs).
void reset_peak_rss() {
  std::ofstream("/proc/self/clear_refs") << "5";
}
double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0.0;
}

void write_raw(const fs::path& path, const void* data, std::size_t bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out) throw Error(path.string() + ": cannot write");
}

void write_json(const fs::path& path, const json& j) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(1) << "\n";
    if (!out) throw Error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, path);
}

void write_csv(const fs::path& path, const json& runs) {
  std::ofstream out(path);
  out << "id,scene,method,group,key,value,status,project_s,upload_s,sort_s,composite_s,assemble_s,total_s,tets,segments,"
         "covered_pixels,longest_list,inversions,rmse,max_abs,psnr,share_off_8bit,tets_per_s,segments_per_s,peak_rss_mb\n";
  auto q = [](const std::string& s) { return "\"" + s + "\""; };
  for (const auto& r : runs) {
    out << q(r["id"]) << "," << q(r["scene"]) << "," << q(r["method"]) << "," << q(r["group"]) << "," << q(r["key"]) << ","
        << q(r["value"]) << "," << r["status"].get<std::string>();
    if (r["status"] == "ok") {
      for (const char* p : {"project", "upload", "sort", "composite", "assemble"}) out << "," << r["phases"][p].get<double>();
      out << "," << r["total_s"].get<double>();
      for (const char* k : {"tets", "segments", "covered_pixels", "longest_list", "inversions"}) out << "," << r["stats"][k];
      for (const char* k : {"rmse", "max_abs", "psnr", "share_off_8bit"}) out << "," << (r["accuracy"][k].is_null() ? "inf" : r["accuracy"][k].dump());
      out << "," << r["tets_per_s"] << "," << r["segments_per_s"] << "," << r["peak_rss_mb"];
    }
    out << "\n";
  }
}

// Accuracy figures scored as VTK's images are (bench/vtk_peer.py): the 8-bit PNG, colour over the
// background, against the truth's PNG, colour channels only, in [0, 1].
json accuracy_8bit(const Image& truth, const Image& test, const glm::dvec3& background) {
  const std::vector<uint8_t> a = to_rgb8(truth, background), b = to_rgb8(test, background);
  double sum = 0.0, worst = 0.0;
  std::size_t off = 0;
  for (std::size_t p = 0; p < a.size(); p += 3) {
    bool far = false;
    for (int c = 0; c < 3; ++c) {
      const double d = std::abs(double(a[p + c]) - double(b[p + c])) / 255.0;
      sum += d * d, worst = std::max(worst, d);
      far |= d > 1.5 / 255.0;
    }
    off += far;
  }
  const double rmse = a.empty() ? 0.0 : std::sqrt(sum / double(a.size()));
  return {{"rmse", rmse}, {"max_abs", worst}, {"psnr", rmse == 0.0 ? json(nullptr) : json(-20.0 * std::log10(rmse))},
          {"share_off_8bit", a.empty() ? 0.0 : double(off) / double(a.size() / 3)}};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void progress(std::size_t done, std::size_t total, double elapsed, const std::string& what) {
  const double eta = done ? elapsed / done * (total - done) : 0.0;
  const int width = 30, filled = total ? static_cast<int>(width * done / total) : width;
  std::fprintf(stderr, "\r[%s%s] %zu/%zu  eta %dm%02ds  %-60.60s", std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(), done, total, int(eta) / 60, int(eta) % 60, what.c_str());
  std::fflush(stderr);
}

}  // namespace

void run_bench(const Matrix& m, const BenchOptions& o) {
  fs::create_directories(o.out / "maps");
  fs::create_directories(o.out / "scenes");
  const fs::path results_path = o.out / "results.json";
  json results = {{"runs", json::array()}};
  if (!o.force && fs::exists(results_path)) {
    std::ifstream in(results_path);
    try {
      results = json::parse(in);
    } catch (const std::exception& e) {
      throw Error(results_path.string() + ": cannot resume, the results file is not valid JSON (" + e.what() + "); use --force");
    }
  }
  std::map<std::string, std::size_t> done;
  for (std::size_t i = 0; i < results["runs"].size(); ++i) done[results["runs"][i]["id"]] = i;

  std::unique_ptr<VulkanContext> vulkan;
  try {
    vulkan = std::make_unique<VulkanContext>(VulkanContext::Options{});
  } catch (const Error& e) {
    std::fprintf(stderr, "strata bench: no Vulkan device (%s); Vulkan methods will fail\n", e.what());
  }
  json machine = provenance();
  machine["vulkan_device"] = vulkan ? vulkan->describe() : json(nullptr);
  // The device's memory-bound limit for the report: 32 B a segment over this (copy_bandwidth.hpp).
  if (vulkan) machine["copy_bandwidth_bytes_per_s"] = copy_bandwidth(*vulkan);
  results["machine"] = machine;
  results["matrix"] = {{"file", m.file.string()}, {"repetitions", m.repetitions}, {"warmup", m.warmup}};
  // An entry that asks for a memory mode the shared context does not run gets a context of its own mode,
  // kept for the entries after it.
  std::map<std::string, std::unique_ptr<VulkanContext>> by_mode;
  auto context_for = [&](const Scene& scene) -> VulkanContext* {
    if (!vulkan || scene.memory == "auto" || scene.memory == to_string(vulkan->memory_mode())) return vulkan.get();
    auto& c = by_mode[scene.memory];
    if (!c) {
      VulkanContext::Options opt;
      opt.memory = scene.memory;
      c = std::make_unique<VulkanContext>(opt);
    }
    return c.get();
  };

  std::vector<const RunSpec*> todo;
  for (const auto& r : m.runs)
    if ((o.only.empty() || r.id.find(o.only) != std::string::npos) &&
        (o.force || !done.count(r.id) || (o.retry_failed && results["runs"][done[r.id]]["status"] != "ok")))
      todo.push_back(&r);

  // The truth of every scene an entry needs: the reference compositor on the scene's own lists (written
  // beside the scene for the report and VTK's scoring). An entry whose projector differs from its scene's
  // is measured against the truth of its own lists (truth_of, below).
  std::map<std::string, Image> truth;
  for (const auto& s : m.scenes) {
    bool needed = false;
    for (const RunSpec* r : todo) needed |= r->scene == s.name;
    if (!needed) continue;
    const fs::path dir = o.out / "scenes" / slug(s.name);
    fs::create_directories(dir);
    if (fs::exists(dir / "truth.exr") && !o.force) {
      truth[s.name] = read_exr(dir / "truth.exr");
      continue;
    }
    if (o.progress) std::fprintf(stderr, "truth of %s...\n", s.name.c_str());
    std::vector<std::string> sets = s.sets;
    sets.push_back("render.compositor=reference");
    sets.push_back("render.sorter=cpu");
    const Scene truth_scene = load_scene(s.file, sets);
    Pipeline p(truth_scene, context_for(truth_scene));
    p.record_list_lengths(true);
    const FrameResult f = p.render(0);
    write_exr(dir / "truth.exr", f.image);
    write_png(dir / "truth.png", f.image, p.scene().background);
    write_raw(dir / "depth.u32", f.list_lengths.data(), f.list_lengths.size() * sizeof(uint32_t));
    json rec = p.run_record(f);
    rec["image_size"] = {f.image.width, f.image.height};
    // For the VTK peer, which turns its camera as the entries do (vtk_peer.py).
    rec["orbit"] = s.orbit;
    write_json(dir / "scene.json", rec);
    write_vtk_legacy(dir / "mesh.vtk", p.mesh(), VtkEncoding::binary);
    truth[s.name] = f.image;
  }
  std::map<std::string, Image> own_truth;
  auto truth_of = [&](const SceneSpec& s, const RunSpec& r, const Scene& scene) -> const Image& {
    const Scene base = load_scene(s.file, s.sets);
    const std::string key = s.name + "\n" + scene.projector.name + "\n" + toml_to_json(scene.projector.params).dump();
    if (scene.projector.name == base.projector.name && toml_to_json(scene.projector.params) == toml_to_json(base.projector.params))
      return truth.at(s.name);
    if (!own_truth.count(key)) {
      std::vector<std::string> sets = r.sets;
      sets.push_back("render.compositor=reference");
      sets.push_back("render.sorter=cpu");
      const Scene own = load_scene(s.file, sets);
      Pipeline p(own, context_for(own));
      own_truth[key] = p.render(0).image;
    }
    return own_truth.at(key);
  };

  const auto start = Clock::now();
  for (std::size_t n = 0; n < todo.size(); ++n) {
    const RunSpec& r = *todo[n];
    if (o.progress) progress(n, todo.size(), std::chrono::duration<double>(Clock::now() - start).count(), r.id);
    const SceneSpec& s = *std::find_if(m.scenes.begin(), m.scenes.end(), [&](const auto& x) { return x.name == r.scene; });
    json entry = {{"id", r.id}, {"scene", r.scene}, {"method", r.method}, {"group", r.group}, {"key", r.key}, {"value", r.value},
                  {"sets", r.sets}};
    try {
      reset_peak_rss();
      const Scene scene = load_scene(s.file, r.sets);
      Pipeline p(scene, context_for(scene));
      std::vector<FrameResult> frames;
      if (r.orbit == 0.0) {
        for (int rep = 0; rep < r.repetitions; ++rep) {
          // Only the last frame's image is scored; the others' memory serves the next frame.
          if (!frames.empty()) p.recycle(std::move(frames.back().image));
          frames.push_back(p.render(rep == 0 ? m.warmup : 0));
        }
      } else {
        // A moving view: frame k of n turned by (k − n + 1)·orbit degrees, so the last, the one scored, is the
        // scene's own view (set from the scene again, bit for bit the truth's camera).
        const Camera base = p.camera();
        const int n = m.warmup + r.repetitions;
        for (int k = 0; k < n; ++k) {
          if (k + 1 < n) {
            const Camera c = orbit(base, (k - n + 1) * r.orbit);
            p.set_camera(CameraConfig{c.target, c.direction, c.up, c.world_height});
          } else {
            p.set_camera(scene.camera);
          }
          FrameResult f = p.render(0);
          if (k < m.warmup) {
            p.recycle(std::move(f.image));
            continue;
          }
          if (!frames.empty()) p.recycle(std::move(frames.back().image));
          frames.push_back(std::move(f));
        }
      }
      const FrameResult& last = frames.back();
      json phases, spread;
      double total = 0.0;
      for (const char* ph : {"project", "upload", "sort", "composite", "assemble"}) {
        std::vector<double> v;
        for (const auto& f : frames) {
          const PhaseTimes& t = f.phases;
          const std::string k = ph;
          v.push_back(k == "project" ? t.project : k == "upload" ? t.upload : k == "sort" ? t.sort : k == "composite" ? t.composite : t.assemble);
        }
        phases[ph] = median(v);
        spread[ph] = {*std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end())};
      }
      std::vector<double> totals;
      for (const auto& f : frames) totals.push_back(f.phases.total());
      total = median(totals);
      const Image& t = truth_of(s, r, scene);
      const Accuracy acc = compare_images(t, last.image);
      std::vector<float> err(t.pixels.size());
      for (std::size_t i = 0; i < err.size(); ++i) {
        float e = 0.0f;
        for (int c = 0; c < 4; ++c) e = std::max(e, std::abs(t.pixels[i][c] - last.image.pixels[i][c]));
        err[i] = e;
      }
      const std::string map = "maps/" + slug(r.id) + ".f32";
      write_raw(o.out / map, err.data(), err.size() * sizeof(float));
      if (m.keep_images) {
        fs::create_directories(o.out / "images");
        write_exr(o.out / "images" / (slug(r.id) + ".exr"), last.image);
        entry["image"] = "images/" + slug(r.id) + ".exr";
      }
      const json rec = p.run_record(last);
      entry["status"] = "ok";
      entry["phases"] = phases;
      entry["phases_spread"] = spread;
      entry["total_s"] = total;
      entry["total_spread"] = {*std::min_element(totals.begin(), totals.end()), *std::max_element(totals.begin(), totals.end())};
      entry["repetitions"] = r.repetitions;
      entry["orbit"] = r.orbit;
      entry["stats"] = rec["stats"];
      entry["accuracy"] = to_json(acc);
      entry["accuracy_8bit"] = accuracy_8bit(t, last.image, scene.background);
      entry["tets_per_s"] = phases["project"].get<double>() > 0 ? double(last.stats.tets) / phases["project"].get<double>() : 0.0;
      entry["segments_per_s"] = total > 0 ? double(last.stats.segments) / total : 0.0;
      entry["peak_rss_mb"] = peak_rss_mb();
      entry["modules"] = rec["modules"];
      if (rec.contains("work")) entry["work"] = rec["work"];
      entry["error_map"] = map;
      entry["image_size"] = {t.width, t.height};
      json prov = rec["provenance"];
      prov["scene_hash"] = fnv1a(rec["scene"].dump());
      entry["provenance"] = prov;
    } catch (const std::exception& e) {
      entry["status"] = "failed";
      entry["error"] = e.what();
    }
    if (done.count(r.id)) results["runs"][done[r.id]] = entry;
    else {
      done[r.id] = results["runs"].size();
      results["runs"].push_back(entry);
    }
    write_json(results_path, results);
    write_csv(o.out / "results.csv", results["runs"]);
  }
  if (o.progress) {
    progress(todo.size(), todo.size(), std::chrono::duration<double>(Clock::now() - start).count(), "done");
    std::fprintf(stderr, "\n");
  }
  write_json(results_path, results);
  write_csv(o.out / "results.csv", results["runs"]);
}

}  // namespace strata::bench
