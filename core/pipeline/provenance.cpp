#include "core/pipeline/provenance.hpp"

#include <fstream>
#include <thread>

#include "core/parallel_for.hpp"

namespace strata {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "unknown";
}

double load_average_1min() {
  std::ifstream in("/proc/loadavg");
  double v = -1.0;
  in >> v;
  return v;
}

nlohmann::json provenance() {
  const BuildInfo& b = build_info();
  return {{"git_commit", b.git_commit},
          {"build_type", b.build_type},
          {"compiler", b.compiler},
          {"cpu", cpu_model()},
          {"hardware_threads", hardware_threads()},
          {"load_average", load_average_1min()}};
}

}  // namespace strata
