#pragma once
// One Vulkan context (validation layer on) shared by every GPU test, and a check after each test that the
// layer stayed silent.
#include <gtest/gtest.h>

#include <memory>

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
    EXPECT_EQ(after, before_) << "the Vulkan validation layer reported " << after - before_ << " message(s)";
  }

 private:
  std::size_t before_ = 0;
};

}  // namespace strata::testing_support
