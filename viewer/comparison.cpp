#include "viewer/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/common.hpp>

#include "core/error.hpp"
#include "viewer/colour_maps.hpp"

namespace strata {

namespace {
constexpr std::pair<CompareMode, const char*> kModes[] = {
    {CompareMode::off, "off"},
    {CompareMode::split, "split"},
    {CompareMode::toggle, "toggle"},
    {CompareMode::difference, "difference"},
    {CompareMode::a_vs_reference, "a-reference"},
    {CompareMode::b_vs_reference, "b-reference"},
};

const ColourMapPreset& inferno() {
  for (const auto& p : colour_map_presets())
    if (std::string(p.name) == "Inferno") return p;
  throw Error("the Inferno preset is missing");
}
}  // namespace

const char* to_string(CompareMode mode) {
  for (const auto& [m, name] : kModes)
    if (m == mode) return name;
  return "?";
}

CompareMode parse_compare_mode(const std::string& text) {
  std::string valid;
  for (const auto& [m, name] : kModes) {
    if (text == name) return m;
    valid += (valid.empty() ? "" : ", ") + std::string(name);
  }
  throw Error("unknown view '" + text + "' (valid: " + valid + ")");
}

std::vector<uint8_t> to_rgba8(const Image& image, const glm::dvec3& background) {
  const std::vector<uint8_t> rgb = to_rgb8(image, background);
  std::vector<uint8_t> out(rgb.size() / 3 * 4);
  for (std::size_t i = 0, j = 0; i < rgb.size(); i += 3, j += 4) out[j] = rgb[i], out[j + 1] = rgb[i + 1], out[j + 2] = rgb[i + 2], out[j + 3] = 255;
  return out;
}

std::vector<uint8_t> split_rgba8(const std::vector<uint8_t>& left, const std::vector<uint8_t>& right, int w, int divider) {
  std::vector<uint8_t> out = right;
  const std::size_t row = static_cast<std::size_t>(w) * 4, keep = static_cast<std::size_t>(std::clamp(divider, 0, w)) * 4;
  for (std::size_t y = 0; y < out.size() / row; ++y) std::copy_n(left.begin() + y * row, keep, out.begin() + y * row);
  return out;
}

std::vector<float> difference(const Image& truth, const Image& test) {
  if (truth.width != test.width || truth.height != test.height) throw Error("difference of images of different sizes");
  std::vector<float> d(truth.pixels.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    const glm::vec4 e = glm::abs(truth.pixels[i] - test.pixels[i]);
    d[i] = std::max(std::max(e.r, e.g), std::max(e.b, e.a));
  }
  return d;
}

void difference_colour(double v, uint8_t rgb[3]) {
  const auto c = inferno().at(std::clamp(v, 0.0, 1.0));
  rgb[0] = static_cast<uint8_t>(std::lround(c.r * 255.0));
  rgb[1] = static_cast<uint8_t>(std::lround(c.g * 255.0));
  rgb[2] = static_cast<uint8_t>(std::lround(c.b * 255.0));
}

std::vector<uint8_t> difference_rgba8(const std::vector<float>& diff, double top) {
  std::vector<uint8_t> out(diff.size() * 4, 255);
  for (std::size_t i = 0; i < diff.size(); ++i) difference_colour(top > 0.0 ? diff[i] / top : 0.0, &out[i * 4]);
  return out;
}

}  // namespace strata
