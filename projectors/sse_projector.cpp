// The paper's §4.2 rasteriser with SSE: four pixels per step (span_projector.hpp). Depths are stepped in
// double precision (two lanes of two), scalars in single, so that each segment is the reference's to
// float precision. The lane functions are compiled for SSE4.1 (gnu::target).
#include <immintrin.h>

#include "core/error.hpp"
#include "projectors/span_projector.hpp"

namespace strata {
namespace {

struct SseLanes {
  static constexpr int width = 4;

  // Runs f (always inlined: see SpanKernel) compiled for this instruction set.
  template <class F>
  [[gnu::target("sse4.1")]] static void run(const F& f) {
    f();
  }

  // Row r's edge bounds from the cell's edge lines (span::EdgeLines), clamped to [0, width], as 8 × int16.
  [[gnu::target("sse4.1")]] static __m128i bounds(const span::EdgeLines& l, int r, int width) {
    const __m128d row = _mm_set1_pd(r), zero = _mm_setzero_pd(), w = _mm_set1_pd(width);
    __m128i quarter[4];
    for (int h = 0; h < 4; ++h) {
      const __m128d x = _mm_add_pd(_mm_load_pd(l.a + 2 * h), _mm_mul_pd(_mm_load_pd(l.b + 2 * h), row));
      const __m128d c = _mm_round_pd(_mm_div_pd(x, _mm_load_pd(l.d + 2 * h)), _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
      quarter[h] = _mm_cvtpd_epi32(_mm_min_pd(_mm_max_pd(c, zero), w));
    }
    return _mm_packs_epi32(_mm_unpacklo_epi64(quarter[0], quarter[1]), _mm_unpacklo_epi64(quarter[2], quarter[3]));
  }

  static void face_planes(const std::array<glm::dvec3, 4>& p, const std::array<double, 4>& s, uint32_t slot_faces, double x,
                          double y, span::FacePlanes& out) {
    span::face_planes(p, s, slot_faces, x, y, out);
  }

  static constexpr bool row_pairs = false;  // span::row_words, a row at a time

  // Whole lanes: zd and sd have slack past the span (see fill_rows).
  [[gnu::target("sse4.1")]]
  static void fill(double z0, double zx, double s0, double sx, double* zd, float* sd) {
    _mm_storeu_pd(zd, _mm_add_pd(_mm_set1_pd(z0), _mm_mul_pd(_mm_set1_pd(zx), _mm_set_pd(1.0, 0.0))));
    _mm_storeu_pd(zd + 2, _mm_add_pd(_mm_set1_pd(z0), _mm_mul_pd(_mm_set1_pd(zx), _mm_set_pd(3.0, 2.0))));
    _mm_storeu_ps(sd, _mm_add_ps(_mm_set1_ps(float(s0)), _mm_mul_ps(_mm_set1_ps(float(sx)), _mm_set_ps(3, 2, 1, 0))));
  }

  // n consecutive lists' counts, one up each (the third argument: how many are this thread's).
  static void count(uint32_t* counts, int n, int) {
    for (int m = 0; m < n; ++m) ++counts[m];
  }

  // n consecutive lists' indices from `first`, whole lanes (d has slack).
  static void lists(uint32_t* d, uint32_t first, int n) {
    for (int i = 0; i < n; i += 4)
      _mm_storeu_si128(reinterpret_cast<__m128i*>(d + i),
                       _mm_add_epi32(_mm_set1_epi32(static_cast<int>(first) + i), _mm_setr_epi32(0, 1, 2, 3)));
  }

  // n (1 to 4) packed pixels' segments from their back (za, sa) and front (zf, sf) fragments, clamped to
  // the cell's ranges, into the lists list[0, n). Every buffer holds 4 readable entries.
  [[gnu::target("sse4.1")]]
  static void combine(const double* za, const float* sa, const double* zf, const float* sf, const uint32_t* list, int n,
                      double zlo, double zhi, float slo, float shi, Segment** cursor) {
    const __m128d za01 = _mm_loadu_pd(za), za23 = _mm_loadu_pd(za + 2);
    const __m128d zf01 = _mm_loadu_pd(zf), zf23 = _mm_loadu_pd(zf + 2);
    const __m128 sa4 = _mm_loadu_ps(sa), sf4 = _mm_loadu_ps(sf);
    // The buffered fragment is the exit where its depth is the larger one (ties go to it, as in the reference).
    const __m128 a_back = _mm_shuffle_ps(_mm_castpd_ps(_mm_cmpge_pd(za01, zf01)), _mm_castpd_ps(_mm_cmpge_pd(za23, zf23)),
                                         _MM_SHUFFLE(2, 0, 2, 0));
    const __m128d lo = _mm_set1_pd(zlo), hi = _mm_set1_pd(zhi);
    const __m128d b01 = _mm_min_pd(_mm_max_pd(_mm_max_pd(za01, zf01), lo), hi);
    const __m128d b23 = _mm_min_pd(_mm_max_pd(_mm_max_pd(za23, zf23), lo), hi);
    const __m128d f01 = _mm_min_pd(_mm_max_pd(_mm_min_pd(za01, zf01), lo), hi);
    const __m128d f23 = _mm_min_pd(_mm_max_pd(_mm_min_pd(za23, zf23), lo), hi);
    const __m128 zero = _mm_setzero_ps();
    __m128 z_back = _mm_add_ps(_mm_movelh_ps(_mm_cvtpd_ps(b01), _mm_cvtpd_ps(b23)), zero);
    __m128 length = _mm_add_ps(_mm_movelh_ps(_mm_cvtpd_ps(_mm_sub_pd(b01, f01)), _mm_cvtpd_ps(_mm_sub_pd(b23, f23))), zero);
    const __m128 smin = _mm_set1_ps(slo), smax = _mm_set1_ps(shi);
    __m128 s_back = _mm_add_ps(_mm_min_ps(_mm_max_ps(_mm_blendv_ps(sf4, sa4, a_back), smin), smax), zero);
    __m128 s_front = _mm_add_ps(_mm_min_ps(_mm_max_ps(_mm_blendv_ps(sa4, sf4, a_back), smin), smax), zero);
    _MM_TRANSPOSE4_PS(z_back, length, s_front, s_back);
    const __m128 seg[4] = {z_back, length, s_front, s_back};
    span::store_segments(seg, n, list, cursor);
  }
};

[[maybe_unused]] const bool registered = ProjectorRegistry::instance().add(
    {"sse",
     "the paper's SIMD rasteriser (SSE, 4 pixels per step): exact span ends, back faces into the buffer B, "
     "front faces against it, a cell's pixels packed across its rows",
     projector_params(), [](const ModuleEnv& env) {
       __builtin_cpu_init();
       if (!__builtin_cpu_supports("sse4.1"))
         throw Error("render.projector (sse): this CPU has no SSE4.1; use the scalar projector");
       return std::make_unique<span::SpanProjector<SseLanes>>(env.params);
     }});

}  // namespace
}  // namespace strata
