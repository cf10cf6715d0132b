// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-heightmap
 *
 * Resamples the point clouds of a scan (frame=scan, e.g. from linetriangulate or cloudmerge)
 * onto a regular grid seen from above and outputs it as a 16-bit range image, the way
 * industrial laser profilers deliver their scans (z = z-offset + value x z-scale mm, 0 = no data).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -e laserscenesrc scene=conveyor conveyor-preset=bottle speed=20 \
 *     num-buffers=160 ! laserpeak axis=columns ! \
 *     linetriangulate calibration-file=calib/line-plane-left.yaml \
 *     camera-file=pipelines/calib/conveyor-camera-640x480.yaml speed=20 ! \
 *     heightmap pixel-size=0.5 x-min=-60 x-max=60 y-min=-110 y-max=10 location=bottle.yaml ! \
 *     pngenc ! filesink location=bottle.png
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/heightmap.md (the one
 * documentation source; gst-inspect-1.0 heightmap gives the one-line property summaries).
 */
#include "gstheightmap.h"

#include <laser3d/calibration/false_colour.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/line_scan.h>
#include <laser3d/gst/media.h>


#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_height_map_debug);
#define GST_CAT_DEFAULT gst_height_map_debug

using namespace laser3d;

namespace {

enum class Reduce { Mean, Max, Min };

/* The automatic snapshot interval of a live scan, s of stream time. A snapshot turns the whole
 * grid into the map, so it is also spaced to at least kSnapshotCostFactor x its own last
 * duration: snapshots take at most 1/20 of the streaming thread however large the grid grows. */
constexpr double kLiveSnapshotInterval = 10.0;
constexpr double kSnapshotCostFactor = 20.0;

/* Grids larger than this are refused (memory: 14 bytes per cell while accumulating). */
constexpr int64_t kMaxCells = int64_t(1) << 24;

struct Settings {
  double pixel_mm = 0.5;
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0; /* min >= max: automatic */
  double z_offset = -10, z_scale = 0.01;
  Reduce reduce = Reduce::Mean;
  double max_edge = 0; /* 0: automatic */
  double emit_interval_s = 0;
  double snapshot_interval_s = -1; /* < 0: automatic (kLiveSnapshotInterval when live, else 0) */
  int fill_holes = 2;
  std::string location;
  std::string image_location;
  std::string preview_location;
  bool automatic_x() const { return !(x_min < x_max); }
  bool automatic_y() const { return !(y_min < y_max); }
};

struct Point {
  float x, y, z;
  bool valid() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }
};

/* Accumulates triangles and points into the cells of a grid. */
class Accumulator {
 public:
  void reset(const HeightMapGrid &grid, Reduce reduce) {
    grid_ = grid;
    reduce_ = reduce;
    const size_t cells = size_t(grid.width) * size_t(grid.height);
    surface_.assign(cells, 0.0f);
    surface_count_.assign(cells, 0);
    splat_.assign(cells, 0.0f);
    splat_count_.assign(cells, 0);
  }
  const HeightMapGrid &grid() const { return grid_; }

  /* The same accumulation on another grid of the same pixel lattice (a larger one as a scan
   * with automatic extents grows, or the window of the data's extent): every cell the two grids
   * share keeps its sums and counts, new cells are empty. */
  Accumulator regridded(const HeightMapGrid &grid) const {
    Accumulator out;
    out.reset(grid, reduce_);
    /* cell (r, c) of `grid` is cell (r + dr, c + dc) here; whole cells by construction */
    const long dc = std::lround((grid.x_first_mm - grid_.x_first_mm) / grid_.pixel_mm);
    const long dr = std::lround((grid_.y_first_mm - grid.y_first_mm) / grid_.pixel_mm);
    const long c0 = std::max(0L, -dc), c1 = std::min(long(grid.width), long(grid_.width) - dc);
    const long r0 = std::max(0L, -dr), r1 = std::min(long(grid.height), long(grid_.height) - dr);
    for (long r = r0; r < r1; ++r) {
      for (long c = c0; c < c1; ++c) {
        const size_t to = size_t(r) * size_t(grid.width) + size_t(c);
        const size_t from = size_t(r + dr) * size_t(grid_.width) + size_t(c + dc);
        out.surface_[to] = surface_[from];
        out.surface_count_[to] = surface_count_[from];
        out.splat_[to] = splat_[from];
        out.splat_count_[to] = splat_count_[from];
      }
    }
    return out;
  }

  /* A point that belongs to no filled triangle: it fills its cell where no triangle does. */
  void add_point(const Point &p) {
    const long i = cell_of(p);
    if (i >= 0) merge(splat_, splat_count_, size_t(i), p.z);
  }

  void add_triangle(const Point &a, const Point &b, const Point &c) {
    /* grid coordinates: cell centres at integers */
    const double ax = grid_.column_of_x(a.x), ay = grid_.row_of_y(a.y);
    const double bx = grid_.column_of_x(b.x), by = grid_.row_of_y(b.y);
    const double cx = grid_.column_of_x(c.x), cy = grid_.row_of_y(c.y);
    const double area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    if (std::abs(area) < 1e-12) return;
    const long c0 = std::max(0L, long(std::ceil(std::min({ax, bx, cx}))));
    const long c1 = std::min(long(grid_.width) - 1, long(std::floor(std::max({ax, bx, cx}))));
    const long r0 = std::max(0L, long(std::ceil(std::min({ay, by, cy}))));
    const long r1 = std::min(long(grid_.height) - 1, long(std::floor(std::max({ay, by, cy}))));
    const double inv = 1.0 / area, eps = -1e-9;
    for (long r = r0; r <= r1; ++r) {
      for (long col = c0; col <= c1; ++col) {
        const double px = double(col), py = double(r);
        /* barycentric weights of a and b (c = 1 - wa - wb) */
        const double wa = ((bx - px) * (cy - py) - (cx - px) * (by - py)) * inv;
        const double wb = ((cx - px) * (ay - py) - (ax - px) * (cy - py)) * inv;
        const double wc = 1.0 - wa - wb;
        if (wa < eps || wb < eps || wc < eps) continue;
        const float z = float(wa * a.z + wb * b.z + wc * c.z);
        merge(surface_, surface_count_, size_t(r) * size_t(grid_.width) + size_t(col), z);
      }
    }
  }

  /* Counts per cell, with `pending` points splatted on top (without changing the
   * accumulator) and holes of up to `fill` cells filled; the number of cells with data in
   * *filled. */
  std::vector<uint16_t> values(const std::vector<Point> &pending, int fill, size_t *filled) const {
    std::vector<float> splat = splat_;
    std::vector<uint32_t> splat_count = splat_count_;
    for (const Point &p : pending) {
      const long i = cell_of(p);
      if (i >= 0) merge(splat, splat_count, size_t(i), p.z);
    }
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<float> z(surface_.size(), nan);
    for (size_t i = 0; i < z.size(); ++i) {
      if (surface_count_[i] > 0)
        z[i] = reduce_ == Reduce::Mean ? surface_[i] / float(surface_count_[i]) : surface_[i];
      else if (splat_count[i] > 0)
        z[i] = reduce_ == Reduce::Mean ? splat[i] / float(splat_count[i]) : splat[i];
    }
    if (fill > 0) fill_holes(z, fill);
    std::vector<uint16_t> out(z.size(), 0);
    size_t n = 0;
    for (size_t i = 0; i < z.size(); ++i) {
      if (std::isnan(z[i])) continue;
      out[i] = grid_.value_of_z(z[i]);
      ++n;
    }
    if (filled) *filled = n;
    return out;
  }

 private:
  /* Holes of at most `fill` cells between two cells with data, in a row or a column, are filled
   * by linear interpolation when the two heights differ by at most twice the run's length in
   * pixels (slopes up to about 63 deg; steps such as a block's wall are not bridged); a cell
   * filled both ways takes the mean. One pass over the unfilled map. */
  void fill_holes(std::vector<float> &z, int fill) const {
    const int w = grid_.width, h = grid_.height;
    const float pixel = float(grid_.pixel_mm);
    std::vector<float> sum(z.size(), 0.0f);
    std::vector<uint8_t> count(z.size(), 0);
    auto scan = [&](int lines, int length, auto index) {
      for (int line = 0; line < lines; ++line) {
        int last = -1;
        for (int i = 0; i < length; ++i) {
          const float v = z[index(line, i)];
          if (std::isnan(v)) continue;
          const int gap = i - last - 1;
          if (last >= 0 && gap > 0 && gap <= fill) {
            const float a = z[index(line, last)];
            if (std::abs(v - a) <= 2.0f * pixel * float(gap + 1))
              for (int k = 1; k <= gap; ++k) {
                const size_t j = index(line, last + k);
                sum[j] += a + (v - a) * float(k) / float(gap + 1);
                count[j]++;
              }
          }
          last = i;
        }
      }
    };
    scan(h, w, [w](int r, int c) { return size_t(r) * size_t(w) + size_t(c); });
    scan(w, h, [w](int c, int r) { return size_t(r) * size_t(w) + size_t(c); });
    for (size_t i = 0; i < z.size(); ++i)
      if (count[i]) z[i] = sum[i] / float(count[i]);
  }

  long cell_of(const Point &p) const {
    const long c = std::lround(grid_.column_of_x(p.x)), r = std::lround(grid_.row_of_y(p.y));
    if (c < 0 || r < 0 || c >= grid_.width || r >= grid_.height) return -1;
    return r * long(grid_.width) + c;
  }
  void merge(std::vector<float> &acc, std::vector<uint32_t> &count, size_t i, float z) const {
    if (reduce_ == Reduce::Mean) {
      acc[i] += z;
    } else if (count[i] == 0) {
      acc[i] = z;
    } else {
      acc[i] = reduce_ == Reduce::Max ? std::max(acc[i], z) : std::min(acc[i], z);
    }
    count[i]++;
  }

  HeightMapGrid grid_;
  Reduce reduce_ = Reduce::Mean;
  std::vector<float> surface_, splat_;
  std::vector<uint32_t> surface_count_, splat_count_;
};

/* The typical sample spacing: the median, 0 without samples. */
double spacing(const std::vector<float> &v) { return v.empty() ? 0.0 : median(v); }

float distance(const Point &a, const Point &b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                   (a.z - b.z) * (a.z - b.z));
}

float horizontal_distance(const Point &a, const Point &b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

/* The triangle strip between two organized profiles of equal size. */
void add_strip(Accumulator &acc, const std::vector<Point> &prev, const std::vector<Point> &cur,
               double max_edge, double pixel, std::vector<uint8_t> &prev_used,
               std::vector<uint8_t> &cur_used) {
  const size_t n = std::min(prev.size(), cur.size());
  double limit = max_edge;
  if (!(limit > 0)) {
    /* automatic: 4 x the typical sample spacing along and across the profiles, measured in
     * the horizontal plane so that the height steps themselves do not count */
    std::vector<float> along, across;
    for (size_t i = 0; i + 1 < n; ++i)
      if (cur[i].valid() && cur[i + 1].valid())
        along.push_back(horizontal_distance(cur[i], cur[i + 1]));
    for (size_t i = 0; i < n; ++i)
      if (cur[i].valid() && prev[i].valid()) across.push_back(horizontal_distance(cur[i], prev[i]));
    limit = 4.0 * std::max({spacing(along), spacing(across), 0.5 * pixel});
  }
  const float lim = float(limit);
  auto ok = [&](const Point &a, const Point &b, const Point &c) {
    return a.valid() && b.valid() && c.valid() && distance(a, b) <= lim &&
           distance(b, c) <= lim && distance(c, a) <= lim;
  };
  /* a, b: samples i, i+1 of the previous profile; c, d: of the current one */
  auto fill = [&](const Point &p, const Point &q, const Point &r, uint8_t &up, uint8_t &uq,
                  uint8_t &ur) {
    acc.add_triangle(p, q, r);
    up = uq = ur = 1;
  };
  for (size_t i = 0; i + 1 < n; ++i) {
    const Point &a = prev[i], &b = prev[i + 1], &c = cur[i], &d = cur[i + 1];
    uint8_t &ua = prev_used[i], &ub = prev_used[i + 1], &uc = cur_used[i], &ud = cur_used[i + 1];
    if (ok(a, b, c)) fill(a, b, c, ua, ub, uc);
    if (ok(b, d, c)) fill(b, d, c, ub, ud, uc);
    /* the other diagonal when c or b is missing (a or d missing: one triangle above) */
    if (!c.valid() && ok(a, b, d)) fill(a, b, d, ua, ub, ud);
    if (!b.valid() && ok(a, d, c)) fill(a, d, c, ua, ud, uc);
  }
}

/* Clouds in arrival order -> accumulated grid. A point is splatted into its cell only once it
 * is known to belong to no filled triangle (after the strip to the next profile). */
class Resampler {
 public:
  void reset(const HeightMapGrid &grid, const Settings &s) {
    acc_.reset(grid, s.reduce);
    max_edge_ = s.max_edge;
    pixel_ = s.pixel_mm;
    previous_.clear();
    previous_used_.clear();
  }
  const HeightMapGrid &grid() const { return acc_.grid(); }
  bool ready() const { return acc_.grid().width > 0; }
  void regrid(const HeightMapGrid &grid) { acc_ = acc_.regridded(grid); }
  Resampler regridded(const HeightMapGrid &grid) const {
    Resampler out = *this;
    out.regrid(grid);
    return out;
  }
  void add(const std::vector<Point> &cloud, bool organized) {
    if (!organized) {
      flush_previous();
      for (const Point &p : cloud)
        if (p.valid()) acc_.add_point(p);
      return;
    }
    std::vector<uint8_t> used(cloud.size(), 0);
    if (previous_.size() == cloud.size())
      add_strip(acc_, previous_, cloud, max_edge_, pixel_, previous_used_, used);
    flush_previous();
    previous_ = cloud;
    previous_used_ = std::move(used);
  }
  std::vector<uint16_t> values(int fill, size_t *filled) const {
    std::vector<Point> pending;
    for (size_t i = 0; i < previous_.size(); ++i)
      if (previous_[i].valid() && !previous_used_[i]) pending.push_back(previous_[i]);
    return acc_.values(pending, fill, filled);
  }

 private:
  void flush_previous() {
    for (size_t i = 0; i < previous_.size(); ++i)
      if (previous_[i].valid() && !previous_used_[i]) acc_.add_point(previous_[i]);
    previous_.clear();
    previous_used_.clear();
  }
  Accumulator acc_;
  double max_edge_ = 0, pixel_ = 1;
  std::vector<Point> previous_;
  std::vector<uint8_t> previous_used_;
};

struct State {
  Settings active;
  bool organized = false;
  /* The scan accumulated so far: on the fixed grid, or (automatic extents) on a grid that grows
   * with the data in steps (growth_cells()), so that memory is the grid's, never the points'. */
  Resampler accumulated;
  size_t clouds_seen = 0, points_seen = 0;
  GstClockTime first_pts = GST_CLOCK_TIME_NONE, end_time = GST_CLOCK_TIME_NONE;
  GstClockTime last_emit_pts = GST_CLOCK_TIME_NONE;
  GstClockTime last_snapshot_pts = GST_CLOCK_TIME_NONE;
  double snapshot_interval_s = 0;  /* resolved at the first cloud (live or not) */
  bool snapshot_interval_known = false;
  gint64 next_snapshot_us = 0;     /* monotonic: not before, see kSnapshotCostFactor */
  bool unsaved = false;            /* clouds since the map files were last written */
  bool terminal = false;           /* src unlinked, files set: the element ends its branch */
  GstEvent *segment = nullptr; /* held until our caps are out */
  bool segment_sent = false;
  std::string caps_sent;       /* the last caps pushed, as a string */
  double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x;
  double min_y = min_x, max_y = -min_x;
  ~State() {
    if (segment) gst_event_unref(segment);
  }
};

}  // namespace

struct _GstHeightMap {
  GstElement parent;
  GstPad *sinkpad, *srcpad;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread */
  guint maps_emitted; /* guarded by the object lock */
};

enum {
  PROP_0,
  PROP_PIXEL_SIZE,
  PROP_X_MIN,
  PROP_X_MAX,
  PROP_Y_MIN,
  PROP_Y_MAX,
  PROP_Z_OFFSET,
  PROP_Z_SCALE,
  PROP_REDUCE,
  PROP_MAX_EDGE,
  PROP_EMIT_INTERVAL,
  PROP_FILL_HOLES,
  PROP_LOCATION,
  PROP_IMAGE_LOCATION,
  PROP_PREVIEW_LOCATION,
  PROP_SNAPSHOT_INTERVAL,
  PROP_MAPS_EMITTED,
};

#define GST_TYPE_HEIGHT_MAP_REDUCE (height_map_reduce_get_type())
LASER3D_DEFINE_ENUM_TYPE(height_map_reduce_get_type, "GstHeightMapReduce",
      {int(Reduce::Mean), "Mean of the heights falling into the cell", "mean"},
      {int(Reduce::Max), "Highest (the view from above)", "max"},
      {int(Reduce::Min), "Lowest", "min"})

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS(LASER3D_CLOUD_CAPS));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS("video/x-raw, format = (string) { GRAY16_LE, GRAY16_BE }, width = (int) [ 1, "
                    "16384 ], height = (int) [ 1, 16384 ], framerate = (fraction) 0/1"));

#define gst_height_map_parent_class parent_class
G_DEFINE_TYPE(GstHeightMap, gst_height_map, GST_TYPE_ELEMENT);
GST_ELEMENT_REGISTER_DEFINE(heightmap, "heightmap", GST_RANK_NONE, GST_TYPE_HEIGHT_MAP);

/* ---- the grid -------------------------------------------------------------------------- */

/* Extent of one axis: the property range, or the data's range rounded out to whole pixels. */
static void axis_extent(bool automatic, double lo, double hi, double data_lo, double data_hi,
                        double pixel, double *first_centre, int *cells) {
  if (automatic) {
    lo = std::floor(data_lo / pixel) * pixel;
    hi = (std::floor(data_hi / pixel) + 1) * pixel;
  }
  /* counted in double and clamped before the conversion: an outlier at 1e30 mm made
   * int(ceil(...)) undefined (a 1-cell map in practice) and slipped past the size check */
  const double n = std::ceil((hi - lo) / pixel - 1e-9);
  *cells = n >= 1 ? int(std::min(n, double(kMaxCells) + 1)) : 1;
  if (!(n == n)) *cells = int(kMaxCells) + 1; /* NaN: refused as too large */
  *first_centre = lo + 0.5 * pixel;
}

struct Extent {
  double x_lo, x_hi, y_lo, y_hi; /* mm; used on the automatic axes only */
};

/* The grid of the properties' extents and, on the automatic axes, of `data`; false when it is
 * too large (an error posted when `report`). */
static bool grid_of_extent(GstHeightMap *self, const Extent &data, bool report,
                           HeightMapGrid *grid) {
  const Settings &s = self->state.active;
  double x_first = 0, y_low_centre = 0;
  int w = 0, h = 0;
  axis_extent(s.automatic_x(), s.x_min, s.x_max, data.x_lo, data.x_hi, s.pixel_mm, &x_first, &w);
  axis_extent(s.automatic_y(), s.y_min, s.y_max, data.y_lo, data.y_hi, s.pixel_mm, &y_low_centre,
              &h);
  if (int64_t(w) * h > kMaxCells || w > 16384 || h > 16384) {
    if (report)
      GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                        ("heightmap: a %dx%d grid is too large (at most 16384 per side and %lld "
                         "cells): raise pixel-size or set x-min/x-max/y-min/y-max",
                         w, h, (long long)kMaxCells),
                        (nullptr));
    return false;
  }
  grid->width = w;
  grid->height = h;
  grid->pixel_mm = s.pixel_mm;
  grid->x_first_mm = x_first;
  grid->y_first_mm = y_low_centre + (h - 1) * s.pixel_mm; /* row 0 = the largest y */
  grid->z_offset_mm = s.z_offset;
  grid->z_scale_mm = s.z_scale;
  return true;
}

/* The map's grid: the properties' extents, or the data's extent rounded out to whole pixels. */
static bool make_grid(GstHeightMap *self, HeightMapGrid *grid) {
  State &st = self->state;
  const Settings &s = st.active;
  if (s.automatic_x() || s.automatic_y()) {
    if (!(st.min_x <= st.max_x)) return false; /* no point yet */
  }
  return grid_of_extent(self, {st.min_x, st.max_x, st.min_y, st.max_y}, true, grid);
}

/* Automatic extents: the accumulated grid grown, when the data outgrow it, to cover them with
 * room to spare on the side that grew (half its length, at least 64 cells), so that the copies
 * cost O(1) per cell over a scan; false (error posted) when the data's grid is too large. */
static bool cover_the_data(GstHeightMap *self) {
  State &st = self->state;
  const Settings &s = st.active;
  if (!(st.min_x <= st.max_x)) return true; /* no valid point yet: nothing to cover */
  HeightMapGrid needed;
  if (!make_grid(self, &needed)) return false;
  /* cell centres of the grid so far (lattice points: no rounding at the cell edges) */
  Extent grown{st.min_x, st.max_x, st.min_y, st.max_y};
  if (st.accumulated.ready()) {
    const HeightMapGrid &g = st.accumulated.grid();
    const double px = s.pixel_mm;
    const double x_lo = g.x_first_mm, x_hi = g.x_first_mm + (g.width - 1) * px;
    const double y_hi = g.y_first_mm, y_lo = g.y_first_mm - (g.height - 1) * px;
    const double last_x = needed.x_first_mm + (needed.width - 1) * px;
    const double low_y = needed.y_first_mm - (needed.height - 1) * px;
    const double eps = 0.25 * px;
    if (needed.x_first_mm >= x_lo - eps && last_x <= x_hi + eps && needed.y_first_mm <= y_hi + eps &&
        low_y >= y_lo - eps)
      return true;
    const double more_x = std::max(64, g.width / 2) * px, more_y = std::max(64, g.height / 2) * px;
    grown.x_lo = needed.x_first_mm < x_lo - eps ? st.min_x - more_x : x_lo;
    grown.x_hi = last_x > x_hi + eps ? st.max_x + more_x : x_hi;
    grown.y_lo = low_y < y_lo - eps ? st.min_y - more_y : y_lo;
    grown.y_hi = needed.y_first_mm > y_hi + eps ? st.max_y + more_y : y_hi;
  }
  HeightMapGrid grid;
  if (!grid_of_extent(self, grown, false, &grid)) grid = needed; /* no room to spare */
  if (st.accumulated.ready())
    st.accumulated.regrid(grid);
  else
    st.accumulated.reset(grid, s);
  return true;
}

/* The map of the scan so far into *grid and *values; FALSE with *ret set when there is none
 * (no valid point yet: GST_FLOW_OK) or the grid cannot be made. */
static bool build_map(GstHeightMap *self, HeightMapGrid *grid, std::vector<uint16_t> *values,
                      size_t *filled, GstFlowReturn *ret) {
  State &st = self->state;
  const Settings &s = st.active;
  *ret = GST_FLOW_OK;
  if (st.points_seen == 0 || !st.accumulated.ready()) return false;
  Resampler window;
  const Resampler *acc = &st.accumulated;
  if (s.automatic_x() || s.automatic_y()) { /* the data's extent out of the grown grid */
    HeightMapGrid g;
    if (!make_grid(self, &g)) {
      *ret = GST_FLOW_ERROR;
      return false;
    }
    window = st.accumulated.regridded(g);
    acc = &window;
  }
  *grid = acc->grid();
  *values = acc->values(s.fill_holes, filled);
  return true;
}

static std::string base_name(const std::string &path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/* ---- output ---------------------------------------------------------------------------- */

/* The sidecar YAML (naming the image when there is one) and the PNG, each atomically. */
static bool write_map_files(GstHeightMap *self, const HeightMapGrid &grid,
                            const std::vector<uint16_t> &values) {
  State &st = self->state;
  const Settings &s = st.active;
  const std::string *current = &s.image_location;
  try {
    if (!s.image_location.empty()) save_height_map_image(grid, s.image_location, values);
    current = &s.location;
    if (!s.location.empty())
      save_height_map_grid(grid, s.location, s.image_location.empty() ? "" : base_name(s.image_location));
    current = &s.preview_location;
    if (!s.preview_location.empty()) {
      /* the 16-bit map looks black in a viewer: a colour picture with its scale in mm */
      const cv::Mat counts(grid.height, grid.width, CV_16UC1, const_cast<uint16_t *>(values.data()));
      save_false_colour_png(false_colour_picture(counts, grid.z_offset_mm, grid.z_scale_mm, NAN, NAN,
                                                 "height, mm"),
                            s.preview_location);
    }
  } catch (const CalibrationError &e) {
    GST_ELEMENT_ERROR(self, RESOURCE, WRITE, ("heightmap: %s", e.what()),
                      ("location '%s'", current->c_str()));
    return false;
  }
  st.unsaved = false;
  return true;
}

static bool writes_files(const Settings &s) {
  return !s.location.empty() || !s.image_location.empty() || !s.preview_location.empty();
}

static GstFlowReturn push_map(GstHeightMap *self, bool at_eos) {
  State &st = self->state;
  HeightMapGrid grid;
  std::vector<uint16_t> values;
  size_t filled = 0;
  GstFlowReturn built = GST_FLOW_OK;
  if (!build_map(self, &grid, &values, &filled, &built)) {
    if (built == GST_FLOW_OK && at_eos)
      GST_ELEMENT_WARNING(self, STREAM, FAILED, ("heightmap: no valid point in the scan"),
                          ("%zu clouds, all empty", st.clouds_seen));
    return built;
  }
  if (st.terminal) { /* the end of its branch: the files are the output */
    if (!write_map_files(self, grid, values)) return GST_FLOW_ERROR;
    GST_OBJECT_LOCK(self);
    self->maps_emitted++;
    GST_OBJECT_UNLOCK(self);
    return GST_FLOW_OK;
  }

  /* caps: negotiate LE or BE with downstream */
  CapsPtr caps(gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "GRAY16_LE", "width",
                                   G_TYPE_INT, grid.width, "height", G_TYPE_INT, grid.height,
                                   "framerate", GST_TYPE_FRACTION, 0, 1, "pixel-aspect-ratio",
                                   GST_TYPE_FRACTION, 1, 1, nullptr));
  height_map_grid_to_caps_fields(grid, gst_caps_get_structure(caps.get(), 0));
  CapsPtr peer(gst_pad_peer_query_caps(self->srcpad, nullptr));
  bool big_endian = false;
  if (peer && !gst_caps_can_intersect(peer.get(), caps.get())) {
    gst_structure_set(gst_caps_get_structure(caps.get(), 0), "format", G_TYPE_STRING, "GRAY16_BE",
                      nullptr);
    if (!gst_caps_can_intersect(peer.get(), caps.get())) {
      GCharPtr text(gst_caps_to_string(peer.get()));
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                        ("heightmap: downstream accepts neither GRAY16_LE nor GRAY16_BE at %dx%d",
                         grid.width, grid.height),
                        ("downstream caps: %s", text.get()));
      return GST_FLOW_NOT_NEGOTIATED;
    }
    big_endian = true;
  }
  GCharPtr caps_text(gst_caps_to_string(caps.get()));
  if (st.caps_sent != caps_text.get()) {
    if (!gst_pad_push_event(self->srcpad, gst_event_new_caps(caps.get()))) {
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("heightmap: downstream refused %s",
                                                  caps_text.get()),
                        (nullptr));
      return GST_FLOW_NOT_NEGOTIATED;
    }
    st.caps_sent = caps_text.get();
  }
  if (!st.segment_sent) {
    GstEvent *segment = st.segment ? gst_event_ref(st.segment) : nullptr;
    if (!segment) {
      GstSegment seg;
      gst_segment_init(&seg, GST_FORMAT_TIME);
      segment = gst_event_new_segment(&seg);
    }
    gst_pad_push_event(self->srcpad, segment);
    st.segment_sent = true;
  }

  /* rows at GStreamer's default stride for GRAY16 (video-info: 4-byte aligned rows), which is
   * what downstream (pngenc, videoconvert) assumes without a GstVideoMeta: an odd width has 2
   * bytes of padding a row */
  const size_t width = size_t(grid.width), height = size_t(grid.height);
  const size_t stride = (width * 2 + 3) & ~size_t(3);
  GstBuffer *buffer = gst_buffer_new_allocate(nullptr, stride * height, nullptr);
  GstMapInfo map;
  if (!gst_buffer_map(buffer, &map, GST_MAP_WRITE)) {
    gst_buffer_unref(buffer);
    return GST_FLOW_ERROR;
  }
  for (size_t row = 0; row < height; ++row) {
    uint8_t *out = map.data + row * stride;
    const uint16_t *in = values.data() + row * width;
    for (size_t i = 0; i < width; ++i) {
      out[2 * i + (big_endian ? 1 : 0)] = uint8_t(in[i] & 0xff);
      out[2 * i + (big_endian ? 0 : 1)] = uint8_t(in[i] >> 8);
    }
    std::fill(out + 2 * width, out + stride, uint8_t(0));
  }
  gst_buffer_unmap(buffer, &map);
  GST_BUFFER_PTS(buffer) = st.first_pts;
  if (GST_CLOCK_TIME_IS_VALID(st.first_pts) && GST_CLOCK_TIME_IS_VALID(st.end_time) &&
      st.end_time >= st.first_pts)
    GST_BUFFER_DURATION(buffer) = st.end_time - st.first_pts;
  GST_INFO_OBJECT(self, "map %dx%d (%zu of %zu cells filled) from %zu clouds", grid.width,
                  grid.height, filled, values.size(), st.clouds_seen);

  if (writes_files(st.active) && !write_map_files(self, grid, values)) {
    gst_buffer_unref(buffer);
    return GST_FLOW_ERROR;
  }
  GST_OBJECT_LOCK(self);
  self->maps_emitted++;
  GST_OBJECT_UNLOCK(self);
  return gst_pad_push(self->srcpad, buffer);
}

/* A snapshot: the map so far into the files only (nothing pushed). */
static GstFlowReturn save_snapshot(GstHeightMap *self) {
  HeightMapGrid grid;
  std::vector<uint16_t> values;
  size_t filled = 0;
  GstFlowReturn ret = GST_FLOW_OK;
  if (!build_map(self, &grid, &values, &filled, &ret)) return ret;
  return write_map_files(self, grid, values) ? GST_FLOW_OK : GST_FLOW_ERROR;
}

/* Is the upstream source live? (its latency answer, as a sink's preroll logic asks it) */
static bool upstream_is_live(GstHeightMap *self) {
  GstQuery *query = gst_query_new_latency();
  gboolean live = FALSE;
  if (gst_pad_peer_query(self->sinkpad, query))
    gst_query_parse_latency(query, &live, nullptr, nullptr);
  gst_query_unref(query);
  return live;
}

/* Every snapshot-interval s of stream time, and never more often than kSnapshotCostFactor x the
 * last snapshot's own duration. */
static GstFlowReturn maybe_snapshot(GstHeightMap *self, GstClockTime pts) {
  State &st = self->state;
  if (!st.snapshot_interval_known) {
    st.snapshot_interval_known = true;
    st.snapshot_interval_s = st.active.snapshot_interval_s >= 0 ? st.active.snapshot_interval_s
                             : upstream_is_live(self)           ? kLiveSnapshotInterval
                                                                : 0.0;
    GST_DEBUG_OBJECT(self, "snapshot every %g s", st.snapshot_interval_s);
  }
  if (!(st.snapshot_interval_s > 0) || !writes_files(st.active) || !GST_CLOCK_TIME_IS_VALID(pts))
    return GST_FLOW_OK;
  if (!GST_CLOCK_TIME_IS_VALID(st.last_snapshot_pts)) {
    st.last_snapshot_pts = pts;
    return GST_FLOW_OK;
  }
  if (pts < st.last_snapshot_pts) { /* PTS went back (a new segment, a sender restart) */
    st.last_snapshot_pts = pts;
    return GST_FLOW_OK;
  }
  if (double(pts - st.last_snapshot_pts) < st.snapshot_interval_s * double(GST_SECOND) ||
      g_get_monotonic_time() < st.next_snapshot_us)
    return GST_FLOW_OK;
  st.last_snapshot_pts = pts;
  const gint64 t0 = g_get_monotonic_time();
  const GstFlowReturn ret = save_snapshot(self);
  const gint64 t1 = g_get_monotonic_time();
  st.next_snapshot_us = t1 + gint64(kSnapshotCostFactor * double(t1 - t0));
  GST_DEBUG_OBJECT(self, "snapshot of %zu clouds in %.1f ms", st.clouds_seen, (t1 - t0) / 1e3);
  return ret;
}

/* ---- input ----------------------------------------------------------------------------- */

static GstFlowReturn gst_height_map_chain(GstPad *, GstObject *parent, GstBuffer *buffer) {
  GstHeightMap *self = GST_HEIGHT_MAP(parent);
  State &st = self->state;
  const Settings &s = st.active;
  BufferPtr owned(buffer);
  std::vector<Point> cloud;
  {
    CloudView view(buffer, GST_MAP_READ);
    if (!view.valid()) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                        ("heightmap: cloud buffer of %zu bytes is not a whole number of 20-byte "
                         "points",
                         view.bytes()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    cloud.reserve(view.size());
    for (const CloudPoint &p : view) {
      Point q{p.x, p.y, p.z};
      cloud.push_back(q);
      if (!q.valid()) continue;
      st.points_seen++;
      st.min_x = std::min(st.min_x, double(q.x));
      st.max_x = std::max(st.max_x, double(q.x));
      st.min_y = std::min(st.min_y, double(q.y));
      st.max_y = std::max(st.max_y, double(q.y));
    }
  }
  st.clouds_seen++;
  st.unsaved = true;
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  if (!GST_CLOCK_TIME_IS_VALID(st.first_pts)) st.first_pts = pts;
  if (GST_CLOCK_TIME_IS_VALID(pts))
    st.end_time = pts + (GST_BUFFER_DURATION_IS_VALID(buffer) ? GST_BUFFER_DURATION(buffer) : 0);

  if (s.automatic_x() || s.automatic_y()) {
    if (!cover_the_data(self)) return GST_FLOW_ERROR;
  } else if (!st.accumulated.ready()) {
    HeightMapGrid grid;
    if (!make_grid(self, &grid)) return GST_FLOW_ERROR;
    st.accumulated.reset(grid, s);
  }
  /* not ready: automatic extents and no valid point yet, which leaves nothing to add */
  if (st.accumulated.ready()) st.accumulated.add(cloud, st.organized);

  if (s.emit_interval_s > 0 && GST_CLOCK_TIME_IS_VALID(pts)) {
    if (!GST_CLOCK_TIME_IS_VALID(st.last_emit_pts)) {
      st.last_emit_pts = pts;
    } else if (double(pts - st.last_emit_pts) >= s.emit_interval_s * double(GST_SECOND)) {
      st.last_emit_pts = pts;
      return push_map(self, false); /* writes the files too */
    }
  }
  return maybe_snapshot(self, pts);
}

static void reset_state(GstHeightMap *self) {
  destroy_member(&self->state);
  construct_member(&self->state);
  GST_OBJECT_LOCK(self);
  self->state.active = self->settings;
  GST_OBJECT_UNLOCK(self);
}

static gboolean gst_height_map_sink_event(GstPad *pad, GstObject *parent, GstEvent *event) {
  GstHeightMap *self = GST_HEIGHT_MAP(parent);
  State &st = self->state;
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_CAPS: {
      GstCaps *caps = nullptr;
      gst_event_parse_caps(event, &caps);
      std::string why;
      const auto info = CloudInfo::from_caps(caps, &why);
      gst_event_unref(event);
      if (!info) {
        GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("heightmap: %s", why.c_str()), (nullptr));
        return FALSE;
      }
      if (info->frame != CloudFrame::Scan)
        GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                            ("heightmap: the clouds are in the camera frame; a height map is "
                             "meant for frame=scan (z up from the belt)"),
                            (nullptr));
      st.organized = info->organized; /* a change of layout ends the triangle strip */
      return TRUE; /* our own caps go out with the first map */
    }
    case GST_EVENT_SEGMENT:
      if (st.segment) gst_event_unref(st.segment);
      st.segment = event; /* forwarded after our caps */
      st.segment_sent = false;
      return TRUE;
    case GST_EVENT_EOS: {
      const GstFlowReturn ret = push_map(self, true);
      if (ret != GST_FLOW_OK && ret != GST_FLOW_FLUSHING && ret != GST_FLOW_EOS)
        GST_DEBUG_OBJECT(self, "pushing the map at EOS: %s", gst_flow_get_name(ret));
      if (st.terminal) { /* a sink: EOS is ours to post, once the files are written */
        GstMessage *eos = gst_message_new_eos(GST_OBJECT(self));
        gst_message_set_seqnum(eos, gst_event_get_seqnum(event));
        gst_event_unref(event);
        gst_element_post_message(GST_ELEMENT(self), eos);
        return TRUE;
      }
      return gst_pad_push_event(self->srcpad, event);
    }
    case GST_EVENT_FLUSH_STOP: {
      const Settings keep = st.active;
      reset_state(self);
      self->state.active = keep;
      return gst_pad_event_default(pad, parent, event);
    }
    default:
      return gst_pad_event_default(pad, parent, event);
  }
}

static GstStateChangeReturn gst_height_map_change_state(GstElement *element,
                                                        GstStateChange transition) {
  GstHeightMap *self = GST_HEIGHT_MAP(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    reset_state(self);
    GST_OBJECT_LOCK(self);
    self->maps_emitted = 0;
    GST_OBJECT_UNLOCK(self);
    if (!(self->state.active.z_scale > 0) || !(self->state.active.pixel_mm > 0))
      return GST_STATE_CHANGE_FAILURE;
    /* Nothing linked downstream and the map going to files: the element is the sink of its
     * branch (flagged so: the pipeline's EOS waits for the files). Behind a tee this is the
     * form that cannot hang: a sink after heightmap (`! pngenc ! filesink`) can only preroll at
     * EOS, while the tee's other sink prerolls on the first buffer and blocks the tee, so a
     * non-live pipeline stays in PREROLLING unless that sink has async=false. */
    self->state.terminal = !gst_pad_is_linked(self->srcpad) && writes_files(self->state.active);
    if (self->state.terminal)
      GST_OBJECT_FLAG_SET(self, GST_ELEMENT_FLAG_SINK);
    else
      GST_OBJECT_FLAG_UNSET(self, GST_ELEMENT_FLAG_SINK);
  }
  const GstStateChangeReturn ret = GST_ELEMENT_CLASS(parent_class)->change_state(element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    /* Stopped without EOS (a forced stop, Ctrl-C without -e): the files keep the whole scan.
     * The pads are deactivated by now, so the streaming thread is gone. */
    if (self->state.unsaved && writes_files(self->state.active)) save_snapshot(self);
    reset_state(self);
  }
  return ret;
}

/* ---- GObject --------------------------------------------------------------------------- */

static void gst_height_map_set_property(GObject *object, guint prop_id, const GValue *value,
                                        GParamSpec *pspec) {
  GstHeightMap *self = GST_HEIGHT_MAP(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_PIXEL_SIZE: s.pixel_mm = g_value_get_double(value); break;
    case PROP_X_MIN: s.x_min = g_value_get_double(value); break;
    case PROP_X_MAX: s.x_max = g_value_get_double(value); break;
    case PROP_Y_MIN: s.y_min = g_value_get_double(value); break;
    case PROP_Y_MAX: s.y_max = g_value_get_double(value); break;
    case PROP_Z_OFFSET: s.z_offset = g_value_get_double(value); break;
    case PROP_Z_SCALE: s.z_scale = g_value_get_double(value); break;
    case PROP_REDUCE: s.reduce = Reduce(g_value_get_enum(value)); break;
    case PROP_MAX_EDGE: s.max_edge = g_value_get_double(value); break;
    case PROP_EMIT_INTERVAL: s.emit_interval_s = g_value_get_double(value); break;
    case PROP_FILL_HOLES: s.fill_holes = g_value_get_int(value); break;
    case PROP_LOCATION: s.location = string_from_value(value); break;
    case PROP_IMAGE_LOCATION: s.image_location = string_from_value(value); break;
    case PROP_PREVIEW_LOCATION: s.preview_location = string_from_value(value); break;
    case PROP_SNAPSHOT_INTERVAL: s.snapshot_interval_s = g_value_get_double(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_height_map_get_property(GObject *object, guint prop_id, GValue *value,
                                        GParamSpec *pspec) {
  GstHeightMap *self = GST_HEIGHT_MAP(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  switch (prop_id) {
    case PROP_PIXEL_SIZE: g_value_set_double(value, s.pixel_mm); break;
    case PROP_X_MIN: g_value_set_double(value, s.x_min); break;
    case PROP_X_MAX: g_value_set_double(value, s.x_max); break;
    case PROP_Y_MIN: g_value_set_double(value, s.y_min); break;
    case PROP_Y_MAX: g_value_set_double(value, s.y_max); break;
    case PROP_Z_OFFSET: g_value_set_double(value, s.z_offset); break;
    case PROP_Z_SCALE: g_value_set_double(value, s.z_scale); break;
    case PROP_REDUCE: g_value_set_enum(value, int(s.reduce)); break;
    case PROP_MAX_EDGE: g_value_set_double(value, s.max_edge); break;
    case PROP_EMIT_INTERVAL: g_value_set_double(value, s.emit_interval_s); break;
    case PROP_FILL_HOLES: g_value_set_int(value, s.fill_holes); break;
    case PROP_LOCATION:
      g_value_set_string(value, s.location.empty() ? nullptr : s.location.c_str());
      break;
    case PROP_IMAGE_LOCATION:
      g_value_set_string(value, s.image_location.empty() ? nullptr : s.image_location.c_str());
      break;
    case PROP_PREVIEW_LOCATION:
      g_value_set_string(value, s.preview_location.empty() ? nullptr : s.preview_location.c_str());
      break;
    case PROP_SNAPSHOT_INTERVAL: g_value_set_double(value, s.snapshot_interval_s); break;
    case PROP_MAPS_EMITTED: g_value_set_uint(value, self->maps_emitted); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_height_map_finalize(GObject *object) {
  GstHeightMap *self = GST_HEIGHT_MAP(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_height_map_init(GstHeightMap *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  self->maps_emitted = 0;
  self->sinkpad = gst_pad_new_from_static_template(&sink_template, "sink");
  gst_pad_set_chain_function(self->sinkpad, GST_DEBUG_FUNCPTR(gst_height_map_chain));
  gst_pad_set_event_function(self->sinkpad, GST_DEBUG_FUNCPTR(gst_height_map_sink_event));
  gst_element_add_pad(GST_ELEMENT(self), self->sinkpad);
  self->srcpad = gst_pad_new_from_static_template(&src_template, "src");
  gst_pad_use_fixed_caps(self->srcpad);
  gst_element_add_pad(GST_ELEMENT(self), self->srcpad);
}

static void gst_height_map_class_init(GstHeightMapClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);

  gobject_class->set_property = gst_height_map_set_property;
  gobject_class->get_property = gst_height_map_get_property;
  gobject_class->finalize = gst_height_map_finalize;

  g_object_class_install_property(
      gobject_class, PROP_PIXEL_SIZE,
      g_param_spec_double("pixel-size", "Pixel size", "Grid spacing in x and y, mm", 0.001, 1000.0,
                          0.5, kParamReadWriteReady));
  const char *extent_blurbs[4] = {
      "Left edge of the grid (scan x), mm; x-min >= x-max: the data's extent",
      "Right edge of the grid (scan x), mm; x-min >= x-max: the data's extent",
      "Lower edge of the grid (scan y, the bottom row), mm; y-min >= y-max: the data's extent",
      "Upper edge of the grid (scan y, row 0), mm; y-min >= y-max: the data's extent"};
  const char *extent_names[4] = {"x-min", "x-max", "y-min", "y-max"};
  const char *extent_nicks[4] = {"X min", "X max", "Y min", "Y max"};
  const guint extent_ids[4] = {PROP_X_MIN, PROP_X_MAX, PROP_Y_MIN, PROP_Y_MAX};
  for (int i = 0; i < 4; ++i)
    g_object_class_install_property(
        gobject_class, extent_ids[i],
        g_param_spec_double(extent_names[i], extent_nicks[i], extent_blurbs[i], -1.0e6, 1.0e6, 0.0,
                            kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_Z_OFFSET,
      g_param_spec_double("z-offset", "Z offset",
                          "Height in mm of value 0 (z = z-offset + value x z-scale)",
                          -1.0e5, 1.0e5, -10.0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_Z_SCALE,
      g_param_spec_double("z-scale", "Z scale",
                          "Height per count, mm (0.01: 10 um steps over 655 mm)", 1.0e-6, 1000.0,
                          0.01, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_REDUCE,
      g_param_spec_enum("reduce", "Reduce", "How cells covered several times are combined",
                        GST_TYPE_HEIGHT_MAP_REDUCE, int(Reduce::Mean), kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_MAX_EDGE,
      g_param_spec_double("max-edge", "Max edge",
                          "Longest triangle edge filled between samples in mm; 0 = automatic",
                          0.0, 1.0e4, 0.0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_EMIT_INTERVAL,
      g_param_spec_double("emit-interval", "Emit interval",
                          "Seconds of stream time between maps of the scan so far; 0 = only at EOS",
                          0.0, 86400.0, 0.0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_FILL_HOLES,
      g_param_spec_int("fill-holes", "Fill holes",
                       "Longest run of empty cells filled by interpolation, in cells; 0 = off",
                       0, 64, 2, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_LOCATION,
      g_param_spec_string("location", "Location",
                          "Sidecar YAML file with the grid, rewritten atomically with every map; empty = none",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_IMAGE_LOCATION,
      g_param_spec_string("image-location", "Image location",
                          "16-bit grey PNG file of every map, written atomically; empty = none",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_PREVIEW_LOCATION,
      g_param_spec_string("preview-location", "Preview location",
                          "8-bit colour PNG of every map with a height scale bar in mm, written atomically; empty = none",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SNAPSHOT_INTERVAL,
      g_param_spec_double("snapshot-interval", "Snapshot interval",
                          "Seconds of stream time between files written; -1 = 10 s when live, else only at EOS/stop",
                          -1.0, 86400.0, -1.0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_MAPS_EMITTED,
      g_param_spec_uint("maps-emitted", "Maps emitted", "Height maps pushed since start", 0,
                        G_MAXUINT, 0, kParamReadable));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Height map", "Filter/Converter/Video",
      "Resamples a scan's point clouds onto a regular grid seen from above: a 16-bit range "
      "image (z = z-offset + value x z-scale mm, 0 = no data) like an industrial profiler's, "
      "pushed at EOS or periodically",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_HEIGHT_MAP_REDUCE, GstPluginAPIFlags(0));
  element_class->change_state = GST_DEBUG_FUNCPTR(gst_height_map_change_state);

  GST_DEBUG_CATEGORY_INIT(gst_height_map_debug, "heightmap", 0, "height map");
}
