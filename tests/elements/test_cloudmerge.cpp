// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* cloudmerge: two cameras' clouds of one laser line with an overlap are merged; the documented
 * guarantees are checked point by point: no two points of different inputs closer than the
 * tolerance, the stronger input keeps the overlap at full density, nothing outside the overlap
 * is lost, organized slots in pad order, time steps paired by PTS, refusals. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <sys/resource.h>

#include "test_util.h"

using namespace laser3d;

namespace {

double surface(double x) { return 20.0 + 8.0 * std::sin(x / 15.0); }

/* n samples along x from x0 with spacing dx on the line y = y0. */
GstBuffer *line_cloud(double x0, double dx, int n, double y0, float strength, uint32_t seed,
                      GstClockTime pts) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.02);
  GstBuffer *b = new_cloud_buffer(n);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < n; ++i) {
      const double x = x0 + i * dx;
      v[size_t(i)] = CloudPoint{float(x), float(y0), float(surface(x) + noise(rng)), strength,
                                uint32_t(i % 2)};
    }
  }
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 30;
  return b;
}

using Collected = laser3d::test::CollectedSamples;

const char *kOrganizedCaps = "application/x-point-cloud,version=1,organized=true,frame=scan";

std::string merge_pipeline(const std::string &props, int n_a, int n_b, bool organized = true) {
  const std::string caps_a = organized ? std::string(kOrganizedCaps) + ",points=" + std::to_string(n_a)
                                       : "application/x-point-cloud,version=1,organized=false,frame=scan";
  const std::string caps_b = organized ? std::string(kOrganizedCaps) + ",points=" + std::to_string(n_b)
                                       : caps_a;
  return "cloudmerge name=merge " + props +
         " ! appsink name=out emit-signals=true sync=false "
         "appsrc name=a format=time caps=\"" + caps_a + "\" ! merge.sink_0 "
         "appsrc name=b format=time caps=\"" + caps_b + "\" ! merge.sink_1";
}

void connect_sink(GstElement *pipeline, Collected *c) { laser3d::test::collect_samples(pipeline, "out", c); }

}  // namespace

TEST(CloudMerge, OverlapKeepsTheStrongerCameraWithoutDuplicates) {
  /* A: x in [-50, 20], spacing 0.3 mm, strength 100; B: x in [-20.07, 50], strength 150 */
  const int n_a = 234, n_b = 234;
  Collected out;
  auto r = test::run_pipeline(merge_pipeline("tolerance=1.0", n_a, n_b), 20, [&](GstElement *p) {
    connect_sink(p, &out);
    gst_element_set_state(p, GST_STATE_PAUSED);
    test::appsrc_push(p, "a", line_cloud(-50.0, 0.3, n_a, -4.0, 100, 1, GST_SECOND));
    test::appsrc_push(p, "b", line_cloud(-20.07, 0.3, n_b, -4.0, 150, 2, GST_SECOND));
    test::appsrc_eos(p, "a");
    test::appsrc_eos(p, "b");
  });
  ASSERT_TRUE(r.eos) << r.error_text;
  ASSERT_EQ(out.buffers.size(), 1u);
  EXPECT_NE(out.caps.find("points=(int)468"), std::string::npos) << out.caps;
  EXPECT_NE(out.caps.find("organized=(boolean)true"), std::string::npos) << out.caps;
  GstBuffer *b = out.buffers[0];
  EXPECT_EQ(GST_BUFFER_PTS(b), GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DURATION(b), GST_SECOND / 30);
  CloudView v(b, GST_MAP_READ);
  ASSERT_EQ(v.size(), size_t(n_a + n_b));
  /* no two points of different inputs closer than the tolerance */
  double closest = 1e9;
  for (int i = 0; i < n_a; ++i)
    for (int j = n_a; j < n_a + n_b; ++j) {
      if (std::isnan(v[size_t(i)].x) || std::isnan(v[size_t(j)].x)) continue;
      const double d = std::hypot(v[size_t(i)].x - v[size_t(j)].x, v[size_t(i)].z - v[size_t(j)].z);
      closest = std::min(closest, d);
    }
  EXPECT_GE(closest, 1.0);
  /* slots in pad order; B (stronger) keeps the overlap, A keeps what only it sees */
  int a_kept = 0, b_kept = 0, a_in_overlap = 0;
  for (int i = 0; i < n_a; ++i) {
    const double x = -50.0 + i * 0.3;
    if (std::isnan(v[size_t(i)].x)) {
      EXPECT_GT(x, -21.5) << "A's own part is never removed";
      continue;
    }
    EXPECT_NEAR(v[size_t(i)].x, x, 1e-4) << "slot " << i << " is A's sample " << i;
    EXPECT_EQ(v[size_t(i)].flags, uint32_t(i % 2)) << "flags kept";
    ++a_kept;
    if (x > -17 && x < 19) ++a_in_overlap;
  }
  for (int j = 0; j < n_b; ++j) {
    const CloudPoint &p = v[size_t(n_a + j)];
    const double x = -20.07 + j * 0.3;
    /* B is stronger: it keeps all its samples, except within the ownership neighbourhood
     * (2 voxels, plus a voxel of border conflicts) of the end of its coverage, where A
     * dominates the 5x5x5 voxel sums */
    if (x > -20.07 + 3.5) {
      EXPECT_FALSE(std::isnan(p.x)) << "sample " << j;
    }
    if (!std::isnan(p.x)) {
      EXPECT_NEAR(p.x, x, 1e-4);
      ++b_kept;
    }
  }
  EXPECT_EQ(a_in_overlap, 0);
  EXPECT_GE(b_kept, n_b - 12);
  /* A keeps what only it sees (x < -20.07, 100 samples) but the last few before B's kept
   * points (pass 2), and at most the first 3 mm of the overlap */
  EXPECT_GE(a_kept, 95);
  EXPECT_LE(a_kept, 110);
}

TEST(CloudMerge, EqualStrengthSplitsTheOverlapAndStillNoDuplicates) {
  /* same strength: the voxels go to the lower pad, border conflicts are resolved; whatever the
   * split, the guarantee holds and the overlap stays fully covered */
  const int n = 200;
  Collected out;
  auto r = test::run_pipeline(merge_pipeline("tolerance=0.8", n, n), 20, [&](GstElement *p) {
    connect_sink(p, &out);
    gst_element_set_state(p, GST_STATE_PAUSED);
    test::appsrc_push(p, "a", line_cloud(-40.0, 0.25, n, 3.0, 120, 3, 0));
    test::appsrc_push(p, "b", line_cloud(-30.11, 0.25, n, 3.0, 120, 4, 0));
    test::appsrc_eos(p, "a");
    test::appsrc_eos(p, "b");
  });
  ASSERT_TRUE(r.eos) << r.error_text;
  ASSERT_EQ(out.buffers.size(), 1u);
  CloudView v(out.buffers[0], GST_MAP_READ);
  std::vector<std::pair<double, int>> kept; /* x, input */
  for (int i = 0; i < 2 * n; ++i)
    if (!std::isnan(v[size_t(i)].x)) kept.push_back({v[size_t(i)].x, i < n ? 0 : 1});
  std::sort(kept.begin(), kept.end());
  for (size_t i = 0; i + 1 < kept.size(); ++i) {
    for (size_t j = i + 1; j < kept.size() && kept[j].first - kept[i].first < 0.8; ++j)
      if (kept[i].second != kept[j].second) {
        ADD_FAILURE() << "inputs " << kept[i].second << " and " << kept[j].second
                      << " both kept points at x " << kept[i].first << " and " << kept[j].first;
      }
    /* no hole wider than twice the tolerance plus a sample spacing (the seam: the owner's
     * last voxel and the border conflicts) */
    EXPECT_LT(kept[i + 1].first - kept[i].first, 2 * 0.8 + 0.25 + 1e-3);
  }
  EXPECT_NEAR(kept.front().first, -40.0, 1e-4);
  EXPECT_NEAR(kept.back().first, -30.11 + (n - 1) * 0.25, 1e-4);
}

TEST(CloudMerge, TimeStepsArePairedByTimestamp) {
  /* B misses the second frame: that step holds A only, the others both */
  const int n = 50;
  const GstClockTime frame = GST_SECOND / 30;
  Collected out;
  auto r = test::run_pipeline(merge_pipeline("", n, n), 20, [&](GstElement *p) {
    connect_sink(p, &out);
    gst_element_set_state(p, GST_STATE_PAUSED);
    for (int k = 0; k < 3; ++k) {
      test::appsrc_push(p, "a", line_cloud(-100.0, 0.3, n, -k * 2.0, 100, 5, k * frame));
      if (k != 1)
        test::appsrc_push(p, "b", line_cloud(100.0, 0.3, n, -k * 2.0, 100, 6,
                                             k * frame + GST_MSECOND));
    }
    test::appsrc_eos(p, "a");
    test::appsrc_eos(p, "b");
  });
  ASSERT_TRUE(r.eos) << r.error_text;
  ASSERT_EQ(out.buffers.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    GstBuffer *b = out.buffers[size_t(k)];
    EXPECT_EQ(GST_BUFFER_PTS(b), k * frame) << "the earliest PTS of the step";
    CloudView v(b, GST_MAP_READ);
    int a = 0, bb = 0;
    for (int i = 0; i < 2 * n; ++i)
      if (!std::isnan(v[size_t(i)].x)) {
        (i < n ? a : bb)++;
        EXPECT_NEAR(v[size_t(i)].y, -k * 2.0, 1e-5) << "step " << k;
      }
    EXPECT_EQ(a, n);
    EXPECT_EQ(bb, k == 1 ? 0 : n) << "step " << k;
  }
}

TEST(CloudMerge, UnorganizedAndNoTolerance) {
  const int n = 100;
  for (double tolerance : {0.0, 1.0}) {
    Collected out;
    auto r = test::run_pipeline(
        merge_pipeline("tolerance=" + std::to_string(tolerance), n, n, false), 20,
        [&](GstElement *p) {
          connect_sink(p, &out);
          gst_element_set_state(p, GST_STATE_PAUSED);
          test::appsrc_push(p, "a", line_cloud(0.0, 0.3, n, 0, 100, 7, 0));
          test::appsrc_push(p, "b", line_cloud(0.11, 0.3, n, 0, 90, 8, 0));
          test::appsrc_eos(p, "a");
          test::appsrc_eos(p, "b");
        });
    ASSERT_TRUE(r.eos) << r.error_text;
    ASSERT_EQ(out.buffers.size(), 1u);
    EXPECT_NE(out.caps.find("organized=(boolean)false"), std::string::npos);
    CloudView v(out.buffers[0], GST_MAP_READ);
    /* tolerance 0 keeps all; otherwise A (stronger, fully overlapping B) wins everything */
    EXPECT_EQ(v.size(), tolerance == 0 ? size_t(2 * n) : size_t(n)) << tolerance;
    for (const CloudPoint &p : v) EXPECT_FALSE(std::isnan(p.x));
  }
}

TEST(CloudMerge, CameraFrameIsRefused) {
  auto r = test::run_pipeline(
      "cloudmerge name=merge ! fakesink appsrc name=a format=time caps=\"application/"
      "x-point-cloud,version=1,organized=true,points=4,frame=camera\" ! merge.sink_0",
      20, [&](GstElement *p) {
        gst_element_set_state(p, GST_STATE_PAUSED);
        test::appsrc_push(p, "a", new_cloud_buffer(4));
        test::appsrc_eos(p, "a");
      });
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("scan frame"), std::string::npos) << r.error_text;
}

/* Issue 18 item 3: co-located points cost linear time and memory (the pair list made 8000
 * identical points per input take 5.4 s and 1 GB; 262144 ended in std::terminate). Two inputs
 * of 131072 identical points each: the stronger-or-lower pad keeps all of its own, the other
 * loses every one. The bounds are generous (the old code would need ~10^10 pair tests and
 * 128 GB); they only catch a return of the quadratic. */
TEST(CloudMerge, ManyIdenticalPointsInBoundedTimeAndMemory) {
  const int n = 131072;
  auto identical = [&](float strength) {
    GstBuffer *b = new_cloud_buffer(n);
    {
      CloudView v(b, GST_MAP_WRITE);
      for (int i = 0; i < n; ++i) v[size_t(i)] = CloudPoint{12.5f, -3.0f, 40.0f, strength, 0};
    }
    GST_BUFFER_PTS(b) = 0;
    GST_BUFFER_DURATION(b) = GST_SECOND / 30;
    return b;
  };
  struct rusage before {};
  getrusage(RUSAGE_SELF, &before);
  const gint64 start = g_get_monotonic_time();
  Collected out;
  auto r = test::run_pipeline(merge_pipeline("tolerance=0.5", n, n), 120, [&](GstElement *p) {
    connect_sink(p, &out);
    gst_element_set_state(p, GST_STATE_PAUSED);
    test::appsrc_push(p, "a", identical(100));
    test::appsrc_push(p, "b", identical(110)); /* not 1.25 x stronger: the lower pad wins */
    test::appsrc_eos(p, "a");
    test::appsrc_eos(p, "b");
  });
  const double seconds = double(g_get_monotonic_time() - start) / 1e6;
  struct rusage after {};
  getrusage(RUSAGE_SELF, &after);
  ASSERT_TRUE(r.eos) << r.error_text;
  ASSERT_EQ(out.buffers.size(), 1u);
  CloudView v(out.buffers[0], GST_MAP_READ);
  ASSERT_EQ(v.size(), size_t(2 * n));
  size_t kept_a = 0, kept_b = 0;
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isnan(v[i].x)) (i < size_t(n) ? kept_a : kept_b)++;
  EXPECT_EQ(kept_a, size_t(n));
  EXPECT_EQ(kept_b, 0u);
  EXPECT_LT(seconds, 30.0);
  /* ru_maxrss in KiB: the inputs and output are 3 x 5 MiB; allow 256 MiB more in all */
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 256 * 1024L);
}
