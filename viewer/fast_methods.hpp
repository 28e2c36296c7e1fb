#pragma once
#include <string>

#include <toml++/toml.h>

namespace strata {

// The methods the viewer starts on whatever the scene names: what `auto` picks for a scene that names no
// modules (core/auto_modules.hpp: the fastest projector this CPU runs, the fused exact cpu compositor).
struct FastMethods {
  toml::table render;  // projector, sorter and compositor keys of a [render] table
  std::string reason;  // why these, for the panel
};
FastMethods fastest_exact_methods();

}  // namespace strata
