// The CPU compositor's exact list kernel (a vector of segments a step; segments that cross control points
// cut into pieces that go through the lanes too) against closed forms for one segment of constant colour
// and extinction, and against the truth (optical_model.cpp, which shares no code with it) on single
// segments crossing one to eleven points and on random lists that mix every path of the kernel, on transfer
// functions with jumps, a narrow opaque band, 9 points made as ParaView makes them and 12 points; the AVX2
// and AVX-512 lanes against the portable ones, skipped (with the reason) on a CPU without them.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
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

// Transfer functions whose points segments cross: the default (3 points); a narrow opaque band; two
// jumps (points at one scalar); 9 points made as ParaView's are (a colour map's and an opacity ramp's points
// together: configs/paraview.toml's); 12 points with a jump; 20 points, more regions than the 16 one pair of
// AVX-512 registers holds, which the lanes look up in memory.
std::vector<TransferFunction> transfer_functions() {
  std::vector<ControlPoint> twelve, twenty;
  for (int i = 0; i < 12; ++i) twelve.push_back({i < 6 ? i / 11.0 : (i - 1) / 11.0, i / 11.0, 0.5, 1.0 - i / 11.0, 1.0 + 3.0 * (i % 4)});
  for (int i = 0; i < 20; ++i) twenty.push_back({i / 19.0, 0.5 + 0.5 * std::sin(i), 0.5, i / 19.0, 6.0 * (i % 3)});
  return {
      TransferFunction(TransferFunction::default_points(), 0.0, 1.0),
      TransferFunction({{0.0, 0.1, 0.1, 0.6, 0.05}, {0.49, 0.1, 0.1, 0.6, 0.05}, {0.5, 1.0, 0.1, 0.0, 300.0},
                        {0.51, 0.1, 0.1, 0.6, 0.05}, {1.0, 0.9, 0.9, 0.2, 0.5}},
                       -2.0, 3.0),
      TransferFunction({{0.2, 0.0, 0.5, 1.0, 0.5}, {0.6, 1.0, 0.5, 0.0, 4.0}, {0.6, 0.2, 0.9, 0.3, 40.0}, {0.9, 0.7, 0.2, 0.1, 1.0},
                        {0.9, 0.1, 0.1, 0.9, 0.0}},
                       0.0, 1.0),
      TransferFunction({{0.0, 0.23, 0.299, 0.754, 0.0},
                        {0.2, 0.4876, 0.6118, 0.9476, 0.0},
                        {0.25, 0.552, 0.69, 0.996, 0.64},
                        {0.45, 0.8024, 0.83, 0.8912, 3.2},
                        {0.5, 0.865, 0.865, 0.865, 2.4},
                        {0.6, 0.9022, 0.7602, 0.7118, 0.8},
                        {0.75, 0.958, 0.603, 0.482, 5.12},
                        {0.85, 0.8572, 0.3682, 0.3492, 8.0},
                        {1.0, 0.706, 0.016, 0.15, 8.0}},
                       0.0, 1.0),
      TransferFunction(twelve, -1.0, 1.0),
      TransferFunction(twenty, 0.0, 1.0),
  };
}

// Single segments crossing 1 to 11 of the 12 points, rising and falling, thin and thick (Ψ by quadrature in
// lanes), each alone and in lists of eight and nine copies (full and spilling lanes), against the truth.
TEST(ExactList, SegmentsCrossingControlPointsMatchTheTruth) {
  const TransferFunction tf = transfer_functions()[4];
  const ExactTable table = table_for(tf);
  for (int from = 0; from < 11; ++from)
    for (int crossed = 1; from + crossed < 12; ++crossed)
      for (float length : {0.003f, 0.04f, 0.7f, 6.0f})
        for (bool rising : {true, false}) {
          const float a = float(tf.points()[from].s * 2.0 - 1.0) + 0.01f;
          const float b = float(tf.points()[from + crossed].s * 2.0 - 1.0) + 0.01f;
          const Segment s{1.0f, length, rising ? a : b, rising ? b : a};
          for (std::size_t copies : {1u, 8u, 9u}) {
            const std::vector<Segment> list(copies, s);
            const glm::dvec4 truth = composite_list(tf, list);
            const glm::vec4 got = composite_exact(table, list);
            for (int c = 0; c < 4; ++c)
              ASSERT_NEAR(got[c], truth[c], 1e-6) << "from point " << from << " across " << crossed << " length " << length
                                                  << (rising ? " rising" : " falling") << " copies " << copies << " channel " << c;
          }
        }
}

// Random lists: segments inside one linear piece, crossing one or several control points, thick and graded
// (Ψ by quadrature), of zero scalar change, with scalars beyond the range (the constant ends), on every
// transfer function above. `check(tf, table, list, trial)` sees each, sorted.
template <class Check>
void for_random_lists(Check&& check) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (const TransferFunction& tf : transfer_functions()) {
    const ExactTable table = table_for(tf);
    const float lo = float(tf.range_min()), width = float(tf.range_max() - tf.range_min());
    for (int trial = 0; trial < 300; ++trial) {
      // Mostly short lists; now and then one longer than the kernel's runs of 64 segments (several runs,
      // and the stop once what is left to see is negligible).
      std::vector<Segment> list(trial % 100 == 99 ? 600 : trial % 41);
      for (auto& s : list) {
        const float at = lo + width * (1.3f * unit(rng) - 0.15f);
        const int kind = int(unit(rng) * 5.0f);
        const float change = kind == 0   ? 0.0f
                             : kind == 1 ? 0.01f * width * (unit(rng) - 0.5f)
                             : kind == 4 ? 1.4f * width * (unit(rng) - 0.5f)
                                         : width * (unit(rng) - 0.5f);
        s = {unit(rng), (kind == 3 ? 2.0f : kind == 4 ? 0.3f : 0.05f) * unit(rng), at, at + change};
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

// Every instruction set gives the portable lanes' bits, in double before the rounding to float, on the same
// lists; where this CPU lacks one, its test says so as a skip rather than passing without having run.
void same_bits(const glm::dvec4& got, const glm::dvec4& portable, int trial) {
  for (int c = 0; c < 4; ++c)
    ASSERT_EQ(std::bit_cast<uint64_t>(got[c]), std::bit_cast<uint64_t>(portable[c]))
        << "trial " << trial << " channel " << c << ": " << got[c] << " against " << portable[c];
}

TEST(ExactList, Avx2LanesGiveThePortableBits) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: the avx2 lanes cannot run here";
  for_random_lists([](const TransferFunction&, const ExactTable& table, const std::vector<Segment>& list, int trial) {
    same_bits(composite_exact_unrounded(table, list, LaneSet::avx2), composite_exact_unrounded(table, list, LaneSet::portable), trial);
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
    same_bits(composite_exact_unrounded(table, list, LaneSet::avx512), composite_exact_unrounded(table, list, LaneSet::portable), trial);
  });
}

}  // namespace
}  // namespace strata
