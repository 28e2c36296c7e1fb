// What the vulkan projector's shaders share (vulkan_projector.cpp): the exact arithmetic of DESIGN.md's
// coverage rule as the CPU projectors do it (coverage.hpp): vertices in double precision snapped to a
// 2^-24-pixel grid, edge functions of the snapped integers exact, in 64 bits where the cell is small
// enough and in 128 bits built from 64-bit halves otherwise, the top-left rule on shared edges; values
// interpolated in double on the faces' planes at the pixel centres, with the CPU's operations in the
// CPU's order (`precise`: no fused multiply-adds), so every pixel gets the CPU projectors' segments.
#ifndef STRATA_VULKAN_PROJECTION_GLSL
#define STRATA_VULKAN_PROJECTION_GLSL

#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_ARB_gpu_shader_int64 : require

const int64_t kSubpixel = int64_t(1) << 24;
const int64_t kFarVertex = int64_t(0x8000000000000000ul);

// The representable neighbour of a finite, nonzero q toward +∞ (up) or −∞.
double neighbour(double q, bool up) {
  return int64BitsToDouble(doubleBitsToInt64(q) + (((q > 0.0) == up) ? 1l : -1l));
}

// a − q·b exactly, where q is within an ulp of a / b (the residual is then representable): q·b as the exact
// sum p + e of Dekker's product (Veltkamp's split into 26-bit halves, no fused multiply-add: Vulkan lets fma
// round twice, and lavapipe's does), a − p exact by Sterbenz's lemma, and that less e exact as the result
// is representable. Only additions and products, each `precise` so none is fused or reordered.
double residual(double a, double b, double q) {
  precise const double cq = 134217729.0 * q, cb = 134217729.0 * b;  // 2^27 + 1
  precise const double qh = cq - (cq - q), ql = q - qh, bh = cb - (cb - b), bl = b - bh;
  precise const double p = q * b;
  precise const double e = ((qh * bh - p) + qh * bl + ql * bh) + ql * bl;
  precise const double r = (a - p) - e;
  return r;
}

// a / b correctly rounded, as the CPU's division is: Vulkan lets a double division be as coarse as a float's,
// and an ulp in a vertex's place can move its snap and so a pixel's coverage. A quotient more than a few
// ulps off (a float's precision is 2^29 ulps) first takes up to two Newton steps q + (a − q·b) / b, each
// squaring its relative error however coarse the division; then, within a few ulps, each step to the
// neighbour on the residual's side is taken while it shrinks the residual, since the nearest quotient is
// the one whose residual a − q·b is smallest in magnitude (a true quotient never lies halfway). The residual
// is exact within an ulp and good to double precision within a factor of 2 of a / b. Where the division was
// already right (lavapipe's is) no step is taken.
double div_rn_from(double a, double b, double q) {
  if (isinf(q) || isnan(q) || q == 0.0 || abs(q) < 1e-290 || abs(q) > 1e290 || abs(b) > 1e290) return q;
  precise double r = residual(a, b, q);
  for (int i = 0; i < 2; ++i) {
    precise const double ulp = abs(neighbour(q, true) - q);
    if (!(abs(r) > 4.0 * ulp * abs(b))) break;
    precise const double step = r / b;
    q = q + step;
    r = residual(a, b, q);
  }
  for (int i = 0; i < 4; ++i) {
    if (r == 0.0) break;
    precise const double next = neighbour(q, (r > 0.0) == (b > 0.0));
    precise const double r_next = residual(a, b, next);
    if (!(abs(r_next) < abs(r))) break;
    q = next;
    r = r_next;
  }
  return q;
}

double div_rn(double a, double b) {
  precise const double q = a / b;
  return div_rn_from(a, b, q);
}

// a·b as a signed 128-bit value (hi, lo), |a|, |b| < 2^62.
void mul128(int64_t a, int64_t b, out int64_t hi, out uint64_t lo) {
  const bool negative = (a < 0) != (b < 0);
  const uint64_t x = uint64_t(a < 0 ? -a : a), y = uint64_t(b < 0 ? -b : b);
  const uint64_t xl = x & 0xffffffffu, xh = x >> 32, yl = y & 0xffffffffu, yh = y >> 32;
  const uint64_t ll = xl * yl, lh = xl * yh, hl = xh * yl, hh = xh * yh;
  const uint64_t mid = (ll >> 32) + (lh & 0xffffffffu) + (hl & 0xffffffffu);
  uint64_t l = (ll & 0xffffffffu) | (mid << 32);
  uint64_t h = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
  if (negative) {
    l = ~l + 1u;
    h = ~h + (l == 0u ? 1u : 0u);
  }
  hi = int64_t(h);
  lo = l;
}

// The sign of a·b − c·d, exactly.
int sign_of_difference(int64_t a, int64_t b, int64_t c, int64_t d, bool small) {
  if (small) {
    const int64_t e = a * b - c * d;
    return e > 0 ? 1 : e < 0 ? -1 : 0;
  }
  int64_t ph, qh;
  uint64_t pl, ql;
  mul128(a, b, ph, pl);
  mul128(c, d, qh, ql);
  if (ph != qh) return ph > qh ? 1 : -1;
  return pl > ql ? 1 : pl < ql ? -1 : 0;
}

// The sign of twice the signed area of (a, b, c) (coverage.hpp orient2d). `small`: every coordinate
// difference within the cell is below 2^31, so the products fit 64 bits.
int orient_sign(i64vec2 a, i64vec2 b, i64vec2 c, bool small) {
  return sign_of_difference(b.x - a.x, c.y - a.y, b.y - a.y, c.x - a.x, small);
}

// coverage.hpp's inside_edge: pixel centre q on the inner side of a→b, the top-left rule on the edge.
bool inside_edge(i64vec2 a, i64vec2 b, i64vec2 q, int orientation, bool small) {
  const int e = orient_sign(a, b, q, small) * orientation;
  if (e != 0) return e > 0;
  const int64_t nx = -(b.y - a.y) * orientation, ny = (b.x - a.x) * orientation;
  return nx > 0 || (nx == 0 && ny > 0);
}

int64_t pixel_centre(int i) { return int64_t(i) * kSubpixel + kSubpixel / 2; }

// coverage.hpp's centres_within: the pixel centres in [lo, hi] (snapped units), clamped to 0..size − 1.
int64_t floor_div(int64_t a, int64_t b) { return a / b - ((a % b != 0 && ((a < 0) != (b < 0))) ? 1 : 0); }
ivec2 centres_within(int64_t lo, int64_t hi, int size) {
  const int64_t first = -floor_div(-(lo - kSubpixel / 2), kSubpixel);
  const int64_t last = floor_div(hi - kSubpixel / 2, kSubpixel);
  return ivec2(int(max(first, int64_t(0))), int(min(last, int64_t(size - 1))));
}

// coverage.hpp's snap: round half away from zero on the 2^-24 grid (exact below 2^52; above, v is an
// integer already).
int64_t snap(double pixel_coordinate) {
  precise const double v = pixel_coordinate * double(kSubpixel);
  if (!(abs(v) < 4503599627370496.0)) return int64_t(v);
  const int64_t t = int64_t(v);
  precise const double f = v - double(t);
  return t + (f >= 0.5 ? 1 : 0) - (f <= -0.5 ? 1 : 0);
}

// coverage.hpp's make_segment's rounding, −0 made +0 so that equal segments are equal bit for bit. Below
// the least normal float the host rounds to a subnormal, which Vulkan lets a device flush to zero in the
// conversion; there the float is built from its bits: |x| · 2^149 is exact, and its nearest integer (ties
// to even, as the host rounds) is the subnormal's significand (2^23: the least normal).
float to_float(double x) {
  if (abs(x) < 1.1754943508222875e-38) {
    const uint m = uint(roundEven(abs(x) * int64BitsToDouble(int64_t(1023 + 149) << 52)));
    return m == 0u ? 0.0 : uintBitsToFloat((x < 0.0 ? 0x80000000u : 0u) | m);
  }
  return float(x);
}

#endif
