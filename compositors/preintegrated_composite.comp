#version 450
#extension GL_GOOGLE_include_directive : require
// Pre-integrated compositing after Moreland & Angel (2004): Ψ(τ_a·ℓ, τ_b·ℓ) from a 2-D table that does not
// depend on the transfer function, bilinearly interpolated, axes mapped by d / (1 + d) onto [0, 1).
// Segments are still split at control points, so the table's resolution is the only error.
#include "core/vulkan/segment.glsl"

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 3) buffer Rgba { vec4 rgba[]; };
layout(std430, binding = 4) readonly buffer Longs { uint longs[]; };
layout(std430, binding = 5) readonly buffer PsiTable { float psi_table[]; };

#include "compositors/piecewise.glsl"

layout(push_constant) uniform Push {
  uint count;
  uint points_count;
  float range_min;
  float range_scale;
  uint window;
  uint mode;
  uint window_begin;
  uint table_size;
};

float psi(float p, float q) {
  const float da = p, db = p + 2.0 * q;  // τ_a·ℓ and τ_b·ℓ
  const float n1 = float(table_size - 1u);
  const float x = da / (1.0 + da) * n1, y = max(db, 0.0) / (1.0 + max(db, 0.0)) * n1;
  const uint i = min(uint(x), table_size - 2u), j = min(uint(y), table_size - 2u);
  const float fx = x - float(i), fy = y - float(j);
  const uint r0 = j * table_size + i, r1 = r0 + table_size;
  return mix(mix(psi_table[r0], psi_table[r0 + 1u], fx), mix(psi_table[r1], psi_table[r1 + 1u], fx), fy);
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
