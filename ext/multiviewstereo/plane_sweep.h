// SPDX-License-Identifier: LGPL-2.1-or-later
/* multiviewstereo kernel: a multi-baseline plane sweep in inverse depth (001 eq. 7-9, Okutomi
 * and Kanade 1993; Collins 1996 for the sweep over N views). GStreamer-free.
 *
 * Geometry. Every view has been resampled (view_remap.h) into a *virtual* camera with the
 * reference camera's orientation and one common pinhole matrix K_v = [f 0 cx; 0 fy cy; 0 0 1]
 * (distortion removed, toe-in rotated away), keeping its own centre C_j (reference frame, mm).
 * A reference pixel (u, v) on the fronto-parallel plane Z = 1 / zeta then lands in view j at
 *
 *     u_j = a u + c_x(1 - a) - a f C_jx zeta,   v_j = a v + c_y(1 - a) - a f_y C_jy zeta,
 *     a = 1 / (1 - C_jz zeta)
 *
 * i.e. a translation proportional to the baseline times the inverse depth (001 eq. 3: the
 * disparity is B f / Z for every baseline; the '+' has horizontal and vertical ones), plus the
 * small scale a of a camera that sits off the reference plane (001 measured 4-5 mm). The map
 * is separable (x from u, y from v), so warping a view onto a plane needs no gathers: a row
 * is a constant source row pair and a few runs of contiguous columns.
 *
 * Planes are uniform in inverse depth: zeta_k = 1 / min_depth - k * delta, delta = step_px /
 * (f B_max), so that one plane moves the longest baseline's view by step_px pixels; all
 * baselines then share one cost curve in zeta (Okutomi-Kanade's SSSD-in-inverse-distance).
 *
 * Cost per view and window (window x window pixels, n of them), higher is better:
 *   zncc: (1/n) sum N_0(p) N_j(p_j), N = (I - mean) / sqrt(var + eps^2) with the mean and
 *         variance of the window around each pixel in its own image: the images are normalised
 *         once per frame, so a plane needs one box sum per view instead of ZNCC's three. Local
 *         gain and offset differences between the cameras cancel (as in ZNCC); with eps -> 0
 *         and constant local statistics it is ZNCC.
 *   sssd: 1 - (1/2n) sum (G_0(p) - G_j(p_j))^2, G = (I - mean) / std over the whole valid
 *         image: the sum of squared differences of Okutomi and Kanade, one global gain and
 *         offset per camera removed (it assumes the cameras' responses are otherwise equal).
 * Views whose window leaves their image at a plane do not take part at that plane.
 * Combination (occlusion-robust): the mean of the best K of the M = N - 1 view scores (default
 * K = M - 1, at least 1: the one view that sees the far side of the nose is dropped).
 *
 * The cost volume is never stored: tiles of reference pixels are processed plane after plane,
 * each pixel keeping its two highest local maxima of the combined score (best and second) and
 * the scores of the best's neighbouring planes. Box sums use running column sums and a
 * logarithmic row sum; all loops are contiguous and auto-vectorise (SSE2 / NEON; an AVX2 + FMA
 * copy is chosen at run time on x86-64).
 *
 * Result per pixel: sub-pixel plane = best + parabola through the three scores; depth = 1 /
 * zeta(plane). Invalid (NaN) when the window has too little texture (std < min_texture DN),
 * the best score is below min_score, the second local maximum is within min_margin of it
 * (ambiguous), the best is at the first or last plane (the depth is outside the range), fewer
 * than K views see the pixel, one of the K views kept at the best plane scores below
 * min_view_score there (multi-view consistency: the views must agree, not just their mean), or
 * the window touches the image border. Confidence = best score
 * x min(1, (best - second) / 0.2), in [0, 1].
 */
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace multiviewstereo {

enum class Cost { Zncc, Sssd };
const char *to_string(Cost cost);

struct SweepSettings {
  double min_depth_mm = 330, max_depth_mm = 520;
  double plane_step_px = 1.0; /* used when planes == 0 */
  int planes = 0;             /* > 0: exactly this many planes between the depths */
  int window = 7;             /* odd, >= 3 */
  Cost cost = Cost::Zncc;
  int best_views = 0;         /* K; 0 = M - 1 (at least 1) */
  double min_score = 0.5;
  double min_margin = 0.05;
  double min_view_score = 0.4; /* every one of the best K views must reach it at the chosen plane */
  double min_texture = 2.0;   /* DN (8-bit scale) standard deviation in the reference window */
  double noise_floor = 1.0;   /* eps of the zncc normalisation, DN */
  int tile_width = 128, tile_height = 32;
  bool subpixel = true;
  /* coarse to fine: a sweep at half resolution over every second plane gives every tile its
   * range of planes: [2 min - margin, 2 max + margin] of the coarse planes whose score reaches
   * coarse_min_score around the tile; tiles without any are not searched (no depth) */
  bool coarse_to_fine = true;
  bool slant_correction = true;
  /* regions of fewer than speckle_pixels connected depths (neighbours within speckle_planes
   * planes) are removed; <= 1: off */
  int speckle_pixels = 100;
  double speckle_planes = 1.5;
  double coarse_min_score = 0.3;
  int coarse_margin_planes = 3;
};

struct SweepGeometry {
  int width = 0, height = 0;            /* reference (virtual) image */
  double fx = 0, fy = 0, cx = 0, cy = 0; /* K_v of every virtual view */
  std::vector<Eigen::Vector3d> centres; /* [0] = reference (0, 0, 0), [j] = C_j, mm */
};

/* The part of view j's virtual image the sweep reads: virtual pixel (x, y) is element
 * (y - y0) * stride + (x - x0) of the image given to compute(). */
struct ViewWindow {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

/* One virtual image (float DN, 8-bit scale) and, per row of its window, the inclusive range
 * of columns (window coordinates) that hold image data (first > last: none). */
struct SweepInput {
  const float *pixels = nullptr;
  size_t stride = 0; /* floats */
  const int32_t *first = nullptr, *last = nullptr;
};

struct SweepOutput {
  int width = 0, height = 0;
  std::vector<float> depth_mm;   /* NaN = no depth */
  std::vector<float> confidence; /* [0, 1]; 0 where depth is NaN */
  std::vector<float> plane;      /* sub-pixel plane index; NaN where no local maximum */
  std::vector<float> score;      /* best combined score (before the validity tests) */
};

struct SweepStats {
  int planes = 0, views = 0, best_views = 0;
  size_t valid = 0, low_texture = 0, low_score = 0, ambiguous = 0, out_of_range = 0, too_few_views = 0;
  size_t not_found = 0;         /* pixels of tiles the coarse pass found nothing in */
  size_t inconsistent = 0;      /* the K views do not all agree at the best plane */
  size_t speckles = 0;          /* valid pixels removed as small isolated regions */
  size_t plane_evaluations = 0; /* pixels x planes searched at full resolution */
  size_t coarse_plane_evaluations = 0;
  size_t bytes = 0; /* working memory of the kernel (buffers, tiles), excluding the inputs */
  const char *kernel = "";
};

class PlaneSweep {
 public:
  /* Throws std::invalid_argument with a one-line reason (depth range behind the cameras or
   * empty, window even or too small, fewer than 2 views, no baseline, ...). */
  PlaneSweep(const SweepGeometry &geometry, const SweepSettings &settings);
  ~PlaneSweep();
  PlaneSweep(const PlaneSweep &) = delete;
  PlaneSweep &operator=(const PlaneSweep &) = delete;

  const SweepGeometry &geometry() const;
  const SweepSettings &settings() const;
  int plane_count() const;
  double inverse_depth(double plane) const; /* 1/mm, linear in the plane index */
  double depth_mm(double plane) const { return 1.0 / inverse_depth(plane); }
  /* The extent of view j's virtual image that compute() reads (j = 0: the reference,
   * 0, 0, width, height). */
  const ViewWindow &window(int view) const;

  /* inputs[j] for every view j (0 = reference). `threads` > 1 splits the tiles. */
  void compute(const std::vector<SweepInput> &inputs, SweepOutput *out, SweepStats *stats = nullptr,
               int threads = 1);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/* The arrays of a sweep_kernels.h TrackState over `pixels` pixels, every value kNoScore (no
 * maximum yet), in one allocation: the plane sweep's tiles and the kernel tests use it. */
struct TrackState;
class TrackBuffers {
 public:
  explicit TrackBuffers(size_t pixels);
  ~TrackBuffers();
  const TrackState &state() const { return *state_; }
  /* every array, one after the other (13 x pixels floats) */
  const std::vector<float> &storage() const { return storage_; }

 private:
  std::vector<float> storage_;
  std::unique_ptr<TrackState> state_;
};

/* Kernel selection for tests and benchmarks (process-wide): auto (AVX2 + FMA when the CPU has
 * it), or the portable build (SSE2 on x86-64, NEON on aarch64). */
enum class KernelChoice { Auto, Portable };
void select_kernels(KernelChoice choice);
const char *kernel_path();

}  // namespace multiviewstereo
