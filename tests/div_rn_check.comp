#version 450
#extension GL_GOOGLE_include_directive : require
// tests/test_div_rn.cpp: the vulkan projector's correctly rounded division (vulkan_projection.glsl's
// div_rn_from) started from a quotient `nudge` ulps off a / b, or off by a factor 1 + `relative` (a float's
// precision, which is all Vulkan asks of a double division), as a device whose division is that coarse would
// give it.
#include "core/vulkan/segment.glsl"
#include "projectors/vulkan_projection.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Pairs { dvec2 pairs[]; };  // a, b
layout(std430, binding = 1) writeonly buffer Out { dvec2 results[]; };  // the start, the result

layout(push_constant) uniform Push {
  uint count;
  int nudge;
  float relative;
};

void main() {
  const uint i = invocation_index();
  if (i >= count) return;
  const double a = pairs[i].x, b = pairs[i].y;
  precise double q = a / b;
  for (int k = 0; k < abs(nudge); ++k)
    if (!(isinf(q) || isnan(q) || q == 0.0)) q = neighbour(q, nudge > 0);
  q *= 1.0 + double(relative);
  results[i] = dvec2(q, div_rn_from(a, b, q));
}
