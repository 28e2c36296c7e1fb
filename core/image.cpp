#include "core/image.hpp"

#include <algorithm>
#include <cmath>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <stb_image_write.h>

#include "core/error.hpp"
#include "core/memory.hpp"

namespace strata {

Image::Image(int w, int h) : width(w), height(h) {
  size_buffer(pixels, static_cast<std::size_t>(w) * h,
              "the pixels of a " + std::to_string(w) + "x" + std::to_string(h) + " image", glm::vec4(0.0f));
}

void write_exr(const std::filesystem::path& path, const Image& image) {
  try {
    Imf::Header header(image.width, image.height);
    const char* names[] = {"R", "G", "B", "A"};
    for (const char* n : names) header.channels().insert(n, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer fb;
    char* base = const_cast<char*>(reinterpret_cast<const char*>(image.pixels.data()));
    for (int c = 0; c < 4; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), sizeof(glm::vec4),
                                     sizeof(glm::vec4) * image.width));
    file.setFrameBuffer(fb);
    file.writePixels(image.height);
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot write EXR: " + e.what());
  }
}

Image read_exr(const std::filesystem::path& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    Image image(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1);
    Imf::FrameBuffer fb;
    char* base = reinterpret_cast<char*>(image.pixels.data()) -
                 (static_cast<std::ptrdiff_t>(dw.min.y) * image.width + dw.min.x) * sizeof(glm::vec4);
    const char* names[] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), sizeof(glm::vec4),
                                     sizeof(glm::vec4) * image.width, 1, 1, c == 3 ? 1.0 : 0.0));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return image;
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot read EXR: " + e.what());
  }
}

std::vector<uint8_t> to_rgb8(const Image& image, const glm::dvec3& background) {
  std::vector<uint8_t> rgb;
  size_buffer(rgb, static_cast<std::size_t>(image.width) * image.height * 3,
              "the 8-bit RGB of a " + std::to_string(image.width) + "x" + std::to_string(image.height) + " image");
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const glm::vec4& p = image.pixels[i];
    for (int c = 0; c < 3; ++c) {
      const double v = p[c] + (1.0 - p.a) * background[c];
      rgb[i * 3 + c] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
    }
  }
  return rgb;
}

void write_png(const std::filesystem::path& path, const Image& image, const glm::dvec3& background) {
  const auto rgb = to_rgb8(image, background);
  if (!stbi_write_png(path.c_str(), image.width, image.height, 3, rgb.data(), image.width * 3))
    throw Error(path.string() + ": cannot write PNG");
}

Accuracy compare_images(const Image& truth, const Image& test) {
  if (truth.width != test.width || truth.height != test.height)
    throw Error("images differ in size: " + std::to_string(truth.width) + "x" + std::to_string(truth.height) + " vs " +
                std::to_string(test.width) + "x" + std::to_string(test.height));
  Accuracy a;
  double sum2 = 0.0;
  std::size_t off = 0;
  for (std::size_t i = 0; i < truth.pixels.size(); ++i) {
    bool pixel_off = false;
    for (int c = 0; c < 4; ++c) {
      const double d = std::abs(static_cast<double>(truth.pixels[i][c]) - test.pixels[i][c]);
      sum2 += d * d;
      a.max_abs = std::max(a.max_abs, d);
      pixel_off |= d > 1.0 / 255.0;
    }
    off += pixel_off;
  }
  const double n = static_cast<double>(truth.pixels.size());
  a.rmse = n > 0 ? std::sqrt(sum2 / (4.0 * n)) : 0.0;
  a.psnr = a.rmse > 0 ? -20.0 * std::log10(a.rmse) : INFINITY;
  a.share_off_8bit = n > 0 ? off / n : 0.0;
  return a;
}

nlohmann::json to_json(const Accuracy& a) {
  // JSON has no infinity: identical images report psnr as null.
  return {{"rmse", a.rmse},
          {"max_abs", a.max_abs},
          {"psnr", std::isfinite(a.psnr) ? nlohmann::json(a.psnr) : nlohmann::json(nullptr)},
          {"share_off_8bit", a.share_off_8bit}};
}

}  // namespace strata
