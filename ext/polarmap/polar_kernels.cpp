// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap kernels; the format is described in polar_kernels.h. */
#include "polar_kernels.h"

#include <algorithm>
#include <atomic>
#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define POLARMAP_HAVE_AVX2_PATH 1
#include <immintrin.h>
#else
#define POLARMAP_HAVE_AVX2_PATH 0
#endif
/* NEON intrinsics: AArch64 (always) and ARMv7 built with -mfpu=neon (cross/armhf.ini). */
#if defined(__ARM_NEON) && (defined(__GNUC__) || defined(__clang__))
#define POLARMAP_HAVE_NEON_PATH 1
#include <arm_neon.h>
#else
#define POLARMAP_HAVE_NEON_PATH 0
#endif

namespace polarmap {

namespace {

/* Samples per block: the gathered words of one block stay in L1 (64 x 2 x 4 bytes). */
constexpr int kBlock = 64;

std::atomic<int> g_choice{int(KernelChoice::Auto)};

template <class Word>
inline Word load(const uint8_t *p) {
  Word w;
  std::memcpy(&w, p, sizeof w); /* one unaligned load */
  return w;
}

/* Where the two luma samples of a footprint row sit inside the loaded word. */
template <LumaLayout L>
struct Luma;
template <>
struct Luma<LumaLayout::Gray8> {
  using Word = uint16_t;
  using Out = uint8_t;
  static uint32_t first(uint32_t w) { return w & 0xffu; }
  static uint32_t second(uint32_t w) { return w >> 8; }
  static Out nearest(const uint8_t *p) { return p[0]; }
};
template <>
struct Luma<LumaLayout::Gray16> {
  using Word = uint32_t;
  using Out = uint16_t;
  static uint32_t first(uint32_t w) { return w & 0xffffu; }
  static uint32_t second(uint32_t w) { return w >> 16; }
  static Out nearest(const uint8_t *p) { return load<uint16_t>(p); }
};
template <>
struct Luma<LumaLayout::Yuy2> { /* Y0 U Y1 V */
  using Word = uint32_t;
  using Out = uint8_t;
  static uint32_t first(uint32_t w) { return w & 0xffu; }
  static uint32_t second(uint32_t w) { return (w >> 16) & 0xffu; }
  static Out nearest(const uint8_t *p) { return p[0]; }
};
template <>
struct Luma<LumaLayout::Uyvy> { /* U Y0 V Y1 */
  using Word = uint32_t;
  using Out = uint8_t;
  static uint32_t first(uint32_t w) { return (w >> 8) & 0xffu; }
  static uint32_t second(uint32_t w) { return w >> 24; }
  static Out nearest(const uint8_t *p) { return p[1]; }
};

/* The arithmetic stage: no loads through pointers computed per sample, so it vectorises.
 * Unsigned wrap-around is intended: a*256 + (b - a)*w == a*(256 - w) + b*w (mod 2^32), and
 * the true value is in [0, 2^32). `top[k]`, `bottom[k]` are the loaded words of the two
 * footprint rows (for GRAY8 both rows are packed in one word: top | bottom << 16). */
#define POLARMAP_INLINE inline __attribute__((always_inline))
template <LumaLayout L>
POLARMAP_INLINE void blend(const uint32_t *__restrict top, const uint32_t *__restrict bottom,
                           const uint8_t *__restrict fx, const uint8_t *__restrict fy,
                           typename Luma<L>::Out *__restrict out, int n) {
  using T = Luma<L>;
  for (int k = 0; k < n; ++k) {
    const uint32_t wx = fx[k], wy = fy[k];
    uint32_t a, b, c, d;
    if constexpr (L == LumaLayout::Gray8) {
      const uint32_t w = top[k];
      a = w & 0xffu;
      b = (w >> 8) & 0xffu;
      c = (w >> 16) & 0xffu;
      d = w >> 24;
    } else {
      a = T::first(top[k]);
      b = T::second(top[k]);
      c = T::first(bottom[k]);
      d = T::second(bottom[k]);
    }
    const uint32_t upper = (a << 8) + (b - a) * wx;
    const uint32_t lower = (c << 8) + (d - c) * wx;
    out[k] = typename T::Out(((upper << 8) + (lower - upper) * wy + 32768u) >> 16);
  }
}

/* Two loads per sample and nothing else (the gather), then the vectorised blend, per block. */
template <LumaLayout L>
POLARMAP_INLINE void bilinear_body(const uint8_t *plane, size_t stride, const uint32_t *offset,
                                   const uint8_t *fx, const uint8_t *fy,
                                   typename Luma<L>::Out *out, int n) {
  alignas(64) uint32_t top[kBlock];
  alignas(64) uint32_t bottom[kBlock];
  for (int base = 0; base < n; base += kBlock) {
    const int m = std::min(kBlock, n - base);
    if constexpr (L == LumaLayout::Gray8) {
      for (int k = 0; k < m; ++k) {
        const uint8_t *p = plane + offset[base + k];
        top[k] = uint32_t(load<uint16_t>(p)) | uint32_t(load<uint16_t>(p + stride)) << 16;
      }
    } else {
      for (int k = 0; k < m; ++k) {
        const uint8_t *p = plane + offset[base + k];
        top[k] = load<uint32_t>(p);
        bottom[k] = load<uint32_t>(p + stride);
      }
    }
    blend<L>(top, bottom, fx + base, fy + base, out + base, m);
  }
}

template <LumaLayout L>
void bilinear_portable(const uint8_t *plane, size_t stride, const uint32_t *offset,
                       const uint8_t *fx, const uint8_t *fy, typename Luma<L>::Out *out, int n) {
  bilinear_body<L>(plane, stride, offset, fx, fy, out, n);
}

#if POLARMAP_HAVE_AVX2_PATH
/* The same code compiled for AVX2 (8 x 32-bit lanes for the blend), chosen at run time. */
template <LumaLayout L>
__attribute__((target("avx2"))) void bilinear_portable_avx2(const uint8_t *plane, size_t stride,
                                                            const uint32_t *offset, const uint8_t *fx,
                                                            const uint8_t *fy,
                                                            typename Luma<L>::Out *out, int n) {
  bilinear_body<L>(plane, stride, offset, fx, fy, out, n);
}
#endif

template <LumaLayout L>
void nearest_span(const uint8_t *plane, const uint32_t *offset, typename Luma<L>::Out *out,
                  int n) {
  for (int k = 0; k < n; ++k) out[k] = Luma<L>::nearest(plane + offset[k]);
}

#if POLARMAP_HAVE_AVX2_PATH
/* AVX2: 8 samples per step, both footprint rows fetched with 32-bit gathers. For GRAY8 the
 * lower row is gathered 2 bytes early (bytes 2, 3 of the word): the top word ends at most 3
 * bytes past x0 on a row that has a row after it, the bottom word starts at most 2 bytes
 * before x0 on a row that has a row before it, so no read leaves the plane. */
template <LumaLayout L>
__attribute__((target("avx2"))) void bilinear_avx2(const uint8_t *plane, size_t stride,
                                                   const uint32_t *offset, const uint8_t *fx,
                                                   const uint8_t *fy,
                                                   typename Luma<L>::Out *out, int n) {
  const int *base_top = reinterpret_cast<const int *>(plane);
  const long bottom_shift = L == LumaLayout::Gray8 ? long(stride) - 2 : long(stride);
  const int *base_bottom = reinterpret_cast<const int *>(plane + bottom_shift);
  const __m256i byte_mask = _mm256_set1_epi32(0xff);
  const __m256i word_mask = _mm256_set1_epi32(0xffff);
  const __m256i round = _mm256_set1_epi32(32768);
  int k = 0;
  for (; k + 8 <= n; k += 8) {
    const __m256i index = _mm256_loadu_si256(reinterpret_cast<const __m256i *>(offset + k));
    const __m256i top = _mm256_i32gather_epi32(base_top, index, 1);
    const __m256i bottom = _mm256_i32gather_epi32(base_bottom, index, 1);
    __m256i a, b, c, d;
    if constexpr (L == LumaLayout::Gray8) {
      a = _mm256_and_si256(top, byte_mask);
      b = _mm256_and_si256(_mm256_srli_epi32(top, 8), byte_mask);
      c = _mm256_and_si256(_mm256_srli_epi32(bottom, 16), byte_mask);
      d = _mm256_srli_epi32(bottom, 24);
    } else if constexpr (L == LumaLayout::Gray16) {
      a = _mm256_and_si256(top, word_mask);
      b = _mm256_srli_epi32(top, 16);
      c = _mm256_and_si256(bottom, word_mask);
      d = _mm256_srli_epi32(bottom, 16);
    } else if constexpr (L == LumaLayout::Yuy2) {
      a = _mm256_and_si256(top, byte_mask);
      b = _mm256_and_si256(_mm256_srli_epi32(top, 16), byte_mask);
      c = _mm256_and_si256(bottom, byte_mask);
      d = _mm256_and_si256(_mm256_srli_epi32(bottom, 16), byte_mask);
    } else {
      a = _mm256_and_si256(_mm256_srli_epi32(top, 8), byte_mask);
      b = _mm256_srli_epi32(top, 24);
      c = _mm256_and_si256(_mm256_srli_epi32(bottom, 8), byte_mask);
      d = _mm256_srli_epi32(bottom, 24);
    }
    const __m256i wx = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i *>(fx + k)));
    const __m256i wy = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i *>(fy + k)));
    const __m256i upper =
        _mm256_add_epi32(_mm256_slli_epi32(a, 8), _mm256_mullo_epi32(_mm256_sub_epi32(b, a), wx));
    const __m256i lower =
        _mm256_add_epi32(_mm256_slli_epi32(c, 8), _mm256_mullo_epi32(_mm256_sub_epi32(d, c), wx));
    __m256i v = _mm256_add_epi32(_mm256_slli_epi32(upper, 8),
                                 _mm256_mullo_epi32(_mm256_sub_epi32(lower, upper), wy));
    v = _mm256_srli_epi32(_mm256_add_epi32(v, round), 16);
    /* 8 x u32 (each <= 65535) -> 8 x u16 -> (8-bit output) 8 x u8. */
    v = _mm256_packus_epi32(v, v); /* per 128-bit half: r0..r3 r0..r3 | r4..r7 r4..r7 */
    if constexpr (L == LumaLayout::Gray16) {
      _mm_storel_epi64(reinterpret_cast<__m128i *>(out + k), _mm256_castsi256_si128(v));
      _mm_storel_epi64(reinterpret_cast<__m128i *>(out + k + 4), _mm256_extracti128_si256(v, 1));
    } else {
      v = _mm256_packus_epi16(v, v);
      const uint32_t lo = uint32_t(_mm_cvtsi128_si32(_mm256_castsi256_si128(v)));
      const uint32_t hi = uint32_t(_mm_cvtsi128_si32(_mm256_extracti128_si256(v, 1)));
      std::memcpy(out + k, &lo, 4);
      std::memcpy(out + k + 4, &hi, 4);
    }
  }
  if (k < n) bilinear_portable<L>(plane, stride, offset + k, fx + k, fy + k, out + k, n - k);
}

bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
#endif

#if POLARMAP_HAVE_NEON_PATH
/* NEON: 8 samples per step. Each footprint row's word is loaded straight into a vector lane
 * (vld1q_lane: no block buffer, no store/reload), the lanes are de-interleaved in registers and
 * blended with widening multiplies. The arithmetic is the portable blend's, term for term:
 *   upper = a (256 - fx) + b fx          (exact in 16 bits for 8-bit samples: <= 255 * 256)
 *   out   = (upper (256 - fy) + lower fy + 2^15) >> 16   (vrshrn: the same rounding)
 * so the output is bit-identical to bilinear_portable (tests/unit/test_polar_lut.cpp
 * SimdPathEqualsPortable, tests/cross/test_x86_golden.cpp under qemu). Lane loads carry no
 * alignment qualifier, so the unaligned words of odd columns are fine on ARMv7 and AArch64. */
template <int K>
POLARMAP_INLINE void neon_load_rows(const uint8_t *plane, size_t stride, const uint32_t *offset,
                                    uint32x4_t &top, uint32x4_t &bottom) {
  const uint8_t *row = plane + offset[K]; /* p, then p + stride: a post-incremented load */
  const uint32_t *p = reinterpret_cast<const uint32_t *>(row);
  const uint32_t *q = reinterpret_cast<const uint32_t *>(row + stride);
  if constexpr ((K & 3) == 0) { /* the first lane fills the register: no zeroing to copy */
    top = vld1q_dup_u32(p);
    bottom = vld1q_dup_u32(q);
  } else {
    top = vld1q_lane_u32(p, top, K & 3);
    bottom = vld1q_lane_u32(q, bottom, K & 3);
  }
}
template <int K>
POLARMAP_INLINE void neon_load_rows16(const uint8_t *plane, size_t stride, const uint32_t *offset,
                                      uint16x8_t &top, uint16x8_t &bottom) {
  const uint8_t *row = plane + offset[K];
  const uint16_t *p = reinterpret_cast<const uint16_t *>(row);
  const uint16_t *q = reinterpret_cast<const uint16_t *>(row + stride);
  if constexpr (K == 0) {
    top = vld1q_dup_u16(p);
    bottom = vld1q_dup_u16(q);
  } else {
    top = vld1q_lane_u16(p, top, K);
    bottom = vld1q_lane_u16(q, bottom, K);
  }
}

/* 8-bit samples: (a, b) of the top row, (c, d) of the bottom row, 8 samples each. */
POLARMAP_INLINE uint8x8_t neon_blend8(uint8x8_t a, uint8x8_t b, uint8x8_t c, uint8x8_t d,
                                      uint8x8_t wx, uint8x8_t wy) {
  /* a (256 - wx) + b wx = a 256 - a wx + b wx, modulo 2^16 (the true value fits) */
  const uint16x8_t upper = vmlal_u8(vmlsl_u8(vshll_n_u8(a, 8), a, wx), b, wx);
  const uint16x8_t lower = vmlal_u8(vmlsl_u8(vshll_n_u8(c, 8), c, wx), d, wx);
  const uint16x8_t wy16 = vmovl_u8(wy);
  const uint16x8_t iwy16 = vsubq_u16(vdupq_n_u16(256), wy16);
  uint32x4_t lo = vmull_u16(vget_low_u16(upper), vget_low_u16(iwy16));
  uint32x4_t hi = vmull_u16(vget_high_u16(upper), vget_high_u16(iwy16));
  lo = vmlal_u16(lo, vget_low_u16(lower), vget_low_u16(wy16));
  hi = vmlal_u16(hi, vget_high_u16(lower), vget_high_u16(wy16));
  return vmovn_u16(vcombine_u16(vrshrn_n_u32(lo, 16), vrshrn_n_u32(hi, 16)));
}

/* 16-bit samples, 4 at a time: the same sums in 32 bits (exact: <= 65535 * 65536). */
POLARMAP_INLINE uint16x4_t neon_blend16(uint16x4_t a, uint16x4_t b, uint16x4_t c, uint16x4_t d,
                                        uint16x4_t wx, uint16x4_t wy) {
  const uint16x4_t iwx = vsub_u16(vdup_n_u16(256), wx);
  const uint32x4_t upper = vmlal_u16(vmull_u16(a, iwx), b, wx);
  const uint32x4_t lower = vmlal_u16(vmull_u16(c, iwx), d, wx);
  const uint32x4_t wy32 = vmovl_u16(wy);
  const uint32x4_t iwy32 = vsubq_u32(vdupq_n_u32(256), wy32);
  return vrshrn_n_u32(vmlaq_u32(vmulq_u32(upper, iwy32), lower, wy32), 16);
}

/* One step: samples offset[0..7], fractions fx[0..7], fy[0..7] -> out[0..7]. */
template <LumaLayout L>
POLARMAP_INLINE void neon_step(const uint8_t *plane, size_t stride, const uint32_t *offset,
                               const uint8_t *fx, const uint8_t *fy, typename Luma<L>::Out *out) {
  const uint8x8_t wx = vld1_u8(fx), wy = vld1_u8(fy);
  if constexpr (L == LumaLayout::Gray8) {
    /* one 16-bit lane per sample and row: a | b << 8 on top, c | d << 8 below */
    uint16x8_t top, bottom; /* lane 0 fills them */
    neon_load_rows16<0>(plane, stride, offset, top, bottom);
    neon_load_rows16<1>(plane, stride, offset, top, bottom);
    neon_load_rows16<2>(plane, stride, offset, top, bottom);
    neon_load_rows16<3>(plane, stride, offset, top, bottom);
    neon_load_rows16<4>(plane, stride, offset, top, bottom);
    neon_load_rows16<5>(plane, stride, offset, top, bottom);
    neon_load_rows16<6>(plane, stride, offset, top, bottom);
    neon_load_rows16<7>(plane, stride, offset, top, bottom);
    vst1_u8(out, neon_blend8(vmovn_u16(top), vshrn_n_u16(top, 8), vmovn_u16(bottom),
                             vshrn_n_u16(bottom, 8), wx, wy));
  } else {
    uint32x4_t top0, bottom0, top1, bottom1; /* lanes 0 and 4 fill them */
    neon_load_rows<0>(plane, stride, offset, top0, bottom0);
    neon_load_rows<1>(plane, stride, offset, top0, bottom0);
    neon_load_rows<2>(plane, stride, offset, top0, bottom0);
    neon_load_rows<3>(plane, stride, offset, top0, bottom0);
    neon_load_rows<4>(plane, stride, offset, top1, bottom1);
    neon_load_rows<5>(plane, stride, offset, top1, bottom1);
    neon_load_rows<6>(plane, stride, offset, top1, bottom1);
    neon_load_rows<7>(plane, stride, offset, top1, bottom1);
    /* 16-bit halves of the 8 words: [0] the first (low) halves, [1] the second */
    const uint16x8x2_t t = vuzpq_u16(vreinterpretq_u16_u32(top0), vreinterpretq_u16_u32(top1));
    const uint16x8x2_t u = vuzpq_u16(vreinterpretq_u16_u32(bottom0), vreinterpretq_u16_u32(bottom1));
    if constexpr (L == LumaLayout::Gray16) { /* a | b << 16 */
      const uint16x8_t wx16 = vmovl_u8(wx), wy16 = vmovl_u8(wy);
      vst1_u16(out, neon_blend16(vget_low_u16(t.val[0]), vget_low_u16(t.val[1]),
                                 vget_low_u16(u.val[0]), vget_low_u16(u.val[1]),
                                 vget_low_u16(wx16), vget_low_u16(wy16)));
      vst1_u16(out + 4, neon_blend16(vget_high_u16(t.val[0]), vget_high_u16(t.val[1]),
                                     vget_high_u16(u.val[0]), vget_high_u16(u.val[1]),
                                     vget_high_u16(wx16), vget_high_u16(wy16)));
    } else if constexpr (L == LumaLayout::Yuy2) { /* Y0 U Y1 V: the low bytes of the halves */
      vst1_u8(out, neon_blend8(vmovn_u16(t.val[0]), vmovn_u16(t.val[1]), vmovn_u16(u.val[0]),
                               vmovn_u16(u.val[1]), wx, wy));
    } else { /* U Y0 V Y1: the high bytes */
      vst1_u8(out, neon_blend8(vshrn_n_u16(t.val[0], 8), vshrn_n_u16(t.val[1], 8),
                               vshrn_n_u16(u.val[0], 8), vshrn_n_u16(u.val[1], 8), wx, wy));
    }
  }
}

template <LumaLayout L>
void bilinear_neon(const uint8_t *plane, size_t stride, const uint32_t *offset, const uint8_t *fx,
                   const uint8_t *fy, typename Luma<L>::Out *out, int n) {
  if (n >= 8) {
    int k = 0;
    for (; k + 8 <= n; k += 8) neon_step<L>(plane, stride, offset + k, fx + k, fy + k, out + k);
    /* The last 1-7 samples: one step over the run's last 8, overlapping the previous step
     * (the overlapped outputs are written again with the same values). */
    if (k < n) neon_step<L>(plane, stride, offset + n - 8, fx + n - 8, fy + n - 8, out + n - 8);
    return;
  }
  if (n <= 0) return;
  /* A run shorter than a step: copies padded with its last sample (no read past the run's
   * table entries or the plane), of which n outputs are kept. */
  uint32_t pad_offset[8];
  uint8_t pad_fx[8], pad_fy[8];
  typename Luma<L>::Out pad_out[8];
  for (int i = 0; i < 8; ++i) {
    const int j = std::min(i, n - 1);
    pad_offset[i] = offset[j];
    pad_fx[i] = fx[j];
    pad_fy[i] = fy[j];
  }
  neon_step<L>(plane, stride, pad_offset, pad_fx, pad_fy, pad_out);
  std::memcpy(out, pad_out, size_t(n) * sizeof pad_out[0]);
}
#endif

enum class Path { Portable, Avx2, Avx2Gather, Neon };

Path active_path() {
#if POLARMAP_HAVE_AVX2_PATH
  const auto choice = KernelChoice(g_choice.load(std::memory_order_relaxed));
  if (choice == KernelChoice::Portable || !cpu_has_avx2()) return Path::Portable;
  if (choice == KernelChoice::Avx2Gather) return Path::Avx2Gather;
  return Path::Avx2; /* Auto: measured faster than the gathers (docs/benchmarks.md) */
#elif POLARMAP_HAVE_NEON_PATH
  /* Auto (and the x86 choices, which this CPU lacks): the intrinsics; Portable: the
   * auto-vectorised baseline they are checked against */
  const auto choice = KernelChoice(g_choice.load(std::memory_order_relaxed));
  return choice == KernelChoice::Portable ? Path::Portable : Path::Neon;
#else
  return Path::Portable;
#endif
}

template <LumaLayout L>
void remap_runs(const RemapTable &t, const uint8_t *plane, uint8_t *out, size_t out_stride,
                uint16_t outside_value, size_t run_begin, size_t run_end) {
  using Out = typename Luma<L>::Out;
  const Out fill = sizeof(Out) == 1 ? Out(std::min<uint16_t>(outside_value, 255)) : Out(outside_value);
  const size_t stride = t.source.stride;
  const bool bilinear = t.interpolation == Interpolation::Bilinear;
  const Path path = active_path();
  for (size_t r = run_begin; r < run_end; ++r) {
    const Run &run = t.runs[r];
    Out *dst = reinterpret_cast<Out *>(out + size_t(run.row) * out_stride) + run.column;
    if (!run.inside) {
      std::fill(dst, dst + run.length, fill);
      continue;
    }
    const uint32_t *offset = t.offset.data() + run.first;
    if (!bilinear) {
      nearest_span<L>(plane, offset, dst, run.length);
      continue;
    }
    const uint8_t *fx = t.fx.data() + run.first, *fy = t.fy.data() + run.first;
#if POLARMAP_HAVE_AVX2_PATH
    if (path == Path::Avx2Gather) {
      bilinear_avx2<L>(plane, stride, offset, fx, fy, dst, run.length);
      continue;
    }
    if (path == Path::Avx2) {
      bilinear_portable_avx2<L>(plane, stride, offset, fx, fy, dst, run.length);
      continue;
    }
#elif POLARMAP_HAVE_NEON_PATH
    if (path == Path::Neon) {
      bilinear_neon<L>(plane, stride, offset, fx, fy, dst, run.length);
      continue;
    }
#else
    (void)path;
#endif
    bilinear_portable<L>(plane, stride, offset, fx, fy, dst, run.length);
  }
}

}  // namespace

std::vector<size_t> RemapTable::split(int parts) const {
  parts = std::max(1, parts);
  std::vector<size_t> bounds{0};
  /* Work of a run: its samples, plus a constant for the per-run overhead. */
  size_t total = 0;
  for (const Run &r : runs) total += size_t(r.length) + 8;
  size_t acc = 0;
  int next = 1;
  for (size_t i = 0; i < runs.size() && next < parts; ++i) {
    acc += size_t(runs[i].length) + 8;
    if (acc * size_t(parts) >= total * size_t(next)) {
      bounds.push_back(i + 1);
      ++next;
    }
  }
  while (bounds.size() < size_t(parts) + 1) bounds.push_back(runs.size());
  bounds.back() = runs.size();
  return bounds;
}

RemapTable RemapTable::relayout(LumaLayout luma, size_t new_stride) const {
  RemapTable t = *this;
  t.source.luma = luma;
  t.source.stride = new_stride;
  const size_t old_step = size_t(luma_step(source.luma)), new_step = size_t(luma_step(luma));
  /* Offsets are y * stride + x * step for every layout (UYVY included: the word starts on
   * the chroma byte before Y), so x and y are recovered exactly. */
  for (uint32_t &o : t.offset) {
    const size_t y = o / source.stride, x = (o % source.stride) / old_step;
    o = uint32_t(y * new_stride + x * new_step);
  }
  return t;
}

void remap(const RemapTable &table, const uint8_t *plane, uint8_t *out, size_t out_stride,
           uint16_t outside_value, size_t run_begin, size_t run_end) {
  run_end = std::min(run_end, table.runs.size());
  switch (table.source.luma) {
    case LumaLayout::Gray8:
      remap_runs<LumaLayout::Gray8>(table, plane, out, out_stride, outside_value, run_begin, run_end);
      break;
    case LumaLayout::Gray16:
      remap_runs<LumaLayout::Gray16>(table, plane, out, out_stride, outside_value, run_begin, run_end);
      break;
    case LumaLayout::Yuy2:
      remap_runs<LumaLayout::Yuy2>(table, plane, out, out_stride, outside_value, run_begin, run_end);
      break;
    case LumaLayout::Uyvy:
      remap_runs<LumaLayout::Uyvy>(table, plane, out, out_stride, outside_value, run_begin, run_end);
      break;
  }
}

const char *kernel_path() {
  const Path path = active_path();
  if (path == Path::Avx2) return "avx2";
  if (path == Path::Avx2Gather) return "avx2-gather";
  if (path == Path::Neon) return "neon";
#if defined(__aarch64__) || defined(__ARM_NEON)
  return "neon-autovec";
#elif defined(__SSE2__)
  return "sse2";
#else
  return "portable";
#endif
}

void select_kernels(KernelChoice choice) { g_choice.store(int(choice), std::memory_order_relaxed); }

}  // namespace polarmap
