#version 450
#extension GL_GOOGLE_include_directive : require
// The paper's compositing: each sorted list integrated back to front, Ns samples per segment, colour and
// extinction from a 1-D table of the transfer function. With FP16 the running colour is kept in half
// precision, as in the paper's 16-bit framebuffer. Mode 0: one invocation per list. Mode 1: one window of
// each long list per dispatch, the running colour carried between dispatches, so that no invocation
// exceeds lavapipe's loop budget.
#include "core/vulkan/segment.glsl"
#ifdef FP16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#define ACC f16vec4
#else
#define ACC vec4
#endif

layout(local_size_x = STRATA_LOCAL_SIZE) in;
layout(std430, binding = 0) readonly buffer Segments { vec4 segments[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 2) readonly buffer Table { vec4 table[]; };  // r, g, b, tau over s in [0, 1]
layout(std430, binding = 3) buffer Rgba { vec4 rgba[]; };
layout(std430, binding = 4) readonly buffer Longs { uint longs[]; };  // batch-local indices of long lists

layout(push_constant) uniform Push {
  uint count;  // lists (mode 0) or long lists (mode 1)
  uint samples;
  uint table_size;
  float range_min;
  float range_scale;  // 1 / (range max − range min), or 0 for a constant field
  uint window;        // mode 0: longest list composited whole; mode 1: segments per window
  uint mode;
  uint window_begin;
};

// 1 − e^(−x) without the cancellation that costs fp32 percents when a thin sample has x ~ 1e−6.
float opacity(float x) { return x < 1e-2 ? x * (1.0 - x * (0.5 - x * (1.0 / 6.0))) : 1.0 - exp(-x); }

vec4 lookup(float raw) {
  const float x = clamp((raw - range_min) * range_scale, 0.0, 1.0) * float(table_size - 1u);
  const uint i = min(uint(x), table_size - 2u);
  return mix(table[i], table[i + 1u], x - float(i));
}

void main() {
  const uint i = invocation_index();
  if (i >= count) return;
  const uint list = mode == 0u ? i : longs[i];
  const uint first = offsets[list], n = offsets[list + 1] - first;
  uint begin = 0u, end = n;
  ACC acc = ACC(0.0);
  if (mode == 0u) {
    if (n > window) return;
  } else {
    if (window_begin >= n) return;
    begin = window_begin;
    end = min(n, window_begin + window);
    if (begin > 0u) acc = ACC(rgba[list]);
  }
  for (uint k = first + begin; k < first + end; ++k) {
    const Segment s = unpack_segment(segments[k]);
    const float step = s.len / float(samples);
    for (uint j = samples; j-- > 0u;) {
      const float f = (float(j) + 0.5) / float(samples);
      const vec4 ct = lookup(mix(s.s_front, s.s_back, f));
      const float alpha = opacity(ct.w * step);
      // acc + α·((c, 1) − acc) rather than α·(c, 1) + (1 − α)·acc: a rounded 1 − α would bias thin
      // samples by percents, always the same way.
      acc += ACC(alpha) * (ACC(vec4(ct.rgb, 1.0)) - acc);
    }
  }
  rgba[list] = vec4(acc);
}
