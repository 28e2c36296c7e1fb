#pragma once
// `auto`: the module a scene gets where it names none (or names `auto`), chosen for this machine, with the
// reason, which `strata list` prints and run records keep (modules.<kind>.auto). Every program that builds
// a pipeline from a scene gets it through parse_scene; one that changes a scene's modules afterwards (the
// viewer's panel) sets a choice's name to "auto" and calls resolve_auto_modules again.
#include <string>

#include <toml++/toml.h>

namespace strata {

struct Scene;

// A module `auto` picks, the parameters it sets (the scene's own parameters, where given, win) and why.
struct AutoPick {
  std::string name;
  toml::table params;
  std::string reason;
};

// The fastest projector this CPU runs: the first of a fixed ranking that this CPU has the instructions
// for. The ranking was measured by bench/projector_benchmark.cpp (bench/results/projectors-cpu.md states
// it beside the figures); being fixed, the choice cannot flip from run to run on a noisy host.
AutoPick auto_projector();

// The fastest configuration of the image stage that is exact (within 1e-6 of the truth): the `cpu`
// compositor, exact, sorting each list itself (`fused`, so the sorter is bypassed) when the scene names no
// sorter; unfused behind a sorter the scene names.
AutoPick auto_compositor(bool sorter_named);
// The `cpu` sorter (exact, threaded): on the host, beside the compositor auto picks, with no device to
// need or copy to.
AutoPick auto_sorter();

// Replaces every "auto" among the scene's projector, sorter and compositor by its pick, the pick's
// parameters under the scene's own, and the reason in ModuleChoice::auto_reason. Idempotent.
void resolve_auto_modules(Scene& scene);

}  // namespace strata
