#pragma once
// The AVX2 lane policy of the span rasteriser (span_projector.hpp): eight pixels per step, depths in
// double precision four lanes at a time. Only these functions (and what `run` inlines) are compiled for
// AVX2 (gnu::target), and the anonymous namespace gives each including unit its own copy, so nothing
// compiled for AVX2 is shared with code that runs without a check. Users check the CPU first.
#include <immintrin.h>

#include <algorithm>
#include <array>

#include "core/segment.hpp"
#include "projectors/projection_driver.hpp"
#include "projectors/span_projector.hpp"

namespace strata {
namespace {

struct Avx2Lanes {
  static constexpr int width = 8;

  // Runs f (always inlined: see SpanKernel) compiled for this instruction set.
  template <class F>
  [[gnu::target("avx2")]] static void run(const F& f) {
    f();
  }

  // Row r's edge bounds from the cell's edge lines (span::EdgeLines), clamped to [0, width], as 8 × int16.
  template <class Lines>
  [[gnu::target("avx2")]] static __m128i bounds(const Lines& l, int r, int width) {
    const __m256d row = _mm256_set1_pd(r), zero = _mm256_setzero_pd(), w = _mm256_set1_pd(width);
    __m128i half[2];
    for (int h = 0; h < 2; ++h) {
      const __m256d x = _mm256_add_pd(_mm256_load_pd(l.a + 4 * h), _mm256_mul_pd(_mm256_load_pd(l.b + 4 * h), row));
      const __m256d c = _mm256_round_pd(_mm256_div_pd(x, _mm256_load_pd(l.d + 4 * h)), _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
      half[h] = _mm256_cvtpd_epi32(_mm256_min_pd(_mm256_max_pd(c, zero), w));
    }
    return _mm_packs_epi32(half[0], half[1]);
  }

  // The planes of the faces in a cell's slots (span::face_planes), one slot a lane: the same operations in
  // the same order, so the same values.
  template <class Points, class Values, class Planes>
  [[gnu::target("avx2")]] static void face_planes(const Points& p, const Values& s, uint32_t slot_faces, double x, double y,
                                                  Planes& out) {
    const __m256d X = _mm256_setr_pd(p[0].x, p[1].x, p[2].x, p[3].x), Y = _mm256_setr_pd(p[0].y, p[1].y, p[2].y, p[3].y);
    const __m256d Z = _mm256_setr_pd(p[0].z, p[1].z, p[2].z, p[3].z), S = _mm256_loadu_pd(s.data());
    // Each slot's face index in both 32-bit halves of its lane, then the face's c-th vertex, then the
    // permutation picking that vertex's double.
    const __m256i face = _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32(static_cast<int>(slot_faces)), _mm256_setr_epi32(0, 0, 2, 2, 4, 4, 6, 6)),
                                          _mm256_set1_epi32(3));
    __m256d v[3][4];
    for (int c = 0; c < 3; ++c) {
      const __m256i corner = _mm256_setr_epi32(kFaces[0][c], kFaces[1][c], kFaces[2][c], kFaces[3][c], 0, 0, 0, 0);
      const __m256i vertex = _mm256_permutevar8x32_epi32(corner, face);
      const __m256i pick = _mm256_add_epi32(_mm256_add_epi32(vertex, vertex), _mm256_setr_epi32(0, 1, 0, 1, 0, 1, 0, 1));
      v[c][0] = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(X), pick));
      v[c][1] = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(Y), pick));
      v[c][2] = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(Z), pick));
      v[c][3] = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(S), pick));
    }
    const __m256d bx = _mm256_sub_pd(v[1][0], v[0][0]), by = _mm256_sub_pd(v[1][1], v[0][1]);
    const __m256d dx = _mm256_sub_pd(v[2][0], v[0][0]), dy = _mm256_sub_pd(v[2][1], v[0][1]);
    const __m256d inv = _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sub_pd(_mm256_mul_pd(bx, dy), _mm256_mul_pd(by, dx)));
    const __m256d px = _mm256_sub_pd(_mm256_set1_pd(x), v[0][0]), py = _mm256_sub_pd(_mm256_set1_pd(y), v[0][1]);
    double* at[2] = {out.z0, out.s0};
    double* across[2] = {out.zx, out.sx};
    double* down[2] = {out.zy, out.sy};
    for (int q = 0; q < 2; ++q) {
      const __m256d a = v[0][2 + q], db = _mm256_sub_pd(v[1][2 + q], a), dd = _mm256_sub_pd(v[2][2 + q], a);
      const __m256d vx = _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(db, dy), _mm256_mul_pd(dd, by)), inv);
      const __m256d vy = _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(dd, bx), _mm256_mul_pd(db, dx)), inv);
      _mm256_store_pd(at[q], _mm256_add_pd(_mm256_add_pd(a, _mm256_mul_pd(vx, px)), _mm256_mul_pd(vy, py)));
      _mm256_store_pd(across[q], vx);
      _mm256_store_pd(down[q], vy);
    }
  }

  // Rows r and r + 1 at once: their bounds (as `bounds`) and memo words (as span::row_words, one row a
  // 128-bit half), and each row's covered columns [first, end).
  static constexpr bool row_pairs = true;
  template <class Lines>
  [[gnu::target("avx2")]] static std::array<int, 4> row_pair(const Lines& l, int r, int width, const __m128i* pick,
                                                             __m128i positive, __m128i negative, uint32_t* memo) {
    const __m256i b = _mm256_set_m128i(bounds(l, r + 1, width), bounds(l, r, width));
    const __m256i p0 = _mm256_shuffle_epi8(b, _mm256_broadcastsi128_si256(pick[0]));
    const __m256i p1 = _mm256_shuffle_epi8(b, _mm256_broadcastsi128_si256(pick[1]));
    const __m256i p2 = _mm256_shuffle_epi8(b, _mm256_broadcastsi128_si256(pick[2]));
    const __m256i lo = _mm256_max_epi16(p0, _mm256_max_epi16(p1, p2)), hi = _mm256_min_epi16(p0, _mm256_min_epi16(p1, p2));
    const __m256i first = _mm256_srai_epi32(_mm256_unpacklo_epi16(lo, lo), 16);
    const __m256i end = _mm256_srai_epi32(_mm256_unpackhi_epi16(hi, hi), 16);
    const __m256i live = _mm256_cmpgt_epi32(end, first);
    const __m256i word = _mm256_and_si256(
        live, _mm256_or_si256(_mm256_or_si256(_mm256_slli_epi32(first, span::kSpanFirstShift), _mm256_slli_epi32(end, span::kSpanEndShift)),
                              _mm256_setr_epi32(0, 1, 2, 3, 0, 1, 2, 3)));
    const __m256i pos = _mm256_broadcastsi128_si256(positive), neg = _mm256_broadcastsi128_si256(negative);
    const __m256i bits = _mm256_set1_epi32(span::kWordBits);
    __m256i v = _mm256_blendv_epi8(_mm256_blendv_epi8(_mm256_set1_epi32(1 << 30), _mm256_or_si256(word, _mm256_set1_epi32(INT32_MIN)), neg),
                                   _mm256_andnot_si256(word, bits), pos),
            t;
    t = _mm256_shuffle_epi32(v, _MM_SHUFFLE(2, 3, 0, 1));
    v = _mm256_blend_epi16(_mm256_min_epu32(v, t), _mm256_max_epu32(v, t), 0xCC);
    t = _mm256_shuffle_epi32(v, _MM_SHUFFLE(1, 0, 3, 2));
    v = _mm256_blend_epi16(_mm256_min_epu32(v, t), _mm256_max_epu32(v, t), 0xF0);
    t = _mm256_shuffle_epi32(v, _MM_SHUFFLE(3, 1, 2, 0));
    v = _mm256_blend_epi16(_mm256_min_epu32(v, t), _mm256_max_epu32(v, t), 0x30);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(memo), _mm256_and_si256(_mm256_xor_si256(v, _mm256_and_si256(pos, bits)), bits));
    __m256i a = _mm256_blendv_epi8(_mm256_set1_epi32(width), first, live), z = _mm256_and_si256(end, live);
    a = _mm256_min_epi32(a, _mm256_shuffle_epi32(a, _MM_SHUFFLE(1, 0, 3, 2)));
    z = _mm256_max_epi32(z, _mm256_shuffle_epi32(z, _MM_SHUFFLE(1, 0, 3, 2)));
    a = _mm256_min_epi32(a, _mm256_shuffle_epi32(a, _MM_SHUFFLE(2, 3, 0, 1)));
    z = _mm256_max_epi32(z, _mm256_shuffle_epi32(z, _MM_SHUFFLE(2, 3, 0, 1)));
    return {_mm256_cvtsi256_si32(a), _mm256_cvtsi256_si32(z), _mm256_extract_epi32(a, 4), _mm256_extract_epi32(z, 4)};
  }

  // Whole lanes: zd and sd have slack past the span (see fill_rows).
  [[gnu::target("avx2")]]
  static void fill(double z0, double zx, double s0, double sx, double* zd, float* sd) {
    const __m256d vz0 = _mm256_set1_pd(z0), vzx = _mm256_set1_pd(zx);
    _mm256_storeu_pd(zd, _mm256_add_pd(vz0, _mm256_mul_pd(vzx, _mm256_set_pd(3, 2, 1, 0))));
    _mm256_storeu_pd(zd + 4, _mm256_add_pd(vz0, _mm256_mul_pd(vzx, _mm256_set_pd(7, 6, 5, 4))));
    _mm256_storeu_ps(sd, _mm256_add_ps(_mm256_set1_ps(float(s0)),
                                       _mm256_mul_ps(_mm256_set1_ps(float(sx)), _mm256_set_ps(7, 6, 5, 4, 3, 2, 1, 0))));
  }

  // n consecutive lists' counts, one up each; the `own` lists from the first are this thread's.
  [[gnu::target("avx2")]]
  static void count(uint32_t* counts, int n, int own) {
    for (; n > 0; n -= 8, own -= 8, counts += 8) {
      const __m256i live = _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
      __m256i* c = reinterpret_cast<__m256i*>(counts);
      // Adding 0 to lists past n rewrites their counts: only where they are this thread's, else masked.
      if (own >= 8) _mm256_storeu_si256(c, _mm256_sub_epi32(_mm256_loadu_si256(c), live));
      else _mm256_maskstore_epi32(reinterpret_cast<int*>(c), live, _mm256_sub_epi32(_mm256_maskload_epi32(reinterpret_cast<int*>(c), live), live));
    }
  }

  // n consecutive lists' indices from `first`, whole lanes (d has slack).
  [[gnu::target("avx2")]]
  static void lists(uint32_t* d, uint32_t first, int n) {
    for (int i = 0; i < n; i += 8)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + i),
                          _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(first) + i), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7)));
  }

  // Four pixels: depths of the buffered (a) and the front (f) fragments, scalars likewise; n of them (1 to
  // 4) go to the lists list[0, n).
  [[gnu::target("avx2")]]
  static void four(__m256d za, __m256d zf, __m128 sa, __m128 sf, __m256d lo, __m256d hi, __m128 smin, __m128 smax, int n,
                   const uint32_t* list, Segment** cursor) {
    const __m256d ge = _mm256_cmp_pd(za, zf, _CMP_GE_OQ);
    const __m128 a_back = _mm256_castps256_ps128(
        _mm256_permutevar8x32_ps(_mm256_castpd_ps(ge), _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
    const __m256d b = _mm256_min_pd(_mm256_max_pd(_mm256_max_pd(za, zf), lo), hi);
    const __m256d f = _mm256_min_pd(_mm256_max_pd(_mm256_min_pd(za, zf), lo), hi);
    const __m128 zero = _mm_setzero_ps();
    __m128 z_back = _mm_add_ps(_mm256_cvtpd_ps(b), zero);
    __m128 length = _mm_add_ps(_mm256_cvtpd_ps(_mm256_sub_pd(b, f)), zero);
    __m128 s_back = _mm_add_ps(_mm_min_ps(_mm_max_ps(_mm_blendv_ps(sf, sa, a_back), smin), smax), zero);
    __m128 s_front = _mm_add_ps(_mm_min_ps(_mm_max_ps(_mm_blendv_ps(sa, sf, a_back), smin), smax), zero);
    _MM_TRANSPOSE4_PS(z_back, length, s_front, s_back);
    const __m128 seg[4] = {z_back, length, s_front, s_back};
    span::store_segments(seg, n, list, cursor);
  }

  // n (1 to 8) packed pixels' segments from their back (za, sa) and front (zf, sf) fragments, clamped to
  // the cell's ranges, into the lists list[0, n). Every buffer holds 8 readable entries.
  [[gnu::target("avx2")]]
  static void combine(const double* za, const float* sa, const double* zf, const float* sf, const uint32_t* list, int n,
                      double zlo, double zhi, float slo, float shi, Segment** cursor) {
    const __m256 a = _mm256_loadu_ps(sa), f = _mm256_loadu_ps(sf);
    const __m256d lo = _mm256_set1_pd(zlo), hi = _mm256_set1_pd(zhi);
    const __m128 smin = _mm_set1_ps(slo), smax = _mm_set1_ps(shi);
    four(_mm256_loadu_pd(za), _mm256_loadu_pd(zf), _mm256_castps256_ps128(a), _mm256_castps256_ps128(f), lo, hi, smin, smax,
         std::min(n, 4), list, cursor);
    if (n > 4)
      four(_mm256_loadu_pd(za + 4), _mm256_loadu_pd(zf + 4), _mm256_extractf128_ps(a, 1), _mm256_extractf128_ps(f, 1), lo, hi,
           smin, smax, n - 4, list + 4, cursor);
  }
};

}  // namespace
}  // namespace strata
