#pragma once
#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/module_params.hpp"

namespace strata {

// Which memory a module's lists live in; the pipeline moves them between host and device as needed.
enum class Residence { host, device };

class VulkanContext;

// What a module's factory gets: its resolved parameters and, for Vulkan modules, the shared context.
struct ModuleEnv {
  const ModuleParams& params;
  VulkanContext* vulkan;  // null when the run has no Vulkan device
};

// A module chosen by name from a config, created from its parameters (as Mitsuba's plugins). One
// registry per interface (Projector, Sorter, Compositor); each module file adds itself with one line.
template <class Module>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Module>(const ModuleEnv&)>;
  struct Entry {
    std::string name;
    std::string description;
    std::vector<ParamSpec> params;
    Factory create;
    bool needs_vulkan = false;
  };

  static Registry& instance() {
    static Registry r;
    return r;
  }

  bool add(Entry e) {
    std::string key = e.name;
    entries_.emplace(std::move(key), std::move(e));
    return true;
  }

  const Entry& find(const std::string& name) const {
    auto it = entries_.find(name);
    if (it == entries_.end()) {
      std::string valid;
      for (const auto& [k, e] : entries_) valid += (valid.empty() ? "" : ", ") + k;
      throw Error(std::string("unknown ") + Module::kind + " '" + name + "' (valid: " + valid + ")");
    }
    return it->second;
  }

  std::vector<const Entry*> entries() const {
    std::vector<const Entry*> out;
    for (const auto& [k, e] : entries_) out.push_back(&e);
    return out;
  }

 private:
  std::map<std::string, Entry> entries_;
};

// A created module with the name and parameter values it was made from (for run records).
template <class Module>
struct ModuleInstance {
  std::string name;
  ModuleParams params;
  std::unique_ptr<Module> impl;
  Module* operator->() const { return impl.get(); }
};

// Creates `name` from `config` (a table whose "name" key is ignored). `where` names the config table.
template <class Module>
ModuleInstance<Module> create_module(const std::string& name, const toml::table& config, const std::string& where,
                                     VulkanContext* vulkan) {
  const auto& entry = Registry<Module>::instance().find(name);
  ModuleInstance<Module> m{name, ModuleParams(where + " (" + name + ")", entry.params, config), nullptr};
  if (entry.needs_vulkan && !vulkan)
    throw Error(std::string(Module::kind) + " '" + name + "' needs a Vulkan device, and none is available");
  m.impl = entry.create(ModuleEnv{m.params, vulkan});
  return m;
}

}  // namespace strata
