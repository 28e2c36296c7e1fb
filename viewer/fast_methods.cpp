#include "viewer/fast_methods.hpp"

#include "core/auto_modules.hpp"

namespace strata {

namespace {
// A pick as a [render] entry: its name alone, or a table with its parameters.
void insert(toml::table& render, const char* kind, const AutoPick& pick) {
  if (pick.params.empty()) {
    render.insert_or_assign(kind, pick.name);
    return;
  }
  toml::table t = pick.params;
  t.insert_or_assign("name", pick.name);
  render.insert_or_assign(kind, std::move(t));
}
}  // namespace

FastMethods fastest_exact_methods() {
  // `auto`'s picks as a scene naming no modules gets them, written out by name, so that a saved view
  // renders the same methods on any machine.
  const AutoPick projector = auto_projector(), sorter = auto_sorter(), compositor = auto_compositor(false);
  FastMethods m;
  insert(m.render, "projector", projector);
  insert(m.render, "sorter", sorter);
  insert(m.render, "compositor", compositor);
  m.reason = "auto, the fastest exact for this machine: " + projector.reason + "; " + compositor.reason;
  return m;
}

}  // namespace strata
