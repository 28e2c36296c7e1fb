#pragma once
#include <optional>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "core/mesh/mesh.hpp"

namespace strata {

// The scene's [camera] table; a missing target/height is fitted to the mesh's bounding sphere.
struct CameraConfig {
  std::optional<glm::dvec3> target;
  glm::dvec3 direction{-1.0, -0.8, -0.6};
  glm::dvec3 up{0.0, 0.0, 1.0};
  std::optional<double> height;
};

// DESIGN.md's orthographic camera. Screen space: x grows to the right and y downwards in pixel units,
// with pixel (i, j)'s centre at (i + 0.5, j + 0.5); depth is the signed distance from the image plane
// through `target` along `direction`. (x, y, depth) is a right-handed frame.
struct Camera {
  int width = 0;   // pixels
  int height = 0;  // pixels
  glm::dvec3 target{0.0};
  glm::dvec3 direction{0.0, 0.0, 1.0};  // d, unit
  glm::dvec3 right{1.0, 0.0, 0.0};      // normalise(d × up)
  glm::dvec3 up{0.0, 1.0, 0.0};         // right × d
  double world_height = 1.0;            // world units spanned by the image height
  double world_width = 1.0;

  // (x, y) in pixel units and depth, for a world point.
  glm::dvec3 to_screen(const glm::dvec3& p) const;
  double depth(const glm::dvec3& p) const;
  // The world point on the image plane through which pixel (i, j)'s ray passes.
  glm::dvec3 pixel_origin(int i, int j) const;
  // World length of one pixel (square pixels).
  double pixel_size() const { return world_height / height; }
};

// v turned by `radians` about the unit vector `axis` (Rodrigues' rotation).
glm::dvec3 rotate_about(const glm::dvec3& v, const glm::dvec3& axis, double radians);

// The camera turned about its up axis by `degrees` around its target: the orbit of `parallel.orbit` and
// of the viewer's horizontal drag.
Camera orbit(const Camera& camera, double degrees);

// Builds the camera for a W×H image. Throws Error when direction and up are parallel or zero.
Camera make_camera(const CameraConfig& config, int width, int height, const MeshStats& mesh_stats);

}  // namespace strata
