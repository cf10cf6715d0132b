// SPDX-License-Identifier: LGPL-2.1-or-later
/* The hot loops of the plane sweep (plane_sweep.h), compiled twice: the portable build
 * (sweep_kernels_portable.cpp: SSE2 on x86-64, NEON on aarch64, auto-vectorised) and, on
 * x86-64, an AVX2 + FMA build of the same source (sweep_kernels_avx2.cpp), chosen at run time.
 * Plain C++, no dependencies, so it cross-compiles on its own.
 */
#pragma once

#include <cstddef>
#include <cstdint>

namespace multiviewstereo {

/* Columns [begin, end) of an extended tile row read source column c + offset. */
struct ColumnRun {
  int32_t begin, end, offset;
};

/* Warping one view onto one plane over an extended tile (rows x cols = (th + 2r) x (tw + 2r)):
 * row i samples source rows row_index[i], row_index[i] + 1 with weight row_frac[i]; column c
 * samples columns c + run.offset, + 1 with weight col_frac[c]. */
struct WarpJob {
  int rows = 0, cols = 0;
  const float *source = nullptr;
  size_t source_stride = 0;
  const int32_t *row_index = nullptr;
  const float *row_frac = nullptr;
  const float *col_frac = nullptr;
  const ColumnRun *runs = nullptr;
  int run_count = 0;
  const float *reference = nullptr; /* the tile's extended region of the reference image */
  size_t reference_stride = 0;
  float *terms = nullptr;            /* rows x cols, stride terms_stride */
  size_t terms_stride = 0;
};

/* Per-pixel best-plane tracking of one tile (all arrays th x tw, contiguous). The values that
 * are kept or replaced (best_plane, before, after) are double-buffered: an update reads set
 * `from` and writes set 1 - from, so that the compiler emits a select and a plain store
 * instead of a masked store (slow on AMD, unavailable with SSE2). */
struct TrackState {
  float *best, *second, *last, *last2;
  float *last_kth;  /* the k-th best view score at the previous plane */
  float *best_plane[2], *before[2], *after[2];
  float *best_kth[2]; /* the k-th best view score at the best plane (multi-view consistency) */
};

struct KernelTable {
  const char *name;
  /* terms = reference * warped (zncc) or (reference - warped)^2 (sssd) */
  void (*warp_product)(const WarpJob &job);
  void (*warp_sqdiff)(const WarpJob &job);
  /* out (th x tw, stride tw) = scale * box sum (2r + 1)^2 of terms (th + 2r rows, tw + 2r cols);
   * `scratch` holds at least 3 * (tw + 2r + kPad) floats */
  void (*box_sum)(const float *terms, size_t terms_stride, int th, int tw, int r, float scale, float *out,
                  float *scratch);
  /* score = mean of the best k of the m view scores (view j's pixel (o, c) counts when
   * first[j * th + o] <= c <= last[j * th + o]); then the tracking update for plane `plane`.
   * `views` are m arrays th x tw; `sorted` m rows of tw floats of scratch. */
  void (*combine_track)(float *const *views, int m, int k, const int32_t *first, const int32_t *last, int th,
                        int tw, float plane, const TrackState &state, int from, float *const *sorted,
                        float *combined);
  /* the update with score -inf everywhere (after the last plane), from set `from` */
  void (*track_end)(int n, const TrackState &state, int from);
};

const KernelTable &portable_kernels();
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MULTIVIEWSTEREO_HAVE_AVX2 1
const KernelTable &avx2_kernels();
#else
#define MULTIVIEWSTEREO_HAVE_AVX2 0
#endif

/* Row lengths handed to the kernels are multiples of kPad floats, and every row buffer has kPad
 * floats of slack after it (the vectors of the kernels are 4 or 8 floats). */
constexpr int kPad = 8;

/* The score of a plane a view cannot see, and of "no maximum yet"; any score below kNoneBelow
 * is "none" (a mean over views that includes kNoScore stays below it). */
constexpr float kNoScore = -1e30f;
constexpr float kNoneBelow = -1e28f;

}  // namespace multiviewstereo
