#version 450
#extension GL_GOOGLE_include_directive : require
// The paper's compositing: each sorted list integrated back to front, Ns samples per segment, colour and
// extinction from a 1-D table of the transfer function. With FP16 the running colour is kept in half
// precision, as in the paper's 16-bit framebuffer.
#include "segment.glsl"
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
layout(std430, binding = 3) writeonly buffer Rgba { vec4 rgba[]; };

layout(push_constant) uniform Push {
  uint list_count;
  uint samples;
  uint table_size;
  float range_min;
  float range_scale;  // 1 / (range max − range min), or 0 for a constant field
};

vec4 lookup(float raw) {
  const float x = clamp((raw - range_min) * range_scale, 0.0, 1.0) * float(table_size - 1u);
  const uint i = min(uint(x), table_size - 2u);
  return mix(table[i], table[i + 1u], x - float(i));
}

void main() {
  const uint list = invocation_index();
  if (list >= list_count) return;
  ACC acc = ACC(0.0);
  const uint end = offsets[list + 1];
  for (uint k = offsets[list]; k < end; ++k) {
    const Segment s = unpack_segment(segments[k]);
    const float step = s.len / float(samples);
    for (uint j = samples; j-- > 0u;) {
      const float f = (float(j) + 0.5) / float(samples);
      const vec4 ct = lookup(mix(s.s_front, s.s_back, f));
      const float alpha = 1.0 - exp(-ct.w * step);
      acc = ACC(vec4(ct.rgb * alpha, alpha)) + ACC(1.0 - alpha) * acc;
    }
  }
  rgba[list] = vec4(acc);
}
