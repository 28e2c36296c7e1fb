// The CPU compositor's exact list kernel (a vector of segments a step, reference integration for the rest)
// against closed forms for one segment of constant colour and extinction, and against the truth
// (optical_model.cpp, which shares no code with it) on random lists that mix every path of the kernel; the
// AVX2 and AVX-512 lanes against the portable ones, skipped (with the reason) on a CPU without them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "compositors/exact_list.hpp"
#include "core/optical_model.hpp"

namespace strata {
namespace {

ExactTable table_for(const TransferFunction& tf) {
  const double span = tf.range_max() - tf.range_min();
  return ExactTable(tf, tf.range_min(), span == 0.0 ? 0.0 : 1.0 / span);
}

// A constant medium: alpha = 1 − e^(−τL) and colour = c · alpha, from optical depths where the kernel
// takes its small-depth series to ones where it clamps its exponential; lists of one to nine copies
// (every fill of a block of 2, 4 or 8 lanes), whose optical depths add.
TEST(ExactList, ConstantMediumMatchesTheClosedForm) {
  const TransferFunction tf({{0.0, 0.8, 0.4, 0.2, 3.0}, {1.0, 0.8, 0.4, 0.2, 3.0}}, 0.0, 1.0);
  const ExactTable table = table_for(tf);
  for (double depth = 1e-7; depth < 200.0; depth *= 1.7)
    for (std::size_t copies : {1u, 2u, 7u, 8u, 9u}) {
      const std::vector<Segment> list(copies, Segment{1.0f, float(depth / 3.0), 0.25f, 0.75f});
      const double total = copies * double(float(depth / 3.0)) * 3.0;
      const double alpha = -std::expm1(-total);
      const glm::vec4 got = composite_exact(table, list);
      EXPECT_NEAR(got.a, alpha, 1e-7 + 2e-7 * alpha) << "depth " << depth << " copies " << copies;
      EXPECT_NEAR(got.r, 0.8 * alpha, 1e-7 + 2e-7 * alpha) << "depth " << depth << " copies " << copies;
      EXPECT_NEAR(got.b, 0.2 * alpha, 1e-7 + 2e-7 * alpha) << "depth " << depth << " copies " << copies;
    }
}

// Random lists: segments inside one linear piece (the vector path), crossing control points, thick and
// graded (quadrature), of zero scalar change, with scalars beyond the range (the constant ends), on transfer
// functions with a jump and with a narrow opaque band. `check(tf, table, list, trial)` sees each, sorted.
template <class Check>
void for_random_lists(Check&& check) {
  const std::vector<TransferFunction> tfs = {
      TransferFunction(TransferFunction::default_points(), 0.0, 1.0),
      TransferFunction({{0.0, 0.1, 0.1, 0.6, 0.05}, {0.49, 0.1, 0.1, 0.6, 0.05}, {0.5, 1.0, 0.1, 0.0, 300.0},
                        {0.51, 0.1, 0.1, 0.6, 0.05}, {1.0, 0.9, 0.9, 0.2, 0.5}},
                       -2.0, 3.0),
      TransferFunction({{0.2, 0.0, 0.5, 1.0, 0.5}, {0.6, 1.0, 0.5, 0.0, 4.0}, {0.6, 0.2, 0.9, 0.3, 40.0}, {0.9, 0.7, 0.2, 0.1, 1.0}},
                       0.0, 1.0),
  };
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (const TransferFunction& tf : tfs) {
    const ExactTable table = table_for(tf);
    const float lo = float(tf.range_min()), width = float(tf.range_max() - tf.range_min());
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<Segment> list(trial % 41);
      for (auto& s : list) {
        const float at = lo + width * (1.3f * unit(rng) - 0.15f);
        const int kind = int(unit(rng) * 4.0f);
        const float change = kind == 0 ? 0.0f : kind == 1 ? 0.01f * width * (unit(rng) - 0.5f) : width * (unit(rng) - 0.5f);
        s = {unit(rng), (kind == 3 ? 2.0f : 0.05f) * unit(rng), at, at + change};
      }
      std::sort(list.begin(), list.end(), visibility_before);
      check(tf, table, list, trial);
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
}

TEST(ExactList, RandomListsMatchTheTruth) {
  for_random_lists([](const TransferFunction& tf, const ExactTable& table, const std::vector<Segment>& list, int trial) {
    const glm::dvec4 truth = composite_list(tf, list);
    const glm::vec4 got = composite_exact(table, list, LaneSet::portable);
    for (int c = 0; c < 4; ++c) ASSERT_NEAR(got[c], truth[c], 1e-6) << "trial " << trial << " channel " << c;
  });
}

// Every instruction set gives the portable lanes' bits, on the same lists; where this CPU lacks one, its
// test says so as a skip rather than passing without having run.
TEST(ExactList, Avx2LanesGiveThePortableBits) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: the avx2 lanes cannot run here";
  for_random_lists([](const TransferFunction&, const ExactTable& table, const std::vector<Segment>& list, int trial) {
    ASSERT_EQ(composite_exact(table, list, LaneSet::avx2), composite_exact(table, list, LaneSet::portable)) << "trial " << trial;
  });
}

TEST(ExactList, Avx512LanesGiveThePortableBits) {
  // __builtin_cpu_supports takes a string literal only.
  const char* missing = !__builtin_cpu_supports("avx512f")    ? "AVX-512F"
                        : !__builtin_cpu_supports("avx512dq") ? "AVX-512DQ"
                        : !__builtin_cpu_supports("avx512vl") ? "AVX-512VL"
                                                              : nullptr;
  if (missing) GTEST_SKIP() << "this CPU has no " << missing << ": the avx512 lanes cannot run here";
  for_random_lists([](const TransferFunction&, const ExactTable& table, const std::vector<Segment>& list, int trial) {
    ASSERT_EQ(composite_exact(table, list, LaneSet::avx512), composite_exact(table, list, LaneSet::portable)) << "trial " << trial;
  });
}

}  // namespace
}  // namespace strata
