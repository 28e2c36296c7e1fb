#pragma once
#include <nlohmann/json.hpp>

#include "batch.hpp"
#include "registry.hpp"

namespace strata {

// Puts every list of a batch into DESIGN.md's visibility order (or, for approximate methods, close to
// it), in place, in the memory its residence() names.
class Sorter {
 public:
  static constexpr const char* kind = "sorter";
  virtual ~Sorter() = default;
  virtual Residence residence() const = 0;
  // Called once per frame before the first batch; clears the per-frame report.
  virtual void begin_frame() {}
  virtual void sort(Batch& batch) = 0;
  // What it did this frame: passes, dispatches, device time, lists it could not handle...
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
};

using SorterRegistry = Registry<Sorter>;

}  // namespace strata
