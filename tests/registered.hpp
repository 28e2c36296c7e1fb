#pragma once
// The modules a registry holds, for tests parametrised over it: a module added with one file and one
// build line joins every such test without a hand-written list.
#include <algorithm>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "core/registry.hpp"

namespace strata {

template <class Module>
std::vector<std::string> registered_names(std::initializer_list<std::string_view> except = {}) {
  std::vector<std::string> names;
  for (const auto* e : Registry<Module>::instance().entries())
    if (std::find(except.begin(), except.end(), e->name) == except.end()) names.push_back(e->name);
  return names;
}

}  // namespace strata
