#version 450
#extension GL_GOOGLE_include_directive : require
// The exact compositor: segments split at control points, each linear piece in closed form but for
// Ψ = ∫₀¹ e^(−T(x)) dx, taken by 4-point Gauss–Legendre on sub-intervals over which T grows by at most
// about one (at most 32, up to T = 16, beyond which e^(−T) < 1e−7). Mode 0: one invocation per list;
// mode 1: windows of long lists with the running colour carried (lavapipe's loop budget).
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 3) buffer Rgba { vec4 rgba[]; };
layout(std430, binding = 4) readonly buffer Longs { uint longs[]; };

#include "compositors/piecewise.glsl"

layout(push_constant) uniform Push {
  uint count;  // lists (mode 0) or long lists (mode 1)
  uint points_count;
  float range_min;
  float range_scale;
  uint window;
  uint mode;
  uint window_begin;
};

float psi(float p, float q) {
  const float t1 = p + q;
  // Where T reaches 16 (T is increasing since τ ≥ 0): the root of q·x² + p·x = 16 in (0, 1).
  const float xmax = t1 > 16.0 ? 32.0 / (p + sqrt(max(p * p + 64.0 * q, 0.0))) : 1.0;
  const float slope = max(p, p + 2.0 * q * xmax);
  const uint m = clamp(uint(ceil(slope * xmax)), 1u, 32u);
  const float h = xmax / float(m);
  const vec4 node = vec4(0.0694318442, 0.3300094782, 0.6699905218, 0.9305681558);
  const vec4 weight = vec4(0.1739274226, 0.3260725774, 0.3260725774, 0.1739274226);
  float sum = 0.0;
  for (uint j = 0u; j < m; ++j) {
    const vec4 x = (float(j) + node) * h;
    sum += dot(weight, exp(-(p * x + q * x * x)));
  }
  return sum * h;
}

void main() {
  const uint i = invocation_index();
  if (i >= count) return;
  const uint list = mode == 0u ? i : longs[i];
  const uint first = offsets[list], n = offsets[list + 1] - first;
  vec4 acc = vec4(0.0);
  uint begin = 0u, end = n;
  if (mode == 0u) {
    if (n > window) return;
  } else {
    if (window_begin >= n) return;
    begin = window_begin;
    end = min(n, window_begin + window);
    if (begin > 0u) acc = rgba[list];
  }
  rgba[list] = composite_range(first, begin, end, points_count, range_min, range_scale, acc);
}
