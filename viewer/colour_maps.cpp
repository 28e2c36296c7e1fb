#include "viewer/colour_maps.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace strata {

namespace {

using Rgb = std::array<double, 3>;

// tau of `points` at s: linear between control points, the end values beyond them.
double tau_at(const std::vector<ControlPoint>& points, double s) {
  if (s <= points.front().s) return points.front().tau;
  if (s >= points.back().s) return points.back().tau;
  auto hi = std::upper_bound(points.begin(), points.end(), s, [](double v, const ControlPoint& p) { return v < p.s; });
  auto lo = hi - 1;
  const double t = (s - lo->s) / (hi->s - lo->s);
  return lo->tau + t * (hi->tau - lo->tau);
}

// The knots a chord tolerance gives: from each knot, the farthest grid point whose chord stays within
// `tol` of every grid point it spans, never past a forced one.
std::vector<std::size_t> chords(const std::vector<double>& x, const std::vector<Rgb>& y, const std::vector<bool>& forced, double tol) {
  std::vector<std::size_t> knots{0};
  const std::size_t n = x.size();
  std::size_t i = 0;
  while (i + 1 < n) {
    std::size_t j = i + 1;
    while (!forced[j] && j + 1 < n) {
      const std::size_t k = j + 1;
      bool ok = true;
      for (std::size_t m = i + 1; m < k && ok; ++m) {
        const double t = (x[m] - x[i]) / (x[k] - x[i]);
        for (int c = 0; c < 3; ++c) ok = ok && std::abs(y[i][c] + t * (y[k][c] - y[i][c]) - y[m][c]) <= tol;
      }
      if (!ok) break;
      j = k;
    }
    knots.push_back(j);
    i = j;
  }
  return knots;
}

// Knot values minimising the largest error over the grid (Lawson's iteratively reweighted least
// squares: each step a tridiagonal weighted fit with the hat functions of the knots).
std::vector<Rgb> fit(const std::vector<double>& x, const std::vector<Rgb>& y, const std::vector<std::size_t>& knots, double& error) {
  const std::size_t k = knots.size(), n = x.size();
  std::vector<Rgb> best(k);
  for (std::size_t a = 0; a < k; ++a) best[a] = y[knots[a]];
  auto max_error = [&](const std::vector<Rgb>& v) {
    double e = 0.0;
    for (std::size_t a = 0; a + 1 < k; ++a)
      for (std::size_t m = knots[a]; m <= knots[a + 1]; ++m) {
        const double t = (x[m] - x[knots[a]]) / (x[knots[a + 1]] - x[knots[a]]);
        for (int c = 0; c < 3; ++c) e = std::max(e, std::abs(v[a][c] + t * (v[a + 1][c] - v[a][c]) - y[m][c]));
      }
    return e;
  };
  error = max_error(best);
  if (k < 2) return best;
  std::vector<std::array<double, 3>> w(n, {1.0, 1.0, 1.0});
  for (int iteration = 0; iteration < 25; ++iteration) {
    std::vector<Rgb> v(k);
    for (int c = 0; c < 3; ++c) {
      // Normal equations of the weighted fit: tridiagonal (each grid point meets two hat functions).
      std::vector<double> lower(k, 0.0), diag(k, 0.0), upper(k, 0.0), rhs(k, 0.0);
      for (std::size_t a = 0; a + 1 < k; ++a)
        for (std::size_t m = knots[a]; m <= knots[a + 1]; ++m) {
          if (m == knots[a + 1] && a + 2 < k) continue;  // a shared knot counted once, in the next piece
          const double t = (x[m] - x[knots[a]]) / (x[knots[a + 1]] - x[knots[a]]);
          const double b0 = 1.0 - t, b1 = t, wm = w[m][c];
          diag[a] += wm * b0 * b0, diag[a + 1] += wm * b1 * b1;
          upper[a] += wm * b0 * b1, lower[a + 1] += wm * b0 * b1;
          rhs[a] += wm * b0 * y[m][c], rhs[a + 1] += wm * b1 * y[m][c];
        }
      for (std::size_t a = 1; a < k; ++a) {
        const double f = lower[a] / diag[a - 1];
        diag[a] -= f * upper[a - 1];
        rhs[a] -= f * rhs[a - 1];
      }
      v[k - 1][c] = rhs[k - 1] / diag[k - 1];
      for (std::size_t a = k - 1; a-- > 0;) v[a][c] = (rhs[a] - upper[a] * v[a + 1][c]) / diag[a];
      for (std::size_t a = 0; a < k; ++a) v[a][c] = std::clamp(v[a][c], 0.0, 1.0);
    }
    const double e = max_error(v);
    if (e < error) error = e, best = v;
    // Lawson's update: weight each point by its error, so the largest errors pull hardest next time.
    double total[3] = {0.0, 0.0, 0.0};
    for (std::size_t a = 0; a + 1 < k; ++a)
      for (std::size_t m = knots[a]; m <= knots[a + 1]; ++m) {
        const double t = (x[m] - x[knots[a]]) / (x[knots[a + 1]] - x[knots[a]]);
        for (int c = 0; c < 3; ++c) {
          w[m][c] *= std::abs(v[a][c] + t * (v[a + 1][c] - v[a][c]) - y[m][c]) + 1e-12;
          total[c] += w[m][c];
        }
      }
    for (auto& wm : w)
      for (int c = 0; c < 3; ++c) wm[c] = wm[c] / total[c] * n;
  }
  return best;
}

}  // namespace

const std::vector<ColourMapPreset>& colour_map_presets() {
  static const std::vector<ColourMapPreset> presets = {
#include "viewer/colour_map_data.inc"
  };
  return presets;
}

ColourMapPreset::Knot ColourMapPreset::at(double s) const {
  if (s <= knots.front().s) return knots.front();
  if (s >= knots.back().s) return knots.back();
  auto hi = std::upper_bound(knots.begin(), knots.end(), s, [](double v, const Knot& k) { return v < k.s; });
  auto lo = hi - 1;
  const double t = (s - lo->s) / (hi->s - lo->s);
  return {s, lo->r + t * (hi->r - lo->r), lo->g + t * (hi->g - lo->g), lo->b + t * (hi->b - lo->b)};
}

ResampledColours apply_colour_map(const ColourMapPreset& preset, const std::vector<ControlPoint>& points, std::size_t max_points) {
  // The grid holds every breakpoint of the preset's polyline and of the result (both piecewise linear),
  // so the largest difference over the grid is the largest over [0, 1].
  std::vector<double> x;
  for (int i = 0; i <= 512; ++i) x.push_back(i / 512.0);
  for (const auto& k : preset.knots) x.push_back(k.s);
  for (const auto& p : points) x.push_back(std::clamp(p.s, 0.0, 1.0));
  std::sort(x.begin(), x.end());
  x.erase(std::unique(x.begin(), x.end()), x.end());
  std::vector<bool> forced(x.size(), false);
  forced.front() = forced.back() = true;
  std::size_t repeats = 0;  // a jump of tau is two control points at one s
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double s = std::clamp(points[i].s, 0.0, 1.0);
    forced[std::lower_bound(x.begin(), x.end(), s) - x.begin()] = true;
    if (i > 0 && std::clamp(points[i - 1].s, 0.0, 1.0) == s) ++repeats;
  }
  std::vector<Rgb> y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto c = preset.at(x[i]);
    y[i] = {c.r, c.g, c.b};
  }
  const double target = 1.0 / 255.0 - preset.error;
  std::vector<std::size_t> knots;
  std::vector<Rgb> values;
  double error = 0.0;
  auto count = [&](const std::vector<std::size_t>& k) { return k.size() + repeats; };
  // The fewest points within the target, else the most allowed: chords placed for a tolerance found by
  // bisection, values fitted, then each free knot nudged along the grid while that lowers the error.
  const std::size_t most = std::max<std::size_t>(max_points, 2);
  for (std::size_t n = repeats + 2; n <= most; ++n) {
    double lo = 0.0, hi = 0.05;
    if (count(chords(x, y, forced, 1.0)) > n) continue;  // the forced points alone are more
    while (count(chords(x, y, forced, hi)) > n) hi *= 2.0;
    for (int i = 0; i < 24; ++i) {
      const double mid = 0.5 * (lo + hi);
      (count(chords(x, y, forced, mid)) <= n ? hi : lo) = mid;
    }
    knots = chords(x, y, forced, hi);
    values = fit(x, y, knots, error);
    if (error > target && n == most) {
      for (bool improved = true; improved;) {
        improved = false;
        for (std::size_t a = 1; a + 1 < knots.size(); ++a) {
          if (forced[knots[a]]) continue;
          for (int step : {-16, -4, -1, 1, 4, 16}) {
            const long moved = static_cast<long>(knots[a]) + step;
            if (moved <= static_cast<long>(knots[a - 1]) || moved >= static_cast<long>(knots[a + 1])) continue;
            std::vector<std::size_t> trial = knots;
            trial[a] = static_cast<std::size_t>(moved);
            double e = 0.0;
            std::vector<Rgb> v = fit(x, y, trial, e);
            if (e < error) knots = std::move(trial), values = std::move(v), error = e, improved = true;
          }
        }
      }
    }
    if (error <= target) break;
  }
  if (knots.empty()) {  // more forced points than allowed: keep them all
    knots = chords(x, y, forced, 1.0);
    values = fit(x, y, knots, error);
  }
  ResampledColours out;
  out.error = error + preset.error;
  for (std::size_t a = 0; a < knots.size(); ++a) {
    const double s = x[knots[a]];
    std::vector<double> taus;
    for (const auto& p : points)
      if (std::clamp(p.s, 0.0, 1.0) == s) taus.push_back(p.tau);
    if (taus.empty()) taus.push_back(tau_at(points, s));
    for (double tau : taus) out.points.push_back({s, values[a][0], values[a][1], values[a][2], tau});
  }
  return out;
}

}  // namespace strata
