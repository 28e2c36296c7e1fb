#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace strata {

struct BuildInfo {
  std::string git_commit;  // "-dirty" appended when the tree had uncommitted changes
  std::string build_type;
  std::string compiler;
};
const BuildInfo& build_info();

// Where a result came from: build, machine, and whatever the caller adds (Vulkan device, seeds).
nlohmann::json provenance();
std::string cpu_model();
double load_average_1min();

}  // namespace strata
