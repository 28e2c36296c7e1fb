// Shared by the exact and pre-integrated compositors: a segment split at the transfer function's control
// points into pieces along which colour and extinction are linear, each piece's light in closed form up
// to Ψ = ∫₀¹ e^(−T(x)) dx, T(x) = p·x + q·x² its optical depth from the piece's entry.
//   piece colour (premultiplied, seen from the piece's entry) = c_a·A + (c_b − c_a)·(Ψ − e^(−T₁)),
//   A = 1 − e^(−T₁), T₁ = T(1) = (τ_a + τ_b)·ℓ / 2,
// which follows from integrating c·τ·e^(−T) by parts. How Ψ is obtained is the including shader's
// choice: psi(p, q).
#ifndef STRATA_PIECEWISE_GLSL
#define STRATA_PIECEWISE_GLSL

struct ControlPoint {
  vec4 colour_tau;  // r, g, b, tau
  vec4 s;           // x: normalised scalar
};
layout(std430, binding = 2) readonly buffer Points { ControlPoint points[]; };

// 1 − e^(−x) without fp32's cancellation for small x.
float opacity(float x) { return x < 1e-2 ? x * (1.0 - x * (0.5 - x * (1.0 / 6.0))) : 1.0 - exp(-x); }

// The linear piece of the transfer function holding normalised scalar `inside`, evaluated at `u`; the end
// values hold outside the first and last points.
vec4 tf_piece(uint count, float inside, float u) {
  if (!(inside > points[0].s.x)) return points[0].colour_tau;
  if (!(inside < points[count - 1u].s.x)) return points[count - 1u].colour_tau;
  uint k = 1u;
  while (k < count - 1u && !(inside < points[k].s.x)) ++k;
  const float a = points[k - 1u].s.x, b = points[k].s.x;
  return mix(points[k - 1u].colour_tau, points[k].colour_tau, (u - a) / (b - a));
}

float psi(float p, float q);

// One segment's premultiplied colour (rgb) and optical depth, pieces taken front to back.
vec3 segment_light(uint count, float u0, float u1, float len, out float depth) {
  vec3 colour = vec3(0.0);
  depth = 0.0;
  float f0 = 0.0;
  const bool rising = u1 > u0;
  // Control points strictly between u0 and u1 split the segment; walking the sorted points upwards
  // (rising scalar) or downwards meets them in the order the ray does.
  for (uint i = 0u; i <= count; ++i) {
    float f1 = 1.0;
    if (i < count) {
      const float ps = points[rising ? i : count - 1u - i].s.x;
      if (!(rising ? (ps > u0 && ps < u1) : (ps < u0 && ps > u1))) continue;
      f1 = (ps - u0) / (u1 - u0);
    }
    if (f1 > f0 && depth < 30.0) {
      const float ua = u0 + (u1 - u0) * f0, ub = u0 + (u1 - u0) * f1;
      const float mid = 0.5 * (ua + ub);
      const vec4 a = tf_piece(count, mid, ua), b = tf_piece(count, mid, ub);
      const float l = (f1 - f0) * len;
      const float p = a.w * l, q = 0.5 * (b.w - a.w) * l;
      const float t1 = p + q;
      colour += exp(-depth) * (a.rgb * opacity(t1) + (b.rgb - a.rgb) * (psi(p, q) - exp(-t1)));
      depth += t1;
    }
    f0 = f1;
  }
  return colour;
}

// The compositor's list loop: back to front over segments [begin, end) of a list, blending each segment's
// light over what lies behind it. acc + α·(C/α − acc) rather than C + (1 − α)·acc: a rounded 1 − α biases
// thin segments by percents, always the same way.
vec4 composite_range(uint first, uint begin, uint end, uint count, float range_min, float range_scale, vec4 acc) {
  for (uint k = first + begin; k < first + end; ++k) {
    const Segment s = unpack_segment(segments[k]);
    const float u0 = (s.s_front - range_min) * range_scale, u1 = (s.s_back - range_min) * range_scale;
    float depth;
    const vec3 light = segment_light(count, u0, u1, s.len, depth);
    const float alpha = opacity(depth);
    acc = vec4(light + acc.rgb - alpha * acc.rgb, alpha + acc.a - alpha * acc.a);
  }
  return acc;
}

#endif
