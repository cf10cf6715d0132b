// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels: the frame-level helpers of peak_detect.h (automatic threshold, gap
 * filling, background subtraction, the Gaussian prefilter, the frame sum). */
#include "peak_detect.h"

#include "peak_kernel_config.h"

#include <vector>

namespace laserpeak {

using namespace detail;

/* ------------------------------------------------------------------------------------------ */

/* The k-th smallest value (0-based) of a histogram. */
static int histogram_select(const uint32_t *histogram, int bins, size_t k) {
  size_t cumulative = 0;
  for (int v = 0; v < bins; ++v) {
    cumulative += histogram[v];
    if (cumulative > k) return v;
  }
  return bins - 1;
}

template <class Pixel>
uint32_t automatic_threshold(const ImageView<Pixel> &image, const ColumnRange *ranges, double k,
                             std::vector<Pixel> *scratch) {
  const int step_y = std::max(1, image.height / 64), step_x = std::max(1, image.width / 64);
  size_t count = 0;
  uint32_t median, mad;
  auto sampled = [&](int x, int y) { return !ranges || (y >= ranges[x].first && y <= ranges[x].last); };
  if constexpr (sizeof(Pixel) == 1) {
    /* 8 bit: median and MAD from a 256-bin histogram filled straight from the subsample (same
     * definition as nth_element on the sample values). */
    uint32_t histogram[256] = {0}, deviations[256] = {0};
    for (int y = step_y / 2; y < image.height; y += step_y) {
      const Pixel *row = image.row(y);
      if (!ranges) {
        for (int x = step_x / 2; x < image.width; x += step_x) ++histogram[row[x]];
        count += size_t((image.width - 1 - step_x / 2) / step_x + 1);
        continue;
      }
      for (int x = step_x / 2; x < image.width; x += step_x) {
        if (!sampled(x, y)) continue;
        ++histogram[row[x]];
        ++count;
      }
    }
    if (count == 0) return full_scale<Pixel>();
    const size_t mid = count / 2;
    median = uint32_t(histogram_select(histogram, 256, mid));
    for (int v = 0; v < 256; ++v) deviations[std::abs(v - int(median))] += histogram[v];
    mad = uint32_t(histogram_select(deviations, 256, mid));
  } else {
    std::vector<Pixel> &values = *scratch;
    values.resize(size_t((image.height + step_y - 1) / step_y) *
                  size_t((image.width + step_x - 1) / step_x));
    for (int y = step_y / 2; y < image.height; y += step_y) {
      const Pixel *row = image.row(y);
      for (int x = step_x / 2; x < image.width; x += step_x)
        if (sampled(x, y)) values[count++] = row[x];
    }
    if (count == 0) return full_scale<Pixel>();
    const size_t mid = count / 2;
    const auto begin = values.begin(), end = values.begin() + ptrdiff_t(count);
    std::nth_element(begin, begin + ptrdiff_t(mid), end);
    median = values[mid];
    for (auto it = begin; it != end; ++it)
      *it = Pixel(*it > median ? *it - median : median - *it);
    std::nth_element(begin, begin + ptrdiff_t(mid), end);
    mad = values[mid];
  }
  const double sigma = std::max(kMadToSigma * double(mad), 1.0);
  const double level = std::floor(double(median) + k * sigma);
  return uint32_t(std::clamp(level, 0.0, double(full_scale<Pixel>())));
}

/* ------------------------------------------------------------------------------------------ */

void fill_gaps(ProfileSample *samples, int count, int max_gap, bool wrap) {
  if (max_gap <= 0 || count < 3) return;
  auto measured = [&](int i) { return std::isfinite(samples[i].position); };
  auto fill = [&](int from, int to, int run) { /* from, to measured; `run` samples between */
    /* a bridged gap is no stripe end: the ends located on both sides are withdrawn */
    samples[from].flags &= ~(laser3d::kFlagEdgeHigh | (laser3d::kEdgeOffsetMask << laser3d::kEdgeOffsetHighShift));
    samples[to].flags &= ~(laser3d::kFlagEdgeLow | (laser3d::kEdgeOffsetMask << laser3d::kEdgeOffsetLowShift));
    const ProfileSample &a = samples[from], &b = samples[to];
    for (int k = 1; k <= run; ++k) {
      const float t = float(k) / float(run + 1);
      ProfileSample &s = samples[(from + k) % count];
      s.position = a.position + t * (b.position - a.position);
      s.strength = a.strength + t * (b.strength - a.strength);
      s.width = a.width + t * (b.width - a.width);
      s.flags = laser3d::kFlagInterpolated;
    }
  };
  if (!wrap) {
    int i = 0;
    while (i < count) {
      if (measured(i)) {
        ++i;
        continue;
      }
      const int begin = i;
      while (i < count && !measured(i)) ++i;
      const int run = i - begin;
      if (begin > 0 && i < count && run <= max_gap) fill(begin - 1, i, run);
    }
    return;
  }
  int start = -1;
  for (int i = 0; i < count && start < 0; ++i)
    if (measured(i)) start = i;
  if (start < 0) return;
  int i = start, visited = 0;
  while (visited < count) {
    int j = (i + 1) % count, run = 0;
    while (!measured(j) && run < count) {
      j = (j + 1) % count;
      ++run;
    }
    if (run > 0 && run <= max_gap && j != i) fill(i, j, run);
    visited += run + 1;
    i = j;
  }
}

template <class Pixel>
LASERPEAK_VECTOR_CLONES void subtract_background(const ImageView<Pixel> &a,
                                                 const ImageView<Pixel> &b, Pixel *out) {
  /* Sizes in locals: 8-bit stores may alias anything, so a.width re-read from memory after
   * every store would stop the vectoriser. */
  const int width = a.width, height = a.height;
  for (int y = 0; y < height; ++y) {
    const Pixel *__restrict ra = a.row(y);
    const Pixel *__restrict rb = b.row(y);
    Pixel *__restrict ro = out + size_t(y) * size_t(width);
    for (int x = 0; x < width; ++x) ro[x] = ra[x] > rb[x] ? Pixel(ra[x] - rb[x]) : Pixel(0);
  }
}

GaussianKernel::GaussianKernel(double sigma) {
  radius = std::max(1, int(std::ceil(3.0 * sigma)));
  std::vector<double> g(size_t(2 * radius + 1));
  double total = 0;
  for (int k = -radius; k <= radius; ++k) {
    g[size_t(k + radius)] = std::exp(-0.5 * k * k / (sigma * sigma));
    total += g[size_t(k + radius)];
  }
  weights.resize(g.size());
  uint32_t sum = 0;
  for (size_t k = 0; k < g.size(); ++k) {
    weights[k] = uint32_t(std::lround(16384.0 * g[k] / total));
    sum += weights[k];
  }
  weights[size_t(radius)] += 16384u - sum; /* exact unit gain */
}

namespace {

/* One output span of the blur: out[j] = (sum_k weights[k] taps[k][x0 + j] + 2^13) >> 14 for
 * j < kSpan, the kSpan 32-bit sums held in vector registers while the taps stream past (the
 * taps are rows for the vertical blur, shifted views of a padded row for the horizontal one). */
constexpr int kBlurSpan = 32;

template <class Pixel>
LASERPEAK_INLINE void blur_span(const Pixel *const *taps, const uint32_t *weights, int count, int x0,
                      Pixel *__restrict out) {
  uint32_t acc[kBlurSpan] = {};
  for (int k = 0; k < count; ++k) {
    const Pixel *__restrict src = taps[k] + x0;
    const uint32_t weight = weights[k];
    for (int j = 0; j < kBlurSpan; ++j) acc[j] += weight * src[j];
  }
  for (int j = 0; j < kBlurSpan; ++j) out[x0 + j] = Pixel((acc[j] + 8192u) >> 14);
}

/* The blur of one output line of `width` samples from `count` taps (the last span overlaps its
 * neighbour when width is not a multiple of kBlurSpan). */
template <class Pixel>
LASERPEAK_VECTOR_CLONES void blur_line(const Pixel *const *taps, const uint32_t *weights,
                                       int count, int width, Pixel *__restrict out) {
  if (width >= kBlurSpan) {
    for (int x = 0; x < width; x += kBlurSpan)
      blur_span(taps, weights, count, std::min(x, width - kBlurSpan), out);
    return;
  }
  for (int x = 0; x < width; ++x) {
    uint32_t acc = 0;
    for (int k = 0; k < count; ++k) acc += weights[k] * taps[k][x];
    out[x] = Pixel((acc + 8192u) >> 14);
  }
}

}  // namespace

template <class Pixel>
void blur_along_axis(const ImageView<Pixel> &in, Axis axis, const GaussianKernel &kernel,
                     Pixel *out, std::vector<Pixel> *scratch) {
  const int w = in.width, h = in.height, r = kernel.radius, taps = 2 * r + 1;
  const uint32_t *weights = kernel.weights.data();
  std::vector<const Pixel *> tap(static_cast<size_t>(taps));
  if (axis == Axis::Columns) {
    /* Vertical: taps are the 2r + 1 source rows around y (edges replicated), SIMD across x. */
    for (int y = 0; y < h; ++y) {
      for (int k = 0; k < taps; ++k) tap[size_t(k)] = in.row(std::clamp(y + k - r, 0, h - 1));
      blur_line(tap.data(), weights, taps, w, out + size_t(y) * size_t(w));
    }
    return;
  }
  /* Horizontal: the row copied once with r replicated samples at each end, taps are views of
   * it shifted by k, SIMD along x. */
  scratch->resize(size_t(w + 2 * r));
  Pixel *padded = scratch->data();
  for (int k = 0; k < taps; ++k) tap[size_t(k)] = padded + k;
  for (int y = 0; y < h; ++y) {
    const Pixel *src = in.row(y);
    std::fill(padded, padded + r, src[0]);
    std::memcpy(padded + r, src, size_t(w) * sizeof(Pixel));
    std::fill(padded + r + w, padded + 2 * r + w, src[w - 1]);
    blur_line(tap.data(), weights, taps, w, out + size_t(y) * size_t(w));
  }
}

template <class Pixel>
LASERPEAK_VECTOR_CLONES uint64_t frame_sum(const ImageView<Pixel> &image) {
  const int width = image.width, height = image.height;
  uint64_t total = 0;
  for (int y = 0; y < height; ++y) {
    const Pixel *__restrict row = image.row(y);
    if constexpr (sizeof(Pixel) == 1) {
      /* 16-bit partial sums over blocks of 256 pixels cannot overflow (256 x 255 < 65536)
       * and vectorise at 16/32 pixels per instruction. */
      int x = 0;
      for (; x < width; x += 256) {
        const int end = std::min(width, x + 256);
        uint16_t block = 0;
        for (int i = x; i < end; ++i) block = uint16_t(block + row[i]);
        total += block;
      }
    } else {
      uint64_t sum = 0;
      for (int x = 0; x < width; ++x) sum += row[x];
      total += sum;
    }
  }
  return total;
}

#define LASERPEAK_INSTANTIATE(Pixel)                                                           \
  template uint32_t automatic_threshold<Pixel>(const ImageView<Pixel> &, const ColumnRange *,  \
                                               double, std::vector<Pixel> *);                  \
  template void subtract_background<Pixel>(const ImageView<Pixel> &, const ImageView<Pixel> &, \
                                           Pixel *);                                           \
  template void blur_along_axis<Pixel>(const ImageView<Pixel> &, Axis, const GaussianKernel &, \
                                       Pixel *, std::vector<Pixel> *);                         \
  template uint64_t frame_sum<Pixel>(const ImageView<Pixel> &);

LASERPEAK_INSTANTIATE(uint8_t)
LASERPEAK_INSTANTIATE(uint16_t)

}  // namespace laserpeak
