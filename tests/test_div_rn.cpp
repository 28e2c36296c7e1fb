// The vulkan projector's division (projectors/vulkan_projection.glsl, div_rn): Vulkan lets a double
// division be as coarse as a float's, and an ulp in a vertex's place can move its snap and so a pixel's
// coverage. lavapipe's division is already exact, so the correction is run here from quotients nudged 1 to
// 3 ulps off on purpose, or off by a float's precision and more, and must land on the CPU's correctly rounded
// a / b every time. (The Newton steps for the coarse starts divide again; here that division is exact, on a
// coarse device it is not, and each step then squares the error rather than removing it.)
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <glm/vec2.hpp>

#include "core/vulkan/compute_kernel.hpp"
#include "core/vulkan/transfers.hpp"
#include "core/vulkan/vulkan_buffer.hpp"
#include "core/vulkan/vulkan_context.hpp"
#include "tests/vulkan_fixture.hpp"

#include "div_rn_check.spv.h"

namespace strata {
namespace {

using testing_support::vulkan;

struct Push {
  uint32_t count;
  int32_t nudge;
  float relative;
};

TEST(DivRn, LandsOnTheCorrectlyRoundedQuotientFromAFewUlpsOrAFloatsPrecisionOff) {
  const VulkanContext& ctx = vulkan(MemoryMode::staged);
  // Quotients as the projector forms them (view-space offsets over the view's width, barycentric numerators
  // over a face's area: magnitudes from 2^-40 to 2^40, either sign), and a few exact ones (a = k·b).
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> mantissa(1.0, 2.0);
  std::uniform_int_distribution<int> exponent(-40, 40), sign(0, 1);
  std::vector<glm::dvec2> pairs;
  for (int i = 0; i < 20000; ++i) {
    const double a = std::ldexp(mantissa(rng), exponent(rng)) * (sign(rng) ? -1 : 1);
    const double b = std::ldexp(mantissa(rng), exponent(rng)) * (sign(rng) ? -1 : 1);
    pairs.emplace_back(a, b);
  }
  for (double b : {3.0, -0.75, 1e-9}) pairs.emplace_back(7.0 * b, b);
  // Quotients an ulp of a either side of a power of two, where the gap below is half the gap above.
  for (int i = 0; i < 200; ++i) {
    const double b = std::ldexp(mantissa(rng), exponent(rng)) * (sign(rng) ? -1 : 1);
    const double a = std::ldexp(b, exponent(rng));
    pairs.emplace_back(std::nextafter(a, i % 2 ? INFINITY : -INFINITY), b);
  }
  pairs.emplace_back(1.0, 3.0);
  ComputeKernel kernel(ctx, div_rn_check_spv, 2, sizeof(Push), "div_rn_check");
  Buffer in, out;
  upload_array<glm::dvec2>(ctx, in, pairs, "division pairs");
  ensure_capacity(ctx, out, pairs.size() * sizeof(glm::dvec2), "division results");
  std::vector<glm::dvec2> got(pairs.size());
  struct Start {
    int nudge;
    float relative;
  };
  const float eps = std::ldexp(1.0f, -23);
  for (const Start start : {Start{0, 0.0f}, Start{1, 0.0f}, Start{-1, 0.0f}, Start{2, 0.0f}, Start{-2, 0.0f}, Start{3, 0.0f},
                            Start{-3, 0.0f}, Start{0, eps}, Start{0, -eps}, Start{0, 3 * eps}, Start{0, -0.001f}}) {
    const int nudge = start.nudge;
    SCOPED_TRACE(testing::Message() << "nudged " << nudge << " ulps, relative " << start.relative);
    const Push push{static_cast<uint32_t>(pairs.size()), nudge, start.relative};
    ctx.run([&](VkCommandBuffer cmd) {
      kernel.dispatch(cmd, {&in, &out}, &push, pairs.size(), {0, 0});
      compute_barrier(cmd);
    });
    download(ctx, out, 0, got.data(), got.size() * sizeof(glm::dvec2));
    std::size_t started_off = 0, wrong = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const double want = pairs[i].x / pairs[i].y;
      started_off += std::bit_cast<uint64_t>(got[i].x) != std::bit_cast<uint64_t>(want);
      if (std::bit_cast<uint64_t>(got[i].y) != std::bit_cast<uint64_t>(want) && wrong++ < 5)
        ADD_FAILURE() << pairs[i].x << " / " << pairs[i].y << ": " << got[i].y << ", the CPU " << want;
    }
    EXPECT_EQ(wrong, 0u);
    // Every start but the unnudged one was off (lavapipe divides exactly), so each was corrected.
    EXPECT_EQ(started_off, nudge == 0 && start.relative == 0.0f ? 0u : pairs.size());
  }
}

}  // namespace
}  // namespace strata
