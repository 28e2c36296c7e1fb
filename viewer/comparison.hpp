#pragma once
#include <cstdint>
#include <vector>

#include "core/image.hpp"

namespace strata {

// How the window shows a method set B beside A.
enum class CompareMode { off, split, toggle, difference, a_vs_reference, b_vs_reference };
const char* to_string(CompareMode mode);
CompareMode parse_compare_mode(const std::string& text);  // throws Error on an unknown name

// The image shown, RGBA8, top row first, opaque.
std::vector<uint8_t> to_rgba8(const Image& image, const glm::dvec3& background);
// Columns left of `divider` (pixels) from `left`, the rest from `right`; both w×h RGBA8.
std::vector<uint8_t> split_rgba8(const std::vector<uint8_t>& left, const std::vector<uint8_t>& right, int w, int divider);
// The largest |truth − test| over the four premultiplied channels of each pixel.
std::vector<float> difference(const Image& truth, const Image& test);
// Each difference as a colour of the Inferno preset, 0 black, `top` and above the brightest.
std::vector<uint8_t> difference_rgba8(const std::vector<float>& diff, double top);
// The colour a difference map gives v in [0, 1] (for the colour bar).
void difference_colour(double v, uint8_t rgb[3]);

}  // namespace strata
