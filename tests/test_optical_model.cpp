// The exact integrator (the truth) against closed forms and brute-force Riemann sums.
#include <gtest/gtest.h>

#include <cmath>

#include "compositors/piecewise_light.hpp"
#include "core/compositor.hpp"
#include "core/optical_model.hpp"
#include "core/projector.hpp"
#include "tests/geometry_oracle.hpp"

namespace strata {
namespace {

// Front-to-back midpoint Riemann sum of DESIGN.md's integral over one list (given back to front), with
// `steps` samples per segment: a brute-force discretisation that shares no code with optical_model.cpp.
glm::dvec4 riemann(const TransferFunction& tf, const std::vector<Segment>& back_to_front, int steps) {
  glm::dvec3 colour(0.0);
  double depth = 0.0;
  for (auto it = back_to_front.rbegin(); it != back_to_front.rend(); ++it) {
    const double dt = it->length / steps;
    for (int k = 0; k < steps; ++k) {
      const double f = (k + 0.5) / steps;
      const double raw = it->s_front + (it->s_back - it->s_front) * f;
      const TransferSample x = tf.at(tf.normalise(raw));
      colour += glm::dvec3(x.r, x.g, x.b) * x.tau * std::exp(-depth - 0.5 * x.tau * dt) * dt;
      depth += x.tau * dt;
    }
  }
  return {colour, 1.0 - std::exp(-depth)};
}

// The CPU compositor's thin-piece shortcut, Ψ(p, q) − e^(−(p + q)) by series, against a fine midpoint
// sum of the integral over pieces from nearly transparent to its limit p + q = 0.1, q of either sign.
TEST(OpticalModel, ThinPieceSeriesMatchesTheIntegral) {
  for (double t : {1e-6, 1e-3, 0.02, 0.05, 0.1})
    for (double share : {0.0, 0.3, 1.0, 1.7, 2.0}) {
      const double p = share * t, q = t - p;  // q from +t (p = 0) to −t (p = 2t)
      const int n = 20000;
      double psi = 0.0;
      for (int k = 0; k < n; ++k) {
        const double x = (k + 0.5) / n;
        psi += std::exp(-(p * x + q * x * x)) / n;
      }
      // Both series stop at the fourth power: each one's next term bounds its error (0 ≤ T ≤ t here).
      EXPECT_NEAR(thin_tail(p, q), psi - std::exp(-t), std::pow(t, 5) / 60 + 1e-12) << "p " << p << " q " << q;
    }
}

TEST(OpticalModel, ConstantTransferFunctionIsClosedForm) {
  const double c[3] = {0.8, 0.3, 0.1}, tau = 1.7;
  TransferFunction tf({{0.0, c[0], c[1], c[2], tau}}, 0.0, 1.0);
  for (double len : {0.0, 1e-6, 0.01, 0.3, 1.0, 4.0, 40.0}) {
    const glm::dvec4 rgba = composite_list(tf, std::vector<Segment>{{2.0f, float(len), 0.2f, 0.9f}});
    const double a = 1.0 - std::exp(-tau * double(float(len)));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(rgba[k], c[k] * a, 1e-12) << "len " << len;
    EXPECT_NEAR(rgba.a, a, 1e-12);
  }
}

TEST(OpticalModel, LinearRampMatchesFineRiemannSum) {
  // Colour and extinction both varying, a jump-free but kinked function, segments crossing several
  // control points in both directions of the scalar.
  TransferFunction tf({{0.1, 0.0, 0.2, 1.0, 0.5}, {0.4, 1.0, 0.5, 0.0, 3.0}, {0.45, 0.2, 1.0, 0.3, 0.1}, {0.9, 0.9, 0.1, 0.6, 6.0}},
                      -1.0, 3.0);
  const std::vector<std::vector<Segment>> lists = {
      {{1.0f, 1.0f, -1.0f, 3.0f}},
      {{0.5f, 0.7f, 2.5f, -0.5f}},
      {{3.0f, 0.4f, 0.0f, 1.0f}, {2.6f, 1.1f, 1.0f, 2.2f}, {1.5f, 0.2f, 2.2f, 0.3f}},
      {{0.0f, 2.0f, 0.9f, 0.9f}},
  };
  for (const auto& l : lists) {
    const glm::dvec4 exact = composite_list(tf, l);
    const glm::dvec4 brute = riemann(tf, l, 200000);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(exact[k], brute[k], 1e-7) << "channel " << k;
  }
}

TEST(OpticalModel, StepTransferFunctionUsesOneSidedValues) {
  // Two points at the same s: a jump. Half the segment below it, half above.
  TransferFunction tf({{0.5, 0.0, 0.0, 1.0, 1.0}, {0.5, 1.0, 0.0, 0.0, 3.0}}, 0.0, 1.0);
  const glm::dvec4 got = composite_list(tf, std::vector<Segment>{{1.0f, 1.0f, 0.0f, 1.0f}});
  // Front half: blue, tau 1; back half: red, tau 3, seen through the front half.
  const double a1 = 1.0 - std::exp(-0.5), a2 = 1.0 - std::exp(-1.5);
  EXPECT_NEAR(got.b, a1, 1e-12);
  EXPECT_NEAR(got.r, (1.0 - a1) * a2, 1e-12);
  EXPECT_NEAR(got.a, 1.0 - std::exp(-2.0), 1e-12);
}

TEST(OpticalModel, OpaqueSegmentsSaturate) {
  TransferFunction tf({{0.0, 0.2, 0.4, 0.6, 0.0}, {1.0, 1.0, 1.0, 1.0, 1e4}}, 0.0, 1.0);
  const glm::dvec4 rgba = composite_list(tf, std::vector<Segment>{{0.0f, 5.0f, 0.0f, 1.0f}});
  EXPECT_TRUE(std::isfinite(rgba.r));
  EXPECT_NEAR(rgba.a, 1.0, 1e-12);
  // Nearly all light comes from the front, where colour is near (0.2, 0.4, 0.6) and tau is small.
  const glm::dvec4 brute = riemann(tf, {{0.0f, 5.0f, 0.0f, 1.0f}}, 2000000);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(rgba[k], brute[k], 1e-6);
}

TEST(ReferenceCompositor, OneCellWithConstantTransferFunction) {
  // Through one cell, C = c(1 − e^(−τL)) and α = 1 − e^(−τL), with L the ray's chord through the cell.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2f, 0.3f, 1}};
  m.scalars = {0, 1, 2, 3};
  m.tets = {{0, 1, 2, 3}};
  validate_mesh(m, "test");
  CameraConfig cfg;
  cfg.direction = {0.3, -0.2, -1.0};
  cfg.up = {0, 1, 0};
  const Camera cam = make_camera(cfg, 40, 40, compute_stats(m));
  auto projector = create_module<Projector>("scalar", toml::table{}, "test", nullptr);
  SegmentLists lists = projector->project(m, cam, TileLayout(40, 40, 2, 2));
  const double c[3] = {0.25, 0.5, 0.75}, tau = 2.5;
  TransferFunction tf({{0.0, c[0], c[1], c[2], tau}}, 0.0, 3.0);
  auto comp = create_module<Compositor>("reference", toml::table{}, "test", nullptr);
  comp->begin_frame(tf);
  Batch batch = plan_batches(lists, UINT64_MAX).at(0);
  std::vector<glm::vec4> rgba(lists.list_count());
  comp->composite(batch, rgba);
  std::array<glm::dvec3, 4> v;
  for (int k = 0; k < 4; ++k) v[k] = glm::dvec3(m.positions[m.tets[0][k]]);
  int checked = 0;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 40; ++i) {
      const std::size_t li = lists.layout.list_index(i, j);
      if (lists.list_size(li) == 0) continue;
      const auto hit = oracle::ray_tet(cam.pixel_origin(i, j), cam.direction, v);
      if (!hit) continue;
      const double a = 1.0 - std::exp(-tau * (hit->t_out - hit->t_in));
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(rgba[li][k], c[k] * a, 2e-6);
      EXPECT_NEAR(rgba[li].a, a, 2e-6);
      ++checked;
    }
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace strata
