#include "core/camera.hpp"

#include <cmath>

#include <glm/geometric.hpp>

#include "core/error.hpp"

namespace strata {

glm::dvec3 Camera::to_screen(const glm::dvec3& p) const {
  const glm::dvec3 q = p - target;
  const double x = (glm::dot(q, right) / world_width + 0.5) * width;
  const double y = (0.5 - glm::dot(q, up) / world_height) * height;
  return {x, y, glm::dot(q, direction)};
}

double Camera::depth(const glm::dvec3& p) const { return glm::dot(p - target, direction); }

glm::dvec3 Camera::pixel_origin(int i, int j) const {
  return target + ((i + 0.5) / width - 0.5) * world_width * right + (0.5 - (j + 0.5) / height) * world_height * up;
}

Camera make_camera(const CameraConfig& config, int width, int height, const MeshStats& stats) {
  if (width <= 0 || height <= 0) throw Error("image size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  const double dlen = glm::length(config.direction);
  if (!(dlen > 0.0) || !std::isfinite(dlen)) throw Error("camera.direction must be a non-zero vector");
  Camera c;
  c.width = width;
  c.height = height;
  c.direction = config.direction / dlen;
  const glm::dvec3 r = glm::cross(c.direction, config.up);
  const double rlen = glm::length(r);
  if (!(rlen > 1e-9 * glm::length(config.up))) throw Error("camera.up must not be parallel to camera.direction");
  c.right = r / rlen;
  c.up = glm::cross(c.right, c.direction);

  // The bounding sphere about the box centre; its radius is the farthest corner, which contains every point.
  const glm::dvec3 centre = 0.5 * (stats.bounds_min + stats.bounds_max);
  double radius = 0.5 * glm::length(stats.bounds_max - stats.bounds_min);
  if (!(radius > 0.0)) radius = 1.0;
  c.target = config.target.value_or(centre);
  const double aspect = static_cast<double>(width) / height;
  c.world_height = config.height.value_or(aspect >= 1.0 ? 2.0 * radius : 2.0 * radius / aspect);
  if (!(c.world_height > 0.0) || !std::isfinite(c.world_height)) throw Error("camera.height must be positive");
  c.world_width = c.world_height * aspect;
  return c;
}

glm::dvec3 rotate_about(const glm::dvec3& v, const glm::dvec3& axis, double radians) {
  return v * std::cos(radians) + glm::cross(axis, v) * std::sin(radians) + axis * glm::dot(axis, v) * (1.0 - std::cos(radians));
}

Camera orbit(const Camera& camera, double degrees) {
  if (degrees == 0.0) return camera;
  const double a = degrees * 3.14159265358979323846 / 180.0;
  Camera o = camera;
  o.direction = glm::normalize(rotate_about(camera.direction, camera.up, a));
  o.right = glm::normalize(glm::cross(o.direction, camera.up));
  o.up = glm::cross(o.right, o.direction);
  return o;
}

}  // namespace strata
