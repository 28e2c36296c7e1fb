#pragma once
#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/batch.hpp"
#include "core/registry.hpp"

namespace strata {

// Puts every list of a batch into DESIGN.md's visibility order (or, for approximate methods, close to
// it), in place, in the memory its residence() names.
class Sorter {
 public:
  static constexpr const char* kind = "sorter";
  virtual ~Sorter() = default;
  virtual Residence residence() const = 0;
  // Whether every list comes out in exact visibility order (a k-buffer or quantised keys need not).
  virtual bool exact() const = 0;
  // Whether what it makes of a list depends on the order its segments arrive in, not on their values
  // alone: a k-buffer keeps what it sees first, quantised keys leave ties as they came, truncation keeps
  // a window. An exact sorter's result is the one visibility order of the values (a total order), so a
  // projector may hand it lists in any order.
  virtual bool reads_arrival_order() const { return !exact(); }
  // The longest list it handles; a longer one is its documented failure (an error or a reported drop).
  virtual std::size_t max_list() const { return SIZE_MAX; }
  // Whether sort() reads the batch's list sizes on the host (batch.lists) when no list is longer than
  // `longest`; a device sorter that works them out where the lists are says no, and a frame whose lists stay
  // on the device then leaves them there.
  virtual bool reads_list_sizes([[maybe_unused]] std::size_t longest) const { return true; }
  // Called once per frame before the first batch; clears the per-frame report.
  virtual void begin_frame() {}
  // A host sorter that copies each list in from the received shares itself (batch.gather, an MPI
  // compositor's), as the first read of its sort, so that no pass over the frame gathers them first.
  virtual bool gathers_lists() const { return false; }
  virtual void sort(Batch& batch) = 0;
  // What it did this frame: passes, dispatches, device time, lists it could not handle...
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
};

using SorterRegistry = Registry<Sorter>;

}  // namespace strata
