// What the device does with subnormal floats, which Vulkan lets it flush to zero in comparisons and
// arithmetic where the host keeps them. strata's exact paths do not depend on it (the shaders compare
// order keys, the vulkan projector builds subnormal values from their bits), but a run on a new device
// should say which it is: the test records both as properties of its result and prints them (gpu-check's
// summary quotes the line), and on lavapipe, which keeps subnormals, requires that.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "tests/vulkan_fixture.hpp"

#include "subnormal_probe.spv.h"

namespace strata {
namespace {

using testing_support::vulkan;

class DeviceFloats : public testing_support::VulkanTest {};

TEST_F(DeviceFloats, WhetherSubnormalsAreFlushedIsRecorded) {
  const VulkanContext& ctx = vulkan(MemoryMode::staged);
  const float least = [] {
    const uint32_t bits = 1;
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  }();
  std::vector<uint32_t> words(8, 0);
  std::memcpy(&words[0], &least, sizeof least);
  const float one = 1.0f;
  std::memcpy(&words[2], &one, sizeof one);
  Buffer probe;
  upload_array<uint32_t>(ctx, probe, words, "subnormal probe");
  ComputeKernel kernel(ctx, subnormal_probe_spv, 1, 0, "subnormal_probe");
  ctx.run([&](VkCommandBuffer cmd) {
    kernel.dispatch(cmd, {&probe}, nullptr, 1, {});
    compute_barrier(cmd);
  });
  download(ctx, probe, 0, words.data(), words.size() * sizeof(uint32_t));
  const bool compare_flushes = words[4] == 0, product_flushes = words[5] == 0;
  ASSERT_TRUE(words[5] == 0 || words[5] == 1) << "the product of the least subnormal and 1 has bits " << words[5];
  const std::string device = ctx.describe()["name"].get<std::string>();
  RecordProperty("device", device);
  RecordProperty("subnormal_compare_flushes", compare_flushes ? "true" : "false");
  RecordProperty("subnormal_product_flushes", product_flushes ? "true" : "false");
  // gpu-check's summary quotes this line.
  std::printf("device property: %s: subnormal floats %s in comparisons, %s in products (DeviceFloats)\n", device.c_str(),
              compare_flushes ? "flushed" : "kept", product_flushes ? "flushed" : "kept");
  if (device.find("llvmpipe") != std::string::npos) {
    EXPECT_FALSE(compare_flushes);
    EXPECT_FALSE(product_flushes);
  }
}

}  // namespace
}  // namespace strata
