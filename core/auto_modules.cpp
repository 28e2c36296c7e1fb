#include "core/auto_modules.hpp"

#include <algorithm>

#include "core/scene.hpp"

namespace strata {

namespace {

// The projector ranking: fastest first, each with the instructions it needs. From
// bench/results/projectors-cpu.md (2 threads, medians of interleaved frames, on this project's AVX-512
// machine): halfspace8 ahead on every scene but the shared as1_assembly, where avx2 leads by a few per cent
// (the file gives each ratio); avx2 ahead of halfspace and sse per thread everywhere; scalar, the
// reference, last. A CPU without AVX-512 thus gets avx2, one without AVX2 sse.
struct Ranked {
  const char* projector;
  const char* needs;
  bool (*runs_here)();
};
constexpr Ranked kProjectorRanking[] = {
    {"halfspace8", "AVX-512 F, VL and DQ",
     [] { return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq"); }},
    {"avx2", "AVX2", [] { return bool(__builtin_cpu_supports("avx2")); }},
    {"sse", "SSE4.1", [] { return bool(__builtin_cpu_supports("sse4.1")); }},
    {"scalar", "no vector instructions", [] { return true; }},
};

// The scene's parameters over the pick's.
toml::table merged(const toml::table& pick, const toml::table& given) {
  toml::table out = pick;
  for (const auto& [k, v] : given) out.insert_or_assign(k, v);
  return out;
}

void resolve(ModuleChoice& choice, const AutoPick& pick) {
  choice.name = pick.name;
  choice.params = merged(pick.params, choice.params);
  choice.auto_reason = pick.reason;
}

}  // namespace

AutoPick auto_projector() {
  std::string ranking;
  for (const Ranked& r : kProjectorRanking) ranking += (ranking.empty() ? "" : " > ") + std::string(r.projector);
  // The ranking ends with a projector every CPU runs, so the search always finds one.
  const Ranked& r = *std::ranges::find_if(kProjectorRanking, [](const Ranked& x) { return x.runs_here(); });
  return {r.projector, {},
          std::string(r.projector) + ": the first of the ranking " + ranking + " (bench/results/projectors-cpu.md) that this CPU runs (it needs " +
              r.needs + ")"};
}

AutoPick auto_compositor(bool sorter_named) {
  if (sorter_named)
    return {"cpu", toml::table{{"method", "exact"}},
            "cpu, method = exact: the fastest exact compositor (bench/results/cpu-path.md); unfused, as the scene names a sorter"};
  return {"cpu", toml::table{{"method", "exact"}, {"fused", true}},
          "cpu, method = exact, fused = true: the fastest configuration exact to 1e-6 of the truth (bench/results/cpu-path.md), "
          "each list sorted and composited in one pass while it is in cache"};
}

AutoPick auto_sorter() {
  return {"cpu", {}, "cpu: exact, on the host, so it needs no Vulkan device and hands the lists to the host compositor without a copy"};
}

void resolve_auto_modules(Scene& scene) {
  const bool sorter_named = scene.sorter.name != "auto";
  if (scene.projector.name == "auto") resolve(scene.projector, auto_projector());
  if (scene.compositor.name == "auto") resolve(scene.compositor, auto_compositor(sorter_named));
  if (scene.sorter.name == "auto") resolve(scene.sorter, auto_sorter());
}

}  // namespace strata
