#pragma once
// A reader's cells as the file lists them: connectivity stored in 16-byte words, so that a mesh of
// tetrahedra only (nearly every file) becomes the mesh's tetrahedra without a copy, and per-cell
// offsets kept only once cells differ in size (a 50M-tetrahedron file would spend 400 MB on them).
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/gtc/type_ptr.hpp>
#include <glm/vec4.hpp>

namespace strata {

class CellTable {
 public:
  explicit CellTable(std::uint64_t cells = 0) : cells_(cells) {}

  // Offset v of cell i's first point, for i = 0 .. cells in order (the last: the connectivity size).
  void offset(std::uint64_t i, std::uint64_t v) {
    if (!mixed_) {
      if (i == 1) uniform_ = v;
      if (i == 0 ? v == 0 : v == i * uniform_) return;
      mixed_ = true;
      offsets_.reserve(cells_ + 1);
      for (std::uint64_t k = 0; k < i; ++k) offsets_.push_back(k * uniform_);
    }
    offsets_.push_back(v);
  }
  std::uint64_t begin(std::uint64_t i) const { return mixed_ ? offsets_[i] : i * uniform_; }
  std::uint64_t points(std::uint64_t i) const { return mixed_ ? offsets_[i + 1] - offsets_[i] : uniform_; }
  // The point count every cell has, or 0 when they differ.
  std::uint64_t uniform_points() const { return mixed_ ? 0 : uniform_; }

  // Room for `entries` point indices, zeroed.
  void allocate(std::uint64_t entries) {
    words_.assign((entries + 3) / 4, glm::uvec4(0));
    capacity_ = entries;
  }
  std::uint64_t capacity() const { return capacity_; }
  std::uint32_t* connectivity() { return words_.empty() ? nullptr : glm::value_ptr(words_[0]); }
  const std::uint32_t* connectivity() const { return words_.empty() ? nullptr : glm::value_ptr(words_[0]); }

  // The words as tetrahedra; only when every cell has 4 points. The table is empty afterwards.
  std::vector<glm::uvec4> take_as_tetrahedra() {
    words_.resize(cells_);
    std::vector<glm::uvec4> tets = std::move(words_);
    *this = CellTable();
    return tets;
  }

 private:
  std::vector<glm::uvec4> words_;
  std::vector<std::uint64_t> offsets_;
  std::uint64_t cells_ = 0, capacity_ = 0, uniform_ = 0;
  bool mixed_ = false;
};

}  // namespace strata
