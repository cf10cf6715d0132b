#include "peak_detect.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

using laser3d::ColumnRange;
using laser3d::ProfileSample;

namespace laserpeak {

const char *to_string(Method method) {
  switch (method) {
    case Method::WeightedAverage: return "weighted-average";
    case Method::WindowCentroid: return "window-centroid";
    case Method::Gaussian: return "gaussian";
    case Method::Parabolic: return "parabolic";
    case Method::BlaisRioux: return "blais-rioux";
  }
  return "window-centroid";
}

const char *to_string(PeakPolicy policy) {
  switch (policy) {
    case PeakPolicy::Strongest: return "strongest";
    case PeakPolicy::First: return "first";
    case PeakPolicy::Last: return "last";
  }
  return "strongest";
}

namespace {

using LineScan = PeakDetector::LineScan;

/* x86-64: the pass-1 scans are compiled twice, for the SSE2 baseline and for AVX2 (32 columns
 * per vector), and the dynamic loader picks the clone the CPU supports (GCC/clang function
 * multi-versioning). AArch64: NEON is the baseline, one version. */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define LASERPEAK_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LASERPEAK_VECTOR_CLONES
#endif
constexpr uint16_t kNoIndex = 0xFFFF; /* lines are at most 65535 long: indices <= 65534 */

template <class Pixel>
constexpr uint32_t full_scale() {
  return std::numeric_limits<Pixel>::max();
}

/* ---------------------------------------------------------------------------------------------
 * Pass 1, vectorised. Columns: the frame is walked row by row and every column keeps its own
 * state in a lane of small arrays (running max, its row, above-threshold count, ...); the inner
 * loop over columns has no dependency between iterations, so GCC turns it into 16/32-column
 * vector code (SSE2/AVX2/NEON) with blends instead of branches. Rows: vectorised reductions along
 * each row, then a block search for the first index of the maximum.
 * ------------------------------------------------------------------------------------------- */
template <class Pixel, bool kRanges, bool kFirstLast, bool kMoments>
LASERPEAK_VECTOR_CLONES void scan_columns_vectorised(const ImageView<Pixel> &image, const Pixel threshold,
                             const uint16_t *__restrict range_first,
                             const uint16_t *__restrict range_last, Pixel *__restrict max_value,
                             uint16_t *__restrict argmax, uint16_t *__restrict above,
                             uint16_t *__restrict first, uint16_t *__restrict last,
                             uint64_t *__restrict moment0, uint64_t *__restrict moment1) {
  const int width = image.width;
  std::fill(max_value, max_value + width, Pixel(0));
  std::fill(argmax, argmax + width, uint16_t(0));
  std::fill(above, above + width, uint16_t(0));
  if (kFirstLast) {
    std::fill(first, first + width, kNoIndex);
    std::fill(last, last + width, kNoIndex);
  }
  if (kMoments) {
    std::fill(moment0, moment0 + width, uint64_t(0));
    std::fill(moment1, moment1 + width, uint64_t(0));
  }
  for (int y = 0; y < image.height; ++y) {
    const Pixel *__restrict row = image.row(y);
    const uint16_t index = uint16_t(y);
    for (int x = 0; x < width; ++x) {
      /* Branch-free lane arithmetic in 16 bits (masks are 0 or 0xFFFF), so that every variant
       * if-converts and vectorises; values and indices both fit in 16 bits. */
      uint16_t v = row[x];
      if constexpr (kRanges) {
        const uint16_t inside =
            uint16_t(-uint16_t((index >= range_first[x]) & (index <= range_last[x])));
        v = uint16_t(v & inside);
      }
      const uint16_t current = max_value[x];
      const uint16_t greater = uint16_t(-uint16_t(v > current));
      max_value[x] = Pixel(v > current ? v : current);
      argmax[x] = uint16_t((argmax[x] & ~greater) | (index & greater));
      const uint16_t is_above = uint16_t(v > threshold);
      above[x] = uint16_t(above[x] + is_above);
      if constexpr (kFirstLast) {
        const uint16_t above_mask = uint16_t(-is_above);
        const uint16_t take = uint16_t(above_mask & uint16_t(-uint16_t(first[x] == kNoIndex)));
        first[x] = uint16_t((first[x] & ~take) | (index & take));
        last[x] = uint16_t((last[x] & ~above_mask) | (index & above_mask));
      }
      if constexpr (kMoments) {
        const uint32_t weight = v > threshold ? uint32_t(v - threshold) : 0u;
        moment0[x] += weight;
        moment1[x] += uint32_t(weight * index); /* < 65535 * 65534: exact in 32 bits */
      }
    }
  }
}

/* First index in [0, n) whose value satisfies pred, -1 if none. Blocks of 32 are tested with a
 * vectorised any-of before the scalar search inside the block that hit. */
template <class Pixel, class Pred>
int find_first(const Pixel *__restrict row, int n, Pred pred) {
  constexpr int kBlock = 32;
  int x = 0;
  for (; x + kBlock <= n; x += kBlock) {
    unsigned any = 0;
    for (int k = 0; k < kBlock; ++k) any |= pred(row[x + k]) ? 1u : 0u;
    if (any) break;
  }
  for (; x < n; ++x)
    if (pred(row[x])) return x;
  return -1;
}

template <class Pixel, class Pred>
int find_last(const Pixel *__restrict row, int n, Pred pred) {
  constexpr int kBlock = 32;
  int end = n; /* search [0, end) backwards */
  for (; end - kBlock >= 0; end -= kBlock) {
    unsigned any = 0;
    for (int k = 0; k < kBlock; ++k) any |= pred(row[end - kBlock + k]) ? 1u : 0u;
    if (any) break;
  }
  for (int x = end - 1; x >= 0; --x)
    if (pred(row[x])) return x;
  return -1;
}

template <class Pixel, bool kFirstLast, bool kMoments>
LASERPEAK_VECTOR_CLONES LineScan scan_row_vectorised(const Pixel *__restrict row, int n, const Pixel threshold) {
  LineScan s{0, 0, 0, -1, -1, 0, 0};
  /* 32 independent lanes (one AVX2 vector of 8-bit pixels, two SSE2/NEON vectors): running
   * maximum and an 8-bit above-threshold count per lane, flushed every 255 steps so it cannot
   * overflow; one horizontal reduction per row instead of one per vector. */
  constexpr int kLanes = 32;
  Pixel lane_max[kLanes] = {};
  uint32_t above = 0;
  int x = 0;
  while (x + kLanes <= n) {
    uint8_t lane_count[kLanes] = {};
    const int steps = std::min((n - x) / kLanes, 255);
    for (int step = 0; step < steps; ++step, x += kLanes) {
      for (int k = 0; k < kLanes; ++k) {
        const Pixel v = row[x + k];
        lane_max[k] = v > lane_max[k] ? v : lane_max[k];
        lane_count[k] = uint8_t(lane_count[k] + (v > threshold ? 1 : 0));
      }
    }
    for (int k = 0; k < kLanes; ++k) above += lane_count[k];
  }
  Pixel max_value = 0;
  for (int k = 0; k < kLanes; ++k) max_value = lane_max[k] > max_value ? lane_max[k] : max_value;
  for (; x < n; ++x) {
    max_value = row[x] > max_value ? row[x] : max_value;
    above += row[x] > threshold ? 1u : 0u;
  }
  s.max_value = max_value;
  s.above = above;
  if (max_value > 0) {
    if constexpr (sizeof(Pixel) == 1) { /* glibc's memchr is the vectorised first-equal search */
      s.argmax = int(static_cast<const uint8_t *>(std::memchr(row, max_value, size_t(n))) - row);
    } else {
      s.argmax = find_first(row, n, [max_value](Pixel v) { return v == max_value; });
    }
  }
  if (kFirstLast && above > 0) {
    s.first_above = find_first(row, n, [threshold](Pixel v) { return v > threshold; });
    s.last_above = find_last(row, n, [threshold](Pixel v) { return v > threshold; });
  }
  if (kMoments) {
    uint64_t m0 = 0, m1 = 0;
    for (int i = 0; i < n; ++i) {
      const Pixel v = row[i];
      const uint32_t weight = v > threshold ? uint32_t(v - threshold) : 0u;
      m0 += weight;
      m1 += uint64_t(weight) * uint32_t(i);
    }
    s.moment0 = m0;
    s.moment1 = m1;
  }
  return s;
}

/* Pass 1, reference: one line at a time, straightforward scalar code. */
template <class Pixel>
LineScan scan_line_reference(const Pixel *p, ptrdiff_t step, int lo, int hi, uint32_t threshold,
                             bool first_last, bool moments) {
  LineScan s{0, 0, 0, -1, -1, 0, 0};
  for (int i = lo; i <= hi; ++i) {
    const uint32_t v = p[ptrdiff_t(i) * step];
    if (v > s.max_value) {
      s.max_value = v;
      s.argmax = i;
    }
    if (v > threshold) {
      ++s.above;
      if (first_last) {
        if (s.first_above < 0) s.first_above = i;
        s.last_above = i;
      }
      if (moments) {
        s.moment0 += v - threshold;
        s.moment1 += uint64_t(v - threshold) * uint64_t(i);
      }
    }
  }
  return s;
}

/* ---------------------------------------------------------------------------------------------
 * Pass 2: per-line refinement around the chosen peak.
 * ------------------------------------------------------------------------------------------- */
template <class Pixel>
struct Line {
  const Pixel *p;
  ptrdiff_t step;
  int n;      /* samples in the line */
  int lo, hi; /* valid samples, inclusive (polar valid range or the whole line) */
  int operator[](int i) const { return int(p[ptrdiff_t(i) * step]); }
};

struct RefineParams {
  Method method;
  PeakPolicy policy;
  int half_window;
  int threshold; /* integer level: samples > threshold are "above" */
  int saturation;
  double min_width, max_width;
};

struct Segment {
  int begin, end; /* inclusive */
  int peak;       /* first index of the maximum inside */
  uint32_t above; /* above-threshold samples inside */
};

template <class Pixel>
int first_max_in(const Line<Pixel> &line, int a, int b) {
  int best = a;
  for (int i = a + 1; i <= b; ++i)
    if (line[i] > line[best]) best = i;
  return best;
}

/* The stripe (run of above-threshold samples, gaps < kStripeMergeDistance bridged) that contains
 * the above-threshold sample `seed`. */
template <class Pixel>
Segment segment_containing(const Line<Pixel> &line, int seed, int threshold, bool seed_is_peak) {
  Segment s{seed, seed, seed, 1};
  for (int i = seed - 1; i >= line.lo && s.begin - i <= kStripeMergeDistance; --i) {
    if (line[i] > threshold) {
      s.begin = i;
      ++s.above;
    }
  }
  for (int i = seed + 1; i <= line.hi && i - s.end <= kStripeMergeDistance; ++i) {
    if (line[i] > threshold) {
      s.end = i;
      ++s.above;
    }
  }
  /* The strongest policy's seed is the line's first maximum, hence also the segment's. */
  s.peak = seed_is_peak ? seed : first_max_in(line, s.begin, s.end);
  return s;
}

template <class Pixel>
std::vector<Segment> all_segments(const Line<Pixel> &line, int threshold) {
  std::vector<Segment> segments;
  for (int i = line.lo; i <= line.hi; ++i) {
    if (line[i] <= threshold) continue;
    Segment s = segment_containing(line, i, threshold, false);
    segments.push_back(s);
    i = s.end;
  }
  return segments;
}

/* Flags for an estimator that wants samples [a, b]: clamped at the image border, or at the end
 * of the valid (polar) range inside the image. */
template <class Pixel>
uint32_t window_flags(const Line<Pixel> &line, int a, int b) {
  uint32_t flags = 0;
  if (a < line.lo) flags |= line.lo == 0 ? laser3d::kFlagBorder : laser3d::kFlagOutside;
  if (b > line.hi) flags |= line.hi == line.n - 1 ? laser3d::kFlagBorder : laser3d::kFlagOutside;
  return flags;
}

/* Threshold-weighted centroid over [a, b] clamped to the valid samples (000 eq. 4 with the
 * threshold subtracted, 002's recommendation "a weighted average around the peak"). */
template <class Pixel>
double window_centroid(const Line<Pixel> &line, int a, int b, int threshold, int fallback) {
  a = std::max(a, line.lo);
  b = std::min(b, line.hi);
  int64_t s0 = 0, s1 = 0;
  for (int i = a; i <= b; ++i) {
    const int w = line[i] - threshold;
    if (w > 0) {
      s0 += w;
      s1 += int64_t(w) * i;
    }
  }
  return s0 > 0 ? double(s1) / double(s0) : double(fallback);
}

template <class Pixel>
double background_around(const Line<Pixel> &line, int m, int half_window) {
  /* Mean of the two samples at each end of the +-hb window: the linear interpolation of the
   * background under the peak when both ends exist, one side at a border. */
  const int hb = std::max(half_window, 4);
  const bool left = m - hb >= line.lo, right = m + hb <= line.hi;
  if (left && right)
    return 0.25 * (line[m - hb] + line[m - hb + 1] + line[m + hb - 1] + line[m + hb]);
  if (left) return 0.5 * (line[m - hb] + line[m - hb + 1]);
  if (right) return 0.5 * (line[m + hb - 1] + line[m + hb]);
  int lowest = line[line.lo];
  for (int i = line.lo + 1; i <= line.hi; ++i) lowest = std::min(lowest, line[i]);
  return lowest;
}

/* Full width at half maximum with linear interpolation of both crossings; a crossing beyond the
 * valid samples is taken at their end. */
template <class Pixel>
double full_width_half_max(const Line<Pixel> &line, int m, double half) {
  int i = m;
  while (i > line.lo && line[i - 1] >= half) --i;
  const double left =
      i > line.lo ? (i - 1) + (half - line[i - 1]) / double(line[i] - line[i - 1]) : line.lo;
  int j = m;
  while (j < line.hi && line[j + 1] >= half) ++j;
  const double right =
      j < line.hi ? j + (line[j] - half) / double(line[j] - line[j + 1]) : line.hi;
  return right - left;
}

template <class Pixel>
double three_point(const Line<Pixel> &line, int m, Method method, double background) {
  double a = line[m - 1], b = line[m], c = line[m + 1];
  double delta = 0;
  if (method == Method::Gaussian) {
    /* ln of a Gaussian is a parabola: fit it through the 3 log values (background removed;
     * values floored at 0.5 DN so the logarithm exists). */
    a = std::log(std::max(a - background, 0.5));
    b = std::log(std::max(b - background, 0.5));
    c = std::log(std::max(c - background, 0.5));
  }
  const double denominator = a - 2 * b + c;
  if (denominator < 0) delta = 0.5 * (a - c) / denominator;
  return m + std::clamp(delta, -0.5, 0.5);
}

template <class Pixel>
double blais_rioux(const Line<Pixel> &line, int m) {
  auto d = [&](int i) { return line[i - 2] + line[i - 1] - line[i + 1] - line[i + 2]; };
  const int dm = d(m);
  if (dm == 0) return m;
  if (dm < 0) { /* the peak lies right of m: crossing in [m, m+1] */
    const int d1 = d(m + 1);
    const double t = d1 > dm ? double(dm) / double(dm - d1) : 1.0;
    return m + std::clamp(t, 0.0, 1.0);
  }
  const int d0 = d(m - 1); /* crossing in [m-1, m] */
  const double t = dm > d0 ? double(d0) / double(d0 - dm) : 0.0;
  return (m - 1) + std::clamp(t, 0.0, 1.0);
}

/* Measures the stripe whose maximum is at m. false: rejected (no contrast or width gating);
 * *flags may still say why (saturated). */
template <class Pixel>
bool measure(const Line<Pixel> &line, int m, const RefineParams &p, const LineScan &scan,
             ProfileSample *out) {
  const int peak = line[m];
  const double background = background_around(line, m, p.half_window);
  const double strength = peak - background;
  const bool saturated = peak >= p.saturation;
  uint32_t flags = saturated ? laser3d::kFlagSaturated : 0u;
  out->flags = flags;
  if (!(strength > 0)) return false;

  const int h = p.half_window;
  double position;
  if (saturated) {
    /* Flat top: the centre of the plateau of saturated samples around m. */
    int a = m, b = m;
    while (a > line.lo && line[a - 1] >= p.saturation) --a;
    while (b < line.hi && line[b + 1] >= p.saturation) ++b;
    position = 0.5 * (a + b);
    flags |= window_flags(line, a - 1, b + 1);
  } else {
    switch (p.method) {
      case Method::WeightedAverage:
        position = scan.moment0 > 0 ? double(scan.moment1) / double(scan.moment0) : double(m);
        flags |= window_flags(line, m - h, m + h);
        break;
      case Method::WindowCentroid:
        position = window_centroid(line, m - h, m + h, p.threshold, m);
        flags |= window_flags(line, m - h, m + h);
        break;
      case Method::Gaussian:
      case Method::Parabolic:
        if (m - 1 >= line.lo && m + 1 <= line.hi) {
          position = three_point(line, m, p.method, background);
        } else {
          position = window_centroid(line, m - h, m + h, p.threshold, m);
          flags |= window_flags(line, m - 1, m + 1);
        }
        break;
      case Method::BlaisRioux:
      default:
        if (m - 3 >= line.lo && m + 3 <= line.hi) {
          position = blais_rioux(line, m);
        } else {
          position = window_centroid(line, m - h, m + h, p.threshold, m);
          flags |= window_flags(line, m - 3, m + 3);
        }
        break;
    }
  }
  const double width = full_width_half_max(line, m, background + 0.5 * strength);
  out->flags = flags;
  if (p.min_width > 0 && width < p.min_width) return false;
  if (p.max_width > 0 && width > p.max_width) return false;
  out->position = float(position);
  out->strength = float(strength);
  out->width = float(width);
  return true;
}

template <class Pixel>
ProfileSample refine_line(const Line<Pixel> &line, const RefineParams &p, const LineScan &scan) {
  ProfileSample sample{std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f, 0u};
  if (line.lo > line.hi || int(scan.max_value) <= p.threshold) return sample;

  Segment chosen;
  switch (p.policy) {
    case PeakPolicy::First:
      chosen = segment_containing(line, scan.first_above, p.threshold, false);
      break;
    case PeakPolicy::Last:
      chosen = segment_containing(line, scan.last_above, p.threshold, false);
      break;
    case PeakPolicy::Strongest:
    default: chosen = segment_containing(line, scan.argmax, p.threshold, true); break;
  }
  const bool ambiguous = scan.above > chosen.above;
  ProfileSample measured = sample;
  bool ok = measure(line, chosen.peak, p, scan, &measured);
  if (!ok && ambiguous) {
    /* The policy's stripe failed the gating: try the others in policy order (rare path). */
    std::vector<Segment> segments = all_segments(line, p.threshold);
    if (p.policy == PeakPolicy::Last) std::reverse(segments.begin(), segments.end());
    if (p.policy == PeakPolicy::Strongest)
      std::stable_sort(segments.begin(), segments.end(), [&](const Segment &a, const Segment &b) {
        return line[a.peak] > line[b.peak];
      });
    for (const Segment &s : segments) {
      if (s.begin == chosen.begin) continue;
      if (measure(line, s.peak, p, scan, &measured)) {
        ok = true;
        break;
      }
    }
  }
  if (!ok) {
    sample.flags = measured.flags & laser3d::kFlagSaturated; /* says why, position stays NaN */
    return sample;
  }
  if (ambiguous) measured.flags |= laser3d::kFlagAmbiguous;
  return measured;
}

template <class Pixel>
std::vector<Pixel> &threshold_scratch(std::vector<uint8_t> &s8, std::vector<uint16_t> &s16);
template <>
std::vector<uint8_t> &threshold_scratch<uint8_t>(std::vector<uint8_t> &s8,
                                                 std::vector<uint16_t> &) {
  return s8;
}
template <>
std::vector<uint16_t> &threshold_scratch<uint16_t>(std::vector<uint8_t> &,
                                                   std::vector<uint16_t> &s16) {
  return s16;
}

}  // namespace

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
  std::vector<Pixel> &values = *scratch;
  const int step_y = std::max(1, image.height / 64), step_x = std::max(1, image.width / 64);
  values.resize(size_t((image.height + step_y - 1) / step_y) *
                size_t((image.width + step_x - 1) / step_x));
  size_t count = 0;
  for (int y = step_y / 2; y < image.height; y += step_y) {
    const Pixel *row = image.row(y);
    for (int x = step_x / 2; x < image.width; x += step_x) {
      if (ranges && (y < ranges[x].first || y > ranges[x].last)) continue;
      values[count++] = row[x];
    }
  }
  if (count == 0) return full_scale<Pixel>();
  const size_t mid = count / 2;
  uint32_t median, mad;
  if constexpr (sizeof(Pixel) == 1) {
    /* 8 bit: median and MAD from a 256-bin histogram (same definition as nth_element). */
    uint32_t histogram[256] = {0}, deviations[256] = {0};
    for (size_t i = 0; i < count; ++i) ++histogram[values[i]];
    median = uint32_t(histogram_select(histogram, 256, mid));
    for (int v = 0; v < 256; ++v) deviations[std::abs(v - int(median))] += histogram[v];
    mad = uint32_t(histogram_select(deviations, 256, mid));
  } else {
    const auto begin = values.begin(), end = values.begin() + ptrdiff_t(count);
    std::nth_element(begin, begin + ptrdiff_t(mid), end);
    median = values[mid];
    for (auto it = begin; it != end; ++it)
      *it = Pixel(*it > median ? *it - median : median - *it);
    std::nth_element(begin, begin + ptrdiff_t(mid), end);
    mad = values[mid];
  }
  const double sigma = std::max(1.4826 * double(mad), 1.0);
  const double level = std::floor(double(median) + k * sigma);
  return uint32_t(std::clamp(level, 0.0, double(full_scale<Pixel>())));
}

template <class Pixel>
uint32_t PeakDetector::detect(const ImageView<Pixel> &image, const DetectorSettings &settings,
                              const ColumnRange *ranges, ProfileSample *out,
                              Implementation implementation) {
  const bool columns = settings.axis == Axis::Columns;
  if (!columns) ranges = nullptr;
  const int lines = columns ? image.width : image.height;
  const int length = columns ? image.height : image.width;
  if (lines <= 0 || length <= 0) return 0;

  const uint32_t threshold =
      settings.threshold < 0
          ? automatic_threshold(image, ranges, settings.threshold_k,
                                &threshold_scratch<Pixel>(threshold_scratch8_,
                                                          threshold_scratch16_))
          : uint32_t(std::clamp(std::floor(settings.threshold), 0.0, double(full_scale<Pixel>())));
  const Pixel level = Pixel(std::min(threshold, full_scale<Pixel>()));
  const bool first_last = settings.policy != PeakPolicy::Strongest;
  const bool moments = settings.method == Method::WeightedAverage;

  /* Valid part of every line. */
  auto valid_range = [&](int line, int *lo, int *hi) {
    *lo = 0;
    *hi = length - 1;
    if (ranges) {
      *lo = std::clamp(int(ranges[line].first), 0, length);
      *hi = std::clamp(int(ranges[line].last), -1, length - 1);
    }
  };

  scan_.resize(size_t(lines));
  if (implementation == Implementation::Reference) {
    for (int l = 0; l < lines; ++l) {
      int lo, hi;
      valid_range(l, &lo, &hi);
      const Pixel *start = columns ? image.data + l : image.row(l);
      const ptrdiff_t step = columns ? ptrdiff_t(image.stride) : 1;
      scan_[size_t(l)] = scan_line_reference(start, step, lo, hi, threshold, first_last, moments);
    }
  } else if (columns) {
    const size_t w = size_t(lines);
    std::vector<Pixel> &maxv = [&]() -> std::vector<Pixel> & {
      if constexpr (sizeof(Pixel) == 1) return max8_;
      else return max16_;
    }();
    maxv.resize(w);
    argmax_.resize(w);
    above_.resize(w);
    first_.resize(w);
    last_.resize(w);
    moment0_.resize(w);
    moment1_.resize(w);
    if (ranges) {
      range_first_.resize(w);
      range_last_.resize(w);
      for (int l = 0; l < lines; ++l) {
        int lo, hi;
        valid_range(l, &lo, &hi);
        const bool empty = lo > hi;
        range_first_[size_t(l)] = empty ? kNoIndex : uint16_t(lo);
        range_last_[size_t(l)] = empty ? 0 : uint16_t(hi);
      }
    }
    auto run = [&](auto ranges_tag, auto first_last_tag, auto moments_tag) {
      scan_columns_vectorised<Pixel, decltype(ranges_tag)::value, decltype(first_last_tag)::value,
                              decltype(moments_tag)::value>(
          image, level, range_first_.data(), range_last_.data(), maxv.data(), argmax_.data(),
          above_.data(), first_.data(), last_.data(), moment0_.data(), moment1_.data());
    };
    using T = std::true_type;
    using F = std::false_type;
    if (ranges) {
      if (first_last) moments ? run(T{}, T{}, T{}) : run(T{}, T{}, F{});
      else moments ? run(T{}, F{}, T{}) : run(T{}, F{}, F{});
    } else {
      if (first_last) moments ? run(F{}, T{}, T{}) : run(F{}, T{}, F{});
      else moments ? run(F{}, F{}, T{}) : run(F{}, F{}, F{});
    }
    for (size_t l = 0; l < w; ++l) {
      LineScan &s = scan_[l];
      s.max_value = maxv[l];
      s.argmax = argmax_[l];
      s.above = above_[l];
      s.first_above = first_last && first_[l] != kNoIndex ? first_[l] : -1;
      s.last_above = first_last && last_[l] != kNoIndex ? last_[l] : -1;
      s.moment0 = moments ? moment0_[l] : 0;
      s.moment1 = moments ? moment1_[l] : 0;
    }
  } else {
    for (int l = 0; l < lines; ++l) {
      const Pixel *row = image.row(l);
      LineScan &s = scan_[size_t(l)];
      if (first_last) {
        s = moments ? scan_row_vectorised<Pixel, true, true>(row, length, level)
                    : scan_row_vectorised<Pixel, true, false>(row, length, level);
      } else {
        s = moments ? scan_row_vectorised<Pixel, false, true>(row, length, level)
                    : scan_row_vectorised<Pixel, false, false>(row, length, level);
      }
    }
  }

  RefineParams params;
  params.method = settings.method;
  params.policy = settings.policy;
  params.half_window = std::max(1, settings.half_window);
  params.threshold = int(threshold);
  params.saturation = settings.saturation > 0
                          ? int(std::min(uint32_t(settings.saturation), full_scale<Pixel>()))
                          : int(full_scale<Pixel>());
  params.min_width = settings.min_width;
  params.max_width = settings.max_width;
  for (int l = 0; l < lines; ++l) {
    Line<Pixel> line;
    line.p = columns ? image.data + l : image.row(l);
    line.step = columns ? ptrdiff_t(image.stride) : 1;
    line.n = length;
    valid_range(l, &line.lo, &line.hi);
    out[l] = refine_line(line, params, scan_[size_t(l)]);
  }
  fill_gaps(out, lines, settings.max_gap, settings.wrap);
  return threshold;
}

/* ------------------------------------------------------------------------------------------ */

void fill_gaps(ProfileSample *samples, int count, int max_gap, bool wrap) {
  if (max_gap <= 0 || count < 3) return;
  auto measured = [&](int i) { return std::isfinite(samples[i].position); };
  auto fill = [&](int from, int to, int run) { /* from, to measured; `run` samples between */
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

template <class Pixel>
void blur_along_axis(const ImageView<Pixel> &in, Axis axis, const GaussianKernel &kernel,
                     Pixel *out, std::vector<uint32_t> *scratch) {
  const int w = in.width, h = in.height, r = kernel.radius;
  const uint32_t *weights = kernel.weights.data();
  if (axis == Axis::Columns) {
    scratch->resize(size_t(w));
    uint32_t *__restrict acc = scratch->data();
    for (int y = 0; y < h; ++y) {
      std::fill(acc, acc + w, 0u);
      for (int k = -r; k <= r; ++k) {
        const Pixel *__restrict src = in.row(std::clamp(y + k, 0, h - 1));
        const uint32_t weight = weights[k + r];
        for (int x = 0; x < w; ++x) acc[x] += weight * src[x];
      }
      Pixel *__restrict dst = out + size_t(y) * size_t(w);
      for (int x = 0; x < w; ++x) dst[x] = Pixel((acc[x] + 8192u) >> 14);
    }
    return;
  }
  scratch->resize(size_t(w + 2 * r) + size_t(w));
  uint32_t *__restrict padded = scratch->data();
  uint32_t *__restrict acc = scratch->data() + w + 2 * r;
  for (int y = 0; y < h; ++y) {
    const Pixel *src = in.row(y);
    for (int x = -r; x < w + r; ++x) padded[x + r] = src[std::clamp(x, 0, w - 1)];
    std::fill(acc, acc + w, 0u);
    for (int k = 0; k <= 2 * r; ++k) {
      const uint32_t weight = weights[k];
      const uint32_t *__restrict tap = padded + k;
      for (int x = 0; x < w; ++x) acc[x] += weight * tap[x];
    }
    Pixel *__restrict dst = out + size_t(y) * size_t(w);
    for (int x = 0; x < w; ++x) dst[x] = Pixel((acc[x] + 8192u) >> 14);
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
  template uint32_t PeakDetector::detect<Pixel>(const ImageView<Pixel> &,                      \
                                                const DetectorSettings &, const ColumnRange *, \
                                                ProfileSample *, Implementation);              \
  template void subtract_background<Pixel>(const ImageView<Pixel> &, const ImageView<Pixel> &, \
                                           Pixel *);                                           \
  template void blur_along_axis<Pixel>(const ImageView<Pixel> &, Axis, const GaussianKernel &, \
                                       Pixel *, std::vector<uint32_t> *);                      \
  template uint64_t frame_sum<Pixel>(const ImageView<Pixel> &);

LASERPEAK_INSTANTIATE(uint8_t)
LASERPEAK_INSTANTIATE(uint16_t)

}  // namespace laserpeak
