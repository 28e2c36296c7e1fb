#pragma once
#include <filesystem>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>

namespace strata {

// Premultiplied RGBA, float32, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<glm::vec4> pixels;

  Image() = default;
  // Throws Error, naming the image and its size, where its pixels do not fit memory.
  Image(int w, int h);
  glm::vec4& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const glm::vec4& at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

// EXR with float32 R, G, B, A channels (half would cap accuracy near 1e-3).
void write_exr(const std::filesystem::path& path, const Image& image);
Image read_exr(const std::filesystem::path& path);

// The image over `background`, each channel rounded to 8 bits as it is (no sRGB curve).
void write_png(const std::filesystem::path& path, const Image& image, const glm::dvec3& background);
// 8-bit RGB values of the PNG write_png() would write.
std::vector<uint8_t> to_rgb8(const Image& image, const glm::dvec3& background);

// DESIGN.md's accuracy figures of `test` against `truth`, over premultiplied RGBA.
struct Accuracy {
  double rmse = 0.0;
  double max_abs = 0.0;
  double psnr = 0.0;            // +inf when identical
  double share_off_8bit = 0.0;  // pixels with any channel off by more than 1/255
};
Accuracy compare_images(const Image& truth, const Image& test);
nlohmann::json to_json(const Accuracy& a);

}  // namespace strata
