#pragma once
// Two meshes compared bit for bit (positions and scalars as their float bits, so that -0 and NaN
// payloads count), for readers and writers that must round-trip exactly.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "core/mesh/mesh.hpp"

namespace strata::testing_support {

inline std::vector<std::uint32_t> bits(const std::vector<float>& v) {
  std::vector<std::uint32_t> out;
  for (float f : v) out.push_back(std::bit_cast<std::uint32_t>(f));
  return out;
}

inline std::vector<std::uint32_t> bits(const std::vector<glm::vec3>& v) {
  std::vector<std::uint32_t> out;
  for (const auto& p : v)
    for (int k = 0; k < 3; ++k) out.push_back(std::bit_cast<std::uint32_t>(p[k]));
  return out;
}

inline void expect_identical(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(bits(a.positions), bits(b.positions));
  ASSERT_EQ(a.tets.size(), b.tets.size());
  for (std::size_t i = 0; i < a.tets.size(); ++i) EXPECT_EQ(a.tets[i], b.tets[i]) << "cell " << i;
  EXPECT_EQ(bits(a.scalars), bits(b.scalars));
  EXPECT_EQ(a.scalar_location, b.scalar_location);
  EXPECT_EQ(a.scalar_name, b.scalar_name);
}

}  // namespace strata::testing_support
