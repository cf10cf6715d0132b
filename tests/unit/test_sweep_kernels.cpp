// SPDX-License-Identifier: LGPL-2.1-or-later
/* multiviewstereo's sweep kernels (ext/multiviewstereo/sweep_kernels.h), every build of them
 * this CPU runs (portable: SSE2 on x86-64, NEON on aarch64, scalar VFP on armhf; AVX2 + FMA on
 * x86-64 when the CPU has it), against plain scalar references written here from the kernels'
 * specification, on random data: the bilinear warp with its product / squared difference, the
 * box sum, and the best-K combination with the best-plane tracking (exactly: it only compares,
 * selects and sums in a fixed order). The unit suite also runs under qemu-user in the arm64 and
 * armhf builds (cross/run.sh); tests/cross/test_x86_golden.cpp checks that those builds give
 * x86-64's results. */
#include "plane_sweep.h"
#include "sweep_cases.h"
#include "sweep_kernels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace multiviewstereo;

namespace {

/* Every kernel build this CPU can run. */
std::vector<const KernelTable *> kernel_tables() {
  std::vector<const KernelTable *> tables{&portable_kernels()};
#if MULTIVIEWSTEREO_HAVE_AVX2
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) tables.push_back(&avx2_kernels());
#endif
  return tables;
}

/* At most a few failures printed per check (a wrong kernel would print thousands). */
struct Checker {
  const char *kernel;
  int failures = 0;
  void operator()(bool ok, const char *what, double got, double want) {
    if (!ok && failures++ < 5) ADD_FAILURE() << kernel << " " << what << ": got " << got << ", want " << want;
  }
};

bool close(double a, double b, double tolerance) { return std::abs(a - b) <= tolerance * (1 + std::abs(b)); }

void test_warp(const KernelTable &k, std::mt19937 &rng, Checker &check) {
  std::uniform_real_distribution<float> value(-2, 2), frac(0, 1);
  laser3d::test::WarpCase w([&] { return value(rng); }, [&] { return frac(rng); });
  const int rows = w.rows, sw = w.source_width;
  const std::vector<float> &source = w.source, &reference = w.reference, &terms = w.terms;
  const std::vector<float> &row_frac = w.row_frac, &col_frac = w.col_frac;
  const std::vector<int32_t> &row_index = w.row_index;
  for (int sq = 0; sq < 2; ++sq) {
    (sq ? k.warp_sqdiff : k.warp_product)(w.job());
    for (int i = 0; i < rows; ++i)
      for (const ColumnRun &run : w.runs)
        for (int c = run.begin; c < run.end; ++c) {
          const float *s0 = &source[size_t(row_index[size_t(i)]) * sw + size_t(c + run.offset)];
          const float *s1 = s0 + sw;
          const double wx = col_frac[size_t(c)], wy = row_frac[size_t(i)];
          const double v = (1 - wy) * ((1 - wx) * s0[0] + wx * s0[1]) + wy * ((1 - wx) * s1[0] + wx * s1[1]);
          const double r = reference[size_t(i) * w.reference_stride() + size_t(c)];
          const double want = sq ? (r - v) * (r - v) : r * v;
          const float got = terms[size_t(i) * w.terms_stride() + size_t(c)];
          check(close(got, want, 1e-5), sq ? "warp_sqdiff" : "warp_product", got, want);
        }
  }
}

void test_box(const KernelTable &k, std::mt19937 &rng, Checker &check) {
  std::uniform_real_distribution<float> value(-1, 1);
  for (int r : {1, 3, 4, 7}) {
    const int th = 20, tw = 48, cols = tw + 2 * r, rows = th + 2 * r;
    const size_t stride = size_t(cols + 2 * kPad);
    std::vector<float> terms(size_t(rows) * stride), out(size_t(th) * tw), scratch(3 * size_t(cols + kPad));
    for (float &v : terms) v = value(rng);
    const float scale = 1.f / float((2 * r + 1) * (2 * r + 1));
    k.box_sum(terms.data(), stride, th, tw, r, scale, out.data(), scratch.data());
    for (int o = 0; o < th; ++o)
      for (int c = 0; c < tw; ++c) {
        double sum = 0;
        for (int dy = 0; dy <= 2 * r; ++dy)
          for (int dx = 0; dx <= 2 * r; ++dx) sum += terms[size_t(o + dy) * stride + size_t(c + dx)];
        check(close(out[size_t(o) * tw + size_t(c)], sum * scale, 1e-4), "box_sum", out[size_t(o) * tw + size_t(c)],
              sum * scale);
      }
  }
}

/* The tracking of plane_sweep.h, pixel by pixel. */
struct Track {
  float best = kNoScore, second = kNoScore, plane = kNoScore, before = kNoScore, after = kNoScore, last = kNoScore,
        last2 = kNoScore, kth = kNoScore, last_kth = kNoScore;
  void update(float s, float k, float p) {
    const float rising = last > last2 ? last : kNoScore;
    const float m = last >= s ? rising : kNoScore;
    if (m > best) {
      before = last2;
      after = s;
      plane = p - 1;
      kth = last_kth;
    }
    second = std::max(second, std::min(m, best));
    best = std::max(best, m);
    last2 = last;
    last = s;
    last_kth = k;
  }
};

void test_combine(const KernelTable &k, std::mt19937 &rng, Checker &check) {
  std::uniform_real_distribution<float> value(-1, 1);
  const int th = 6, tw = 32, m = 4, kk = 3, planes = 9;
  const size_t n = size_t(th) * tw;
  std::vector<float> scores(size_t(m) * n), sort_rows(size_t(m) * tw), combined(tw);
  const TrackBuffers track(n);
  const TrackState &ts = track.state();
  std::vector<float *> views(m), sorted(m);
  for (int j = 0; j < m; ++j) {
    views[size_t(j)] = scores.data() + size_t(j) * n;
    sorted[size_t(j)] = sort_rows.data() + size_t(j) * tw;
  }
  std::vector<Track> reference(n);
  std::vector<int32_t> first(size_t(m) * th), last(size_t(m) * th);
  int from = 0;
  for (int p = 0; p < planes; ++p) {
    for (float &v : scores) v = value(rng);
    for (int j = 0; j < m; ++j)
      for (int o = 0; o < th; ++o) {
        first[size_t(j) * th + size_t(o)] = (j * 3 + o + p) % 9;
        last[size_t(j) * th + size_t(o)] = tw - 1 - (j + 2 * o + p) % 7;
      }
    for (int o = 0; o < th; ++o)
      for (int c = 0; c < tw; ++c) {
        std::vector<float> v;
        for (int j = 0; j < m; ++j) {
          const bool in = c >= first[size_t(j) * th + size_t(o)] && c <= last[size_t(j) * th + size_t(o)];
          v.push_back(in ? views[size_t(j)][size_t(o) * tw + size_t(c)] : kNoScore);
        }
        std::sort(v.begin(), v.end(), [](float a, float b) { return a > b; });
        float sum = v[0];
        for (int j = 1; j < kk; ++j) sum += v[size_t(j)];
        reference[size_t(o) * tw + size_t(c)].update(sum * (1.f / float(kk)), v[size_t(kk - 1)], float(p));
      }
    k.combine_track(views.data(), m, kk, first.data(), last.data(), th, tw, float(p), ts, from, sorted.data(),
                    combined.data());
    from = 1 - from;
  }
  for (size_t i = 0; i < n; ++i) {
    const Track &r = reference[i];
    check(ts.best[i] == r.best, "track best", ts.best[i], r.best);
    check(ts.second[i] == r.second, "track second", ts.second[i], r.second);
    check(ts.best_plane[from][i] == r.plane, "track plane", ts.best_plane[from][i], r.plane);
    check(ts.before[from][i] == r.before, "track before", ts.before[from][i], r.before);
    check(ts.after[from][i] == r.after, "track after", ts.after[from][i], r.after);
    check(ts.best_kth[from][i] == r.kth, "track k-th view", ts.best_kth[from][i], r.kth);
  }
}

}  // namespace

TEST(SweepKernels, WarpMatchesTheBilinearReference) {
  for (const KernelTable *k : kernel_tables()) {
    std::mt19937 rng(7);
    Checker check{k->name};
    test_warp(*k, rng, check);
    EXPECT_EQ(check.failures, 0) << k->name;
  }
}

TEST(SweepKernels, BoxSumMatchesTheDirectSum) {
  for (const KernelTable *k : kernel_tables()) {
    std::mt19937 rng(8);
    Checker check{k->name};
    test_box(*k, rng, check);
    EXPECT_EQ(check.failures, 0) << k->name;
  }
}

TEST(SweepKernels, CombineAndTrackMatchTheScalarTracking) {
  for (const KernelTable *k : kernel_tables()) {
    std::mt19937 rng(9);
    Checker check{k->name};
    test_combine(*k, rng, check);
    EXPECT_EQ(check.failures, 0) << k->name;
  }
}
