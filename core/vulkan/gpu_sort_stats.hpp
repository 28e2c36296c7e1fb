#pragma once
#include <cstdint>

#include <nlohmann/json.hpp>

namespace strata {

// What a GPU sorter did in a frame, in the fields every sorter reports.
struct GpuSortStats {
  uint64_t passes = 0;      // full passes over (part of) the data
  uint64_t dispatches = 0;
  uint64_t elements = 0;    // element visits summed over passes: the work lavapipe pays for
  double device_seconds = 0.0;

  void add_to(nlohmann::json& j) const {
    j["passes"] = passes;
    j["dispatches"] = dispatches;
    j["element_passes"] = elements;
    j["device_seconds"] = device_seconds;
  }
};

}  // namespace strata
