#pragma once
// The Vulkan contexts (validation layer on) shared by every GPU test: one per memory mode, the staged one
// with the layer's synchronisation checks as well, since its copies and kernels need barriers that one
// memory type never shows missing; new buffers filled with ones, as a GPU's fresh memory is not zero. A check after each test that the layer stayed silent in both.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "core/vulkan/vulkan_context.hpp"

namespace strata::testing_support {

inline VulkanContext& vulkan(MemoryMode mode = MemoryMode::mapped) {
  auto make = [](const char* memory, bool sync) {
    VulkanContext::Options o;
    o.validation = true;
    o.memory = memory;
    o.sync_validation = sync;
    o.fill_new_buffers = true;
    return std::make_unique<VulkanContext>(o);
  };
  if (mode == MemoryMode::staged) {
    static std::unique_ptr<VulkanContext> staged = make("staged", true);
    return *staged;
  }
  static std::unique_ptr<VulkanContext> mapped = make("mapped", false);
  return *mapped;
}

// Fails the running test where the validation layer spoke, in either context, since start().
class ValidationWatch {
 public:
  void start() {
    for (auto m : {MemoryMode::mapped, MemoryMode::staged}) before_[int(m)] = vulkan(m).validation_messages();
  }
  void check() const {
    for (auto m : {MemoryMode::mapped, MemoryMode::staged}) {
      const std::size_t after = vulkan(m).validation_messages();
      if (after == before_[int(m)]) continue;
      std::string last;
      for (const auto& msg : vulkan(m).last_messages()) last += "\n  " + msg;
      ADD_FAILURE() << "the Vulkan validation layer reported " << after - before_[int(m)] << " message(s) in "
                    << to_string(m) << " memory; the last ones:" << last;
    }
  }

 private:
  std::size_t before_[2] = {0, 0};
};

// Fails the test that produced any validation message, in either context.
class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override { watch_.start(); }
  void TearDown() override { watch_.check(); }

 private:
  ValidationWatch watch_;
};

}  // namespace strata::testing_support
