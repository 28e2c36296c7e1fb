#version 450
#extension GL_GOOGLE_include_directive : require
// The vulkan projector's first pass: every vertex on screen, in double precision as Camera::to_screen
// computes it (its operations in its order), and snapped (coverage.hpp); beyond ±2^30 pixels it has no
// exact snap and is marked far.
#include "core/vulkan/segment.glsl"
#include "projectors/vulkan_projection.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Positions { float positions[]; };  // x, y, z per vertex
// target (3), direction (3), right (3), up (3), world width, world height, width, height
layout(std430, binding = 1) readonly buffer CameraBlock { double camera[16]; };
layout(std430, binding = 2) writeonly buffer Screen { dvec4 screen[]; };  // x, y (pixels), depth
layout(std430, binding = 3) writeonly buffer Snapped { i64vec2 snapped[]; };

layout(push_constant) uniform Push {
  uint vertex_count;
};

void main() {
  const uint v = invocation_index();
  if (v >= vertex_count) return;
  const dvec3 target = dvec3(camera[0], camera[1], camera[2]);
  const dvec3 direction = dvec3(camera[3], camera[4], camera[5]);
  const dvec3 right = dvec3(camera[6], camera[7], camera[8]);
  const dvec3 up = dvec3(camera[9], camera[10], camera[11]);
  const double world_width = camera[12], world_height = camera[13], width = camera[14], height = camera[15];
  precise const dvec3 q = dvec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]) - target;
  // glm::dot: (x·x' + y·y') + z·z'.
  precise const double qr = q.x * right.x + q.y * right.y + q.z * right.z;
  precise const double qu = q.x * up.x + q.y * up.y + q.z * up.z;
  precise const double qd = q.x * direction.x + q.y * direction.y + q.z * direction.z;
  precise const double xr = div_rn(qr, world_width), yu = div_rn(qu, world_height);
  precise const double x = (xr + 0.5) * width;
  precise const double y = (0.5 - yu) * height;
  screen[v] = dvec4(x, y, qd, 0.0);
  const bool near = abs(x) <= 1073741824.0 && abs(y) <= 1073741824.0;
  snapped[v] = near ? i64vec2(snap(x), snap(y)) : i64vec2(kFarVertex, 0);
}
