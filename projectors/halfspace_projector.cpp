// A half-space rasteriser (as GPUs rasterise triangles), for the small cells of large meshes: every pixel
// centre of a cell's box is tested against the cell's six edge functions at once, four pixels per AVX2
// step, in exact 64-bit integers. Each edge's test decides both faces that share it (the top-left rule
// gives a point on the edge to exactly one side), so a face covers a pixel where its three edge bits
// agree with its orientation, and a covered pixel takes its values from the one face of each orientation
// that covers it. Coverage is bit for bit the scalar reference's; values come from the faces' planes as
// in the span rasteriser. Per cell this costs a few integer products and no divisions, where the span
// rasteriser's exact span ends cost one per edge and row; per row it costs no span bookkeeping. The count
// pass leaves a memo of each covered pixel and its two faces, so the fill computes values at covered
// pixels only, a register of them at a time, and tests no edge again. Cells whose box is too large for 64-bit edge values
// go to the avx2 span rasteriser, which handles any size.
#include <immintrin.h>

#include "core/error.hpp"
#include "projectors/avx2_lanes.hpp"
#include "projectors/span_projector.hpp"

namespace strata {
namespace {

// Edge values stay below 2^62 over the box, and the lanes of its last step past the box, where
// (W + m)·H + W·(H + m) < 2^61 in snapped units, m = 2·lanes pixels.
bool fits_int64(int64_t wq, int64_t hq, int lanes) {
  const double w = static_cast<double>(wq), h = static_cast<double>(hq), m = 2.0 * lanes * kSubpixel;
  return w * (h + m) + h * (w + m) < 0x1p61;
}

// What the kernels need of a cell: its pixel box clipped to the bin, each face's orientation, and for
// counting the exact edge functions in local coordinates and the faces' edge flips, for filling (whose
// coverage comes from the count pass's memo) the faces' planes.
struct Box {
  PixelSpan xs, ys;
  // Edge e, canonical (lower global vertex id first) a → b: E(P) = dx·(P.y − a.y) − dy·(P.x − a.x), the
  // reference's orient2d, is e0 at the box's first pixel centre and steps by ex per pixel, ey per row.
  // Its + side holds P where E > 0, or E = 0 and the top-left rule gives the point to that side: E > thr
  // with thr = −1 then, 0 otherwise.
  std::array<int64_t, 6> e0, ex, ey, thr;
  // A face covers P where each of its edges' + bit equals "its orientation is + along the canonical edge":
  // minus[f][k] where it is −. A face seen edge-on (sign 0) covers nothing.
  std::array<int, 4> sign;
  bool minus[4][3];
  int pos_face[3], neg_face[3], npos = 0, nneg = 0;
  span::Plane zp[4], sp[4];
  double zlo = 0, zhi = 0, slo = 0, shi = 0;
};
enum class Setup { skip, span, box };

// A covered pixel in halfspace8's memo: x and y in the box (12 bits each: a box is clipped to its bin), its
// positive and negative face.
constexpr int kMemoMaxSide = 1 << 12, kMemoYShift = 12, kMemoPosShift = 24, kMemoNegShift = 26;
static_assert(kMemoMaxSide >= kMaxBin);

template <bool counting>
Setup box_setup(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, std::size_t c, const Clip& clip,
                int lanes, Box& b) {
  const glm::uvec4 t = mesh.tets[c];
  std::array<SnappedPoint, 4> q;
  PixelSpan xs, ys;
  if (!cell_box(mesh, screen, camera, c, q, xs, ys)) return Setup::skip;
  int64_t qx0 = q[0].x, qx1 = qx0, qy0 = q[0].y, qy1 = qy0;
  for (int k = 1; k < 4; ++k) {
    qx0 = std::min(qx0, q[k].x), qx1 = std::max(qx1, q[k].x), qy0 = std::min(qy0, q[k].y), qy1 = std::max(qy1, q[k].y);
  }
  b.xs = {std::max(xs.first, clip.x0), std::min(xs.last, clip.x1)};
  b.ys = {std::max(ys.first, clip.y0), std::min(ys.last, clip.y1)};
  if (b.xs.last < b.xs.first || b.ys.last < b.ys.first) return Setup::skip;
  if (!fits_int64(qx1 - qx0, qy1 - qy0, lanes)) return Setup::span;

  // Local coordinates with the first pixel centre at the origin: edge functions are unchanged by an
  // integer translation, and pixel (xs.first + i, ys.first + j) is the point (i, j)·kSubpixel.
  const int64_t ox = pixel_centre(b.xs.first), oy = pixel_centre(b.ys.first);
  for (auto& v : q) v = {v.x - ox, v.y - oy};
  std::array<int, 6> from, to;
  for (int e = 0; e < 6 && counting; ++e) {
    from[e] = kEdges[e][0], to[e] = kEdges[e][1];
    if (t[from[e]] > t[to[e]]) std::swap(from[e], to[e]);
    const SnappedPoint a = q[from[e]], d = q[to[e]];
    const int64_t dx = d.x - a.x, dy = d.y - a.y;
    b.e0[e] = dy * a.x - dx * a.y;
    b.ex[e] = -dy * kSubpixel;
    b.ey[e] = dx * kSubpixel;
    b.thr[e] = (dy < 0 || (dy == 0 && dx > 0)) ? -1 : 0;
  }
  std::array<glm::dvec3, 4> p{};
  std::array<double, 4> s{};
  if constexpr (!counting) cell_values(mesh, screen, c, p, s);
  for (int fi = 0; fi < 4; ++fi) {
    const auto& f = kFaces[fi];
    const SnappedPoint a = q[f[0]], d1 = q[f[1]], d2 = q[f[2]];
    const int64_t area = (d1.x - a.x) * (d2.y - a.y) - (d1.y - a.y) * (d2.x - a.x);
    const int sign = (area > 0) - (area < 0);
    b.sign[fi] = sign;
    if constexpr (counting)
      for (int k = 0; k < 3; ++k) b.minus[fi][k] = (from[kFaceEdges[fi][k]] == f[k] ? sign : -sign) < 0;
    if (sign > 0) b.pos_face[b.npos++] = fi;
    if (sign < 0) b.neg_face[b.nneg++] = fi;
    if constexpr (!counting) {
      if (sign != 0) std::tie(b.zp[fi], b.sp[fi]) = span::planes(p[f[0]], p[f[1]], p[f[2]], s[f[0]], s[f[1]], s[f[2]]);
      else b.zp[fi] = b.sp[fi] = span::Plane{};
    }
  }
  if (b.npos == 0 || b.nneg == 0) return Setup::skip;
  if constexpr (!counting) {
    b.zlo = std::min({p[0].z, p[1].z, p[2].z, p[3].z}), b.zhi = std::max({p[0].z, p[1].z, p[2].z, p[3].z});
    b.slo = std::min({s[0], s[1], s[2], s[3]}), b.shi = std::max({s[0], s[1], s[2], s[3]});
  }
  return Setup::box;
}

// Where the fill passes write: the lists of a box's covered pixels, from their memo words. A box within one
// tile finds a row's lists from one base (they are consecutive along the row).
class MemoLists {
 public:
  MemoLists(const Box& b, const ListMap& lists)
      : lists_(lists), x0_(b.xs.first), y0_(b.ys.first), one_tile_(lists.tile_end(b.xs.first) > b.xs.last),
        row_base_(lists.row_base.data() + static_cast<std::size_t>(b.ys.first) * lists.tiles_x + lists.tile_col[b.xs.first]) {}

  // Segments seg[0, count) to the lists of the pixels memo[0, count), each list's next line fetched.
  void store(const FillEmit& emit, const uint32_t* memo, unsigned count, const __m128* seg) const {
    for (unsigned l = 0; l < count; ++l) {
      const int x = static_cast<int>(memo[l] & (kMemoMaxSide - 1)), y = static_cast<int>(memo[l] >> kMemoYShift & (kMemoMaxSide - 1));
      Segment* slot = emit.slot(one_tile_ ? static_cast<std::size_t>(row_base_[y * lists_.tiles_x] + x0_ + x)
                                          : lists_.list(x0_ + x, y0_ + y));
      _mm_storeu_ps(reinterpret_cast<float*>(slot), seg[l]);
      __builtin_prefetch(slot + 4, 1);
    }
  }

 private:
  const ListMap& lists_;
  int x0_, y0_;
  bool one_tile_;
  const int64_t* row_base_;
};

// The memo (see box_count8) in four-pixel steps: SSE has no compress, so a covered lane's word moves to the
// front by a byte shuffle chosen by the step's 4-bit mask.
constexpr auto kCompress4 = [] {
  std::array<std::array<uint8_t, 16>, 16> t{};
  for (int m = 0; m < 16; ++m) {
    int at = 0;
    for (int l = 0; l < 4; ++l)
      if (m >> l & 1)
        for (int k = 0; k < 4; ++k) t[m][at++] = static_cast<uint8_t>(4 * l + k);
    while (at < 16) t[m][at++] = 0x80;
  }
  return t;
}();

// halfspace's count pass: each pixel centre of the box against the six edges, four pixels per AVX2 step,
// counts added and the covered pixels left in the bin's memo for the fill. Faces keep their fixed slots,
// so the edge bits they read are known at compile time and stay in registers. Plain arrays and no lambdas
// below: a lambda would not inherit this function's target.
[[gnu::target("avx2")]]
void box_count4(const Box& b, const ListMap& lists, const Clip& clip, const CountEmit& emit) {
  const PixelSpan xs = b.xs, ys = b.ys;
  const __m256i all = _mm256_set1_epi64x(-1), none = _mm256_setzero_si256();
  __m256i flip[4][3], is_pos[4], is_neg[4], pos_bits[4], neg_bits[4];
  for (int fi = 0; fi < 4; ++fi) {
    for (int k = 0; k < 3; ++k) flip[fi][k] = b.minus[fi][k] ? all : none;
    is_pos[fi] = b.sign[fi] > 0 ? all : none;
    is_neg[fi] = b.sign[fi] < 0 ? all : none;
    pos_bits[fi] = _mm256_set1_epi64x(int64_t{fi} << kMemoPosShift);
    neg_bits[fi] = _mm256_set1_epi64x(int64_t{fi} << kMemoNegShift);
  }
  const __m256i lane = _mm256_setr_epi64x(0, 1, 2, 3);
  __m256i offset[6], step[6], threshold[6];
  for (int e = 0; e < 6; ++e) {
    offset[e] = _mm256_setr_epi64x(0, b.ex[e], 2 * b.ex[e], 3 * b.ex[e]);
    step[e] = _mm256_set1_epi64x(4 * b.ex[e]);
    threshold[e] = _mm256_set1_epi64x(b.thr[e]);
  }
  const int width = xs.last - xs.first + 1, height = ys.last - ys.first + 1;
  uint32_t* memo = emit.memo->reserve(1 + static_cast<std::size_t>(height) * ((width + 3) / 4 * 4)) + 1;
  uint32_t covered = 0;
  std::array<int64_t, 6> row_e = b.e0;
  for (int j = ys.first; j <= ys.last; ++j) {
    __m256i v[6];
    for (int e = 0; e < 6; ++e) v[e] = _mm256_add_epi64(_mm256_set1_epi64x(row_e[e]), offset[e]);
    for (int i = 0; i < width; i += 4) {
      __m256i bits[6];
      for (int e = 0; e < 6; ++e) {
        bits[e] = _mm256_cmpgt_epi64(v[e], threshold[e]);
        v[e] = _mm256_add_epi64(v[e], step[e]);
      }
      __m256i mask[4], pos = none, neg = none;
      for (int fi = 0; fi < 4; ++fi) {
        mask[fi] = _mm256_and_si256(_mm256_and_si256(_mm256_xor_si256(bits[kFaceEdges[fi][0]], flip[fi][0]),
                                                     _mm256_xor_si256(bits[kFaceEdges[fi][1]], flip[fi][1])),
                                    _mm256_xor_si256(bits[kFaceEdges[fi][2]], flip[fi][2]));
        pos = _mm256_or_si256(pos, _mm256_and_si256(mask[fi], is_pos[fi]));
        neg = _mm256_or_si256(neg, _mm256_and_si256(mask[fi], is_neg[fi]));
      }
      __m256i cover = _mm256_and_si256(pos, neg);
      if (width - i < 4) cover = _mm256_and_si256(cover, _mm256_cmpgt_epi64(_mm256_set1_epi64x(width - i), lane));
      unsigned m = static_cast<unsigned>(_mm256_movemask_pd(_mm256_castsi256_pd(cover)));
      if (m == 0) continue;
      const int x0 = xs.first + i;
      // Each pixel's face of each orientation: the last in face order whose three edge bits hold.
      __m256i fp = pos_bits[b.pos_face[0]], fn = neg_bits[b.neg_face[0]];
      for (int k = 1; k < b.npos; ++k) fp = _mm256_blendv_epi8(fp, pos_bits[b.pos_face[k]], mask[b.pos_face[k]]);
      for (int k = 1; k < b.nneg; ++k) fn = _mm256_blendv_epi8(fn, neg_bits[b.neg_face[k]], mask[b.neg_face[k]]);
      const __m256i at = _mm256_add_epi64(_mm256_set1_epi64x(i | (j - ys.first) << kMemoYShift), lane);
      const __m256i word = _mm256_or_si256(at, _mm256_or_si256(fp, fn));
      const __m128i packed = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(word, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
      const __m128i order = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kCompress4[m].data()));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(memo + covered), _mm_shuffle_epi8(packed, order));
      covered += static_cast<uint32_t>(__builtin_popcount(m));
      if (x0 + 3 <= clip.x1 && lists.tile_end(x0) >= x0 + 4) {
        // Four consecutive lists of this thread's bin: add the lane masks (−1 where covered) at once.
        uint32_t* count = emit.count + lists.list(x0, j);
        const __m128i c32 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(cover, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(count),
                         _mm_sub_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(count)), c32));
      } else {
        for (; m; m &= m - 1) emit.add(lists.list(x0 + __builtin_ctz(m), j));
      }
    }
    for (int e = 0; e < 6; ++e) row_e[e] += b.ey[e];
  }
  memo[-1] = covered;
  emit.memo->commit(1 + covered);
}

// halfspace's fill pass from the memo, four covered pixels at a time (as box_fill8).
[[gnu::target("avx2")]]
void box_fill4(const Box& b, const ListMap& lists, const FillEmit& emit, const uint32_t* memo, uint32_t n) {
  const PixelSpan xs = b.xs, ys = b.ys;
  alignas(32) double z_at[4], z_dx[4], z_dy[4], s_at[4], s_dx[4], s_dy[4];
  for (int fi = 0; fi < 4; ++fi) {
    z_at[fi] = b.zp[fi].at(xs.first + 0.5, ys.first + 0.5), z_dx[fi] = b.zp[fi].vx, z_dy[fi] = b.zp[fi].vy;
    s_at[fi] = b.sp[fi].at(xs.first + 0.5, ys.first + 0.5), s_dx[fi] = b.sp[fi].vx, s_dy[fi] = b.sp[fi].vy;
  }
  const __m256i zt[3] = {_mm256_castpd_si256(_mm256_load_pd(z_at)), _mm256_castpd_si256(_mm256_load_pd(z_dx)),
                         _mm256_castpd_si256(_mm256_load_pd(z_dy))};
  const __m256i st[3] = {_mm256_castpd_si256(_mm256_load_pd(s_at)), _mm256_castpd_si256(_mm256_load_pd(s_dx)),
                         _mm256_castpd_si256(_mm256_load_pd(s_dy))};
  const __m256d lo = _mm256_set1_pd(b.zlo), hi = _mm256_set1_pd(b.zhi), smin = _mm256_set1_pd(b.slo), smax = _mm256_set1_pd(b.shi);
  const __m128i coordinate = _mm_set1_epi32(kMemoMaxSide - 1), face = _mm_set1_epi32(3);
  const MemoLists out(b, lists);
  for (uint32_t k = 0; k < n; k += 4) {
    const unsigned count = std::min<uint32_t>(4, n - k);
    const __m128i live = _mm_cmpgt_epi32(_mm_set1_epi32(static_cast<int>(count)), _mm_setr_epi32(0, 1, 2, 3));
    const __m128i r = _mm_maskload_epi32(reinterpret_cast<const int*>(memo + k), live);
    const __m256d x = _mm256_cvtepi32_pd(_mm_and_si128(r, coordinate));
    const __m256d y = _mm256_cvtepi32_pd(_mm_and_si128(_mm_srli_epi32(r, kMemoYShift), coordinate));
    // A face index f picks the double at 32-bit lanes 2f and 2f + 1 of a table.
    __m256i pick[2];
    for (int side = 0; side < 2; ++side) {
      const __m128i f = _mm_and_si128(_mm_srli_epi32(r, side == 0 ? kMemoPosShift : kMemoNegShift), face);
      const __m256i twice = _mm256_slli_epi64(_mm256_cvtepu32_epi64(f), 1);
      pick[side] = _mm256_or_si256(twice, _mm256_slli_epi64(_mm256_add_epi64(twice, _mm256_set1_epi64x(1)), 32));
    }
    __m256d v[4];
    for (int q = 0; q < 4; ++q) {
      const __m256i* t = q % 2 == 0 ? zt : st;
      const __m256i idx = pick[q / 2];
      const __m256d c0 = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(t[0], idx));
      const __m256d cx = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(t[1], idx));
      const __m256d cy = _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(t[2], idx));
      v[q] = _mm256_add_pd(_mm256_add_pd(c0, _mm256_mul_pd(cx, x)), _mm256_mul_pd(cy, y));
    }
    const __m256d za = v[0], sa = v[1], zf = v[2], sf = v[3];
    // The positive face's fragment is the exit where its depth is the larger (ties go to it).
    const __m256d a_back = _mm256_cmp_pd(za, zf, _CMP_GE_OQ);
    const __m256d back = _mm256_min_pd(_mm256_max_pd(_mm256_max_pd(za, zf), lo), hi);
    const __m256d front = _mm256_min_pd(_mm256_max_pd(_mm256_min_pd(za, zf), lo), hi);
    const __m256d s_back = _mm256_min_pd(_mm256_max_pd(_mm256_blendv_pd(sf, sa, a_back), smin), smax);
    const __m256d s_front = _mm256_min_pd(_mm256_max_pd(_mm256_blendv_pd(sa, sf, a_back), smin), smax);
    const __m128 zero = _mm_setzero_ps();
    __m128 r0 = _mm_add_ps(_mm256_cvtpd_ps(back), zero), r1 = _mm_add_ps(_mm256_cvtpd_ps(_mm256_sub_pd(back, front)), zero);
    __m128 r2 = _mm_add_ps(_mm256_cvtpd_ps(s_front), zero), r3 = _mm_add_ps(_mm256_cvtpd_ps(s_back), zero);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    const __m128 seg[4] = {r0, r1, r2, r3};
    out.store(emit, memo + k, count, seg);
  }
}

// halfspace8: the same with AVX-512, eight pixels per step.
#define STRATA_AVX512 "avx512f,avx512vl,avx512dq"
// GCC 12's AVX-512 min/max intrinsics pass an undefined vector as their unused masked source, which its
// -Wmaybe-uninitialized reports wherever they are inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Eight segments {back, length, s_front, s_back} from the depths and scalars of the positive face (za, sa)
// and the negative one (zf, sf) at eight pixels, clamped to the cell's ranges.
[[gnu::target(STRATA_AVX512), gnu::always_inline]] inline void segments8(const Box& b, __m512d za, __m512d sa, __m512d zf,
                                                                       __m512d sf, __m512* segs) {
  // The positive face's fragment is the exit where its depth is the larger (ties go to it).
  const __mmask8 a_back = _mm512_cmp_pd_mask(za, zf, _CMP_GE_OQ);
  const __m512d lo = _mm512_set1_pd(b.zlo), hi = _mm512_set1_pd(b.zhi);
  const __m512d smin = _mm512_set1_pd(b.slo), smax = _mm512_set1_pd(b.shi);
  const __m512d back = _mm512_min_pd(_mm512_max_pd(_mm512_max_pd(za, zf), lo), hi);
  const __m512d front = _mm512_min_pd(_mm512_max_pd(_mm512_min_pd(za, zf), lo), hi);
  const __m512d s_back = _mm512_min_pd(_mm512_max_pd(_mm512_mask_blend_pd(a_back, sf, sa), smin), smax);
  const __m512d s_front = _mm512_min_pd(_mm512_max_pd(_mm512_mask_blend_pd(a_back, sa, sf), smin), smax);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 q0 = _mm256_add_ps(_mm512_cvtpd_ps(back), zero), q1 = _mm256_add_ps(_mm512_cvtpd_ps(_mm512_sub_pd(back, front)), zero);
  const __m256 q2 = _mm256_add_ps(_mm512_cvtpd_ps(s_front), zero), q3 = _mm256_add_ps(_mm512_cvtpd_ps(s_back), zero);
  // Transposed by two permutes of the four value vectors.
  const __m512 ab = _mm512_insertf32x8(_mm512_castps256_ps512(q0), q1, 1);
  const __m512 cd = _mm512_insertf32x8(_mm512_castps256_ps512(q2), q3, 1);
  segs[0] = _mm512_permutex2var_ps(ab, _mm512_setr_epi32(0, 8, 16, 24, 1, 9, 17, 25, 2, 10, 18, 26, 3, 11, 19, 27), cd);
  segs[1] = _mm512_permutex2var_ps(ab, _mm512_setr_epi32(4, 12, 20, 28, 5, 13, 21, 29, 6, 14, 22, 30, 7, 15, 23, 31), cd);
}

// The count pass with AVX-512, eight pixels per step: edge tests land in mask registers, so a face's
// coverage is three byte operations, and a row of a small cell (most rows of a large mesh) is one step.
// It also leaves the fill pass a memo of the cell: the number of covered pixels, then a word for each
// (where it is in the box, and its face of each orientation), so the fill computes values at covered
// pixels only, eight at a time, and tests no edge again.
[[gnu::target(STRATA_AVX512)]]
void box_count8(const Box& b, const ListMap& lists, const CountEmit& emit) {
  const PixelSpan xs = b.xs, ys = b.ys;
  unsigned flip[4][3], is_pos[4], is_neg[4];
  for (int fi = 0; fi < 4; ++fi) {
    for (int k = 0; k < 3; ++k) flip[fi][k] = b.minus[fi][k] ? 0xffu : 0u;
    is_pos[fi] = b.sign[fi] > 0 ? 0xffu : 0u;
    is_neg[fi] = b.sign[fi] < 0 ? 0xffu : 0u;
  }
  const __m512i lane = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i lane32 = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m512i offset[6], step[6], threshold[6];
  for (int e = 0; e < 6; ++e) {
    offset[e] = _mm512_mullo_epi64(_mm512_set1_epi64(b.ex[e]), lane);
    step[e] = _mm512_set1_epi64(8 * b.ex[e]);
    threshold[e] = _mm512_set1_epi64(b.thr[e]);
  }
  const int width = xs.last - xs.first + 1, height = ys.last - ys.first + 1;
  uint32_t* memo = emit.memo->reserve(1 + static_cast<std::size_t>(height) * ((width + 7) / 8 * 8)) + 1;
  uint32_t covered = 0;
  std::array<int64_t, 6> row_e = b.e0;
  for (int j = ys.first; j <= ys.last; ++j) {
    __m512i v[6];
    for (int e = 0; e < 6; ++e) v[e] = _mm512_add_epi64(_mm512_set1_epi64(row_e[e]), offset[e]);
    for (int i = 0; i < width; i += 8) {
      unsigned bits[6];
      for (int e = 0; e < 6; ++e) {
        bits[e] = _mm512_cmpgt_epi64_mask(v[e], threshold[e]);
        v[e] = _mm512_add_epi64(v[e], step[e]);
      }
      unsigned mask[4], pos = 0, neg = 0;
      for (int fi = 0; fi < 4; ++fi) {
        mask[fi] = (bits[kFaceEdges[fi][0]] ^ flip[fi][0]) & (bits[kFaceEdges[fi][1]] ^ flip[fi][1]) &
                   (bits[kFaceEdges[fi][2]] ^ flip[fi][2]);
        pos |= mask[fi] & is_pos[fi];
        neg |= mask[fi] & is_neg[fi];
      }
      unsigned m = pos & neg & (width - i < 8 ? (1u << (width - i)) - 1 : 0xffu);
      if (m == 0) continue;
      const int x0 = xs.first + i;
      // Each pixel's face of each orientation: the last in face order whose three edge bits hold.
      __m256i fp = _mm256_set1_epi32(b.pos_face[0]), fn = _mm256_set1_epi32(b.neg_face[0]);
      for (int k = 1; k < b.npos; ++k)
        fp = _mm256_mask_mov_epi32(fp, static_cast<__mmask8>(mask[b.pos_face[k]]), _mm256_set1_epi32(b.pos_face[k]));
      for (int k = 1; k < b.nneg; ++k)
        fn = _mm256_mask_mov_epi32(fn, static_cast<__mmask8>(mask[b.neg_face[k]]), _mm256_set1_epi32(b.neg_face[k]));
      const __m256i at = _mm256_add_epi32(_mm256_set1_epi32(i | (j - ys.first) << kMemoYShift), lane32);
      const __m256i word = _mm256_or_si256(at, _mm256_or_si256(_mm256_slli_epi32(fp, kMemoPosShift), _mm256_slli_epi32(fn, kMemoNegShift)));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(memo + covered), _mm256_maskz_compress_epi32(static_cast<__mmask8>(m), word));
      covered += static_cast<uint32_t>(__builtin_popcount(m));
      if (lists.tile_end(x0) >= x0 + 8) {
        // Eight consecutive lists: a masked add touches only the covered ones (all in this bin).
        uint32_t* count = emit.count + lists.list(x0, j);
        const __m256i n = _mm256_maskz_loadu_epi32(static_cast<__mmask8>(m), count);
        _mm256_mask_storeu_epi32(count, static_cast<__mmask8>(m), _mm256_add_epi32(n, _mm256_set1_epi32(1)));
      } else {
        for (; m; m &= m - 1) emit.add(lists.list(x0 + __builtin_ctz(m), j));
      }
    }
    for (int e = 0; e < 6; ++e) row_e[e] += b.ey[e];
  }
  memo[-1] = covered;
  emit.memo->commit(1 + covered);
}

// The fill pass from the count pass's memo: the covered pixels eight at a time, each face's values from its
// planes at the pixel, the segments stored in the pixels' lists.
[[gnu::target(STRATA_AVX512)]]
void box_fill8(const Box& b, const ListMap& lists, const FillEmit& emit, const uint32_t* memo, uint32_t n) {
  const PixelSpan xs = b.xs, ys = b.ys;
  // Per face (lanes 0–3): value at the box's first pixel centre and per pixel across and down.
  alignas(64) double z_at[8] = {}, z_dx[8] = {}, z_dy[8] = {}, s_at[8] = {}, s_dx[8] = {}, s_dy[8] = {};
  for (int fi = 0; fi < 4; ++fi) {
    z_at[fi] = b.zp[fi].at(xs.first + 0.5, ys.first + 0.5), z_dx[fi] = b.zp[fi].vx, z_dy[fi] = b.zp[fi].vy;
    s_at[fi] = b.sp[fi].at(xs.first + 0.5, ys.first + 0.5), s_dx[fi] = b.sp[fi].vx, s_dy[fi] = b.sp[fi].vy;
  }
  const __m512d zt[3] = {_mm512_load_pd(z_at), _mm512_load_pd(z_dx), _mm512_load_pd(z_dy)};
  const __m512d st[3] = {_mm512_load_pd(s_at), _mm512_load_pd(s_dx), _mm512_load_pd(s_dy)};
  const __m256i coordinate = _mm256_set1_epi32(kMemoMaxSide - 1), face = _mm256_set1_epi32(3);
  // A box within one tile column (most are): each row's lists are consecutive from one base.
  const MemoLists out(b, lists);
  for (uint32_t k = 0; k < n; k += 8) {
    const unsigned count = std::min<uint32_t>(8, n - k);
    const __m256i r = _mm256_maskz_loadu_epi32(static_cast<__mmask8>((1u << count) - 1), memo + k);
    const __m512d x = _mm512_cvtepi32_pd(_mm256_and_si256(r, coordinate));
    const __m512d y = _mm512_cvtepi32_pd(_mm256_and_si256(_mm256_srli_epi32(r, kMemoYShift), coordinate));
    const __m512i fp = _mm512_cvtepu32_epi64(_mm256_and_si256(_mm256_srli_epi32(r, kMemoPosShift), face));
    const __m512i fn = _mm512_cvtepu32_epi64(_mm256_and_si256(_mm256_srli_epi32(r, kMemoNegShift), face));
    __m512d v[4];
    const __m512i* which[4] = {&fp, &fp, &fn, &fn};
    const __m512d* table[4] = {zt, st, zt, st};
    for (int q = 0; q < 4; ++q) {
      const __m512d* t = table[q];
      v[q] = _mm512_add_pd(_mm512_add_pd(_mm512_permutexvar_pd(*which[q], t[0]), _mm512_mul_pd(_mm512_permutexvar_pd(*which[q], t[1]), x)),
                           _mm512_mul_pd(_mm512_permutexvar_pd(*which[q], t[2]), y));
    }
    alignas(64) __m512 segs[2];
    segments8(b, v[0], v[1], v[2], v[3], segs);
    out.store(emit, memo + k, count, reinterpret_cast<const __m128*>(segs));
  }
}
#pragma GCC diagnostic pop
#undef STRATA_AVX512

// Both kernels around their rows: a cell's setup, and the span rasteriser where its box is too large.
template <int Lanes>
struct BoxKernel {
  static constexpr int lanes = Lanes;
  template <class Emit>
  static void project(const Mesh& mesh, const ScreenVertices& screen, const Camera& camera, const ListMap& lists,
                      FillBuffer& buffer, std::size_t c, const Clip& clip, const Emit& emit) {
    Box b;
    const Setup setup = box_setup<Emit::counting>(mesh, screen, camera, c, clip, Lanes, b);
    if (setup == Setup::span) span::SpanKernel<Avx2Lanes>::project(mesh, screen, camera, lists, buffer, c, clip, emit);
    if (setup != Setup::box) return;
    if constexpr (Emit::counting) {
      if constexpr (Lanes == 4) box_count4(b, lists, clip, emit);
      else box_count8(b, lists, emit);
    } else {
      const uint32_t* memo = emit.memo->data() + emit.memo_read;
      if constexpr (Lanes == 4) box_fill4(b, lists, emit, memo + 1, *memo);
      else box_fill8(b, lists, emit, memo + 1, *memo);
      emit.memo_read += 1 + *memo;
    }
  }
};

[[maybe_unused]] const bool registered = ProjectorRegistry::instance().add(
    {"halfspace",
     "half-space rasteriser (AVX2, 4 pixels per step): each pixel of a cell's box against its six exact edge "
     "functions; large cells go to the avx2 span rasteriser",
     projector_params(), [](const ModuleEnv& env) {
       __builtin_cpu_init();
       if (!__builtin_cpu_supports("avx2"))
         throw Error("render.projector (halfspace): this CPU has no AVX2; use the sse or scalar projector");
       return std::make_unique<CellProjector<BoxKernel<4>>>(env.params);
     }});

[[maybe_unused]] const bool registered8 = ProjectorRegistry::instance().add(
    {"halfspace8",
     "the halfspace rasteriser with AVX-512, 8 pixels per step (same coverage and values as halfspace)",
     projector_params(), [](const ModuleEnv& env) {
       __builtin_cpu_init();
       if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("avx512vl") || !__builtin_cpu_supports("avx512dq"))
         throw Error("render.projector (halfspace8): this CPU has no AVX-512 (F, VL, DQ); use halfspace");
       return std::make_unique<CellProjector<BoxKernel<8>>>(env.params);
     }});

}  // namespace
}  // namespace strata
