#pragma once
// One Vulkan context (validation layer on) shared by every GPU test, and a check after each test that the
// layer stayed silent.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "core/vulkan/vulkan_context.hpp"

namespace strata::testing_support {

inline VulkanContext& vulkan() {
  static std::unique_ptr<VulkanContext> ctx = std::make_unique<VulkanContext>(VulkanContext::Options{"auto", true, {}, {}});
  return *ctx;
}

// Fails the test that produced any validation message.
class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override { before_ = vulkan().validation_messages(); }
  void TearDown() override {
    const std::size_t after = vulkan().validation_messages();
    if (after == before_) return;
    std::string last;
    for (const auto& m : vulkan().last_messages()) last += "\n  " + m;
    ADD_FAILURE() << "the Vulkan validation layer reported " << after - before_ << " message(s); the last ones:" << last;
  }

 private:
  std::size_t before_ = 0;
};

}  // namespace strata::testing_support
