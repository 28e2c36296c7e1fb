#pragma once
// Which of a file's data arrays is rendered: the one named in MeshReadOptions::scalar, else the first point
// array, else the first cell array. Readers offer arrays in file order and decode one only when offer()
// takes it, so that at most one array's values are kept.
#include <optional>
#include <string>
#include <utility>

#include "core/mesh/mesh.hpp"
#include "core/mesh/mesh_reader.hpp"

namespace strata {

class ScalarChoice {
 public:
  explicit ScalarChoice(const MeshReadOptions& options) {
    if (!options.scalar.empty()) name_ = options.scalar;
  }
  // Only the array of this name and location (what a VTU piece after the first must carry).
  ScalarChoice(std::string name, ScalarLocation location) : name_(std::move(name)), location_(location) {}

  // Whether this array replaces the one taken so far: only when it ranks strictly higher, so that the
  // first of the highest rank stays.
  bool offer(const std::string& name, ScalarLocation location) {
    const int r = rank(name, location);
    if (r <= rank_) return false;
    rank_ = r;
    return true;
  }
  bool made() const { return rank_ > 0; }

 private:
  // 0: ruled out by the name or location asked for; point arrays outrank cell arrays.
  int rank(const std::string& name, ScalarLocation location) const {
    if (name_ && name != *name_) return 0;
    if (location_ && location != *location_) return 0;
    return location == ScalarLocation::point ? 2 : 1;
  }

  std::optional<std::string> name_;
  std::optional<ScalarLocation> location_;
  int rank_ = 0;
};

}  // namespace strata
