#pragma once
// Whether a projector can run on this CPU: the SIMD ones refuse, saying "this CPU has no ...", where
// their instruction set is missing, and their tests are then skipped rather than failed.
#include <string>

#include "core/error.hpp"
#include "core/projector.hpp"

namespace strata {

inline bool runs_on_this_cpu(const std::string& projector) {
  try {
    create_module<Projector>(projector, toml::table{}, "test", nullptr);
    return true;
  } catch (const Error& e) {
    if (std::string(e.what()).find("this CPU has no") != std::string::npos) return false;
    throw;
  }
}

}  // namespace strata
