// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-cloudmerge
 *
 * Merges the point clouds of several cameras scanning the same laser line (one request pad
 * `sink_%u` per camera, each fed by its own laserpeak ! linetriangulate branch calibrated into
 * the same scan frame) into one cloud per time step: 000's answer to occlusion (shortage 2) is
 * a second camera on the other side, and this element joins the two views.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -e cloudmerge name=merge ! pointcloudsink location=both.ply \
 *     laserscenesrc scene=conveyor camera=left seed=1 num-buffers=200 ! laserpeak axis=columns ! \
 *     linetriangulate calibration-file=calib/line-plane-left.yaml \
 *     camera-file=pipelines/calib/conveyor-camera-640x480.yaml speed=50 ! merge. \
 *     laserscenesrc scene=conveyor camera=right seed=2 num-buffers=200 ! laserpeak axis=columns ! \
 *     linetriangulate calibration-file=calib/line-plane-right.yaml \
 *     camera-file=pipelines/calib/conveyor-camera-640x480.yaml speed=50 ! merge.
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/cloudmerge.md (the one
 * documentation source; gst-inspect-1.0 cloudmerge gives the one-line property summaries).
 */
#include "gstcloudmerge.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_cloud_merge_debug);
#define GST_CAT_DEFAULT gst_cloud_merge_debug

using namespace laser3d;

namespace {

struct Settings {
  double tolerance_mm = 1.0;
  guint64 time_tolerance = 0; /* 0: half the buffer duration (10 ms without durations) */
};

/* One input's part of a time step. */
struct Input {
  int slot_offset = 0; /* first output slot (organized output) */
  int slots = 0;       /* its points in the organized layout */
  std::vector<CloudPoint> points;
};

struct PointRef {
  int input;
  size_t index;
  float x, y, z, strength;
};

/* Of two overlapping runs, the higher pad's wins only when it is this much stronger. */
constexpr double kOwnershipMargin = 1.25;
/* Neighbouring samples of one input further apart than this many tolerances start a new run
 * (a step of the surface, the edge of an occlusion). */
constexpr double kRunStep = 3.0;

int64_t voxel_key(long ix, long iy, long iz) {
  /* 21 bits per axis: unique within +-1e6 voxels (+-1 km at 1 mm) */
  const int64_t m = (int64_t(1) << 21) - 1;
  return (int64_t(ix) & m) | ((int64_t(iy) & m) << 21) | ((int64_t(iz) & m) << 42);
}

/* Marks duplicates across inputs (see the section comment); returns the number removed. */
size_t remove_duplicates(std::vector<Input> &inputs, double tolerance) {
  std::vector<PointRef> refs;
  std::vector<int> run_of; /* per ref: its run (a stretch of the line seen by one input) */
  int runs = 0;
  for (int k = 0; k < int(inputs.size()); ++k) {
    long previous = -1; /* index into refs of this input's previous point */
    for (size_t i = 0; i < inputs[size_t(k)].points.size(); ++i) {
      const CloudPoint &p = inputs[size_t(k)].points[i];
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) continue;
      /* consecutive samples (one or two missing allowed) closer than kRunStep tolerances */
      bool continues = false;
      if (previous >= 0) {
        const PointRef &q = refs[size_t(previous)];
        continues = i - q.index <= 3 &&
                    std::hypot(std::hypot(p.x - q.x, p.y - q.y), p.z - q.z) <
                        kRunStep * std::max(tolerance, 1e-3);
      }
      if (!continues) ++runs;
      refs.push_back({k, i, p.x, p.y, p.z, p.strength});
      run_of.push_back(runs - 1);
      previous = long(refs.size()) - 1;
    }
  }
  if (!(tolerance > 0) || refs.empty()) return 0;
  /* the mean strength of every run */
  std::vector<double> strength_sum(size_t(runs), 0.0);
  std::vector<int> strength_count(size_t(runs), 0);
  for (size_t n = 0; n < refs.size(); ++n) {
    strength_sum[size_t(run_of[n])] += refs[n].strength;
    strength_count[size_t(run_of[n])]++;
  }
  std::vector<double> run_mean(static_cast<size_t>(runs));
  for (size_t r = 0; r < run_mean.size(); ++r)
    run_mean[r] = strength_sum[r] / std::max(1, strength_count[r]);
  auto mean_of = [&](size_t n) { return run_mean[size_t(run_of[n])]; };

  /* Of two points of different inputs closer than the tolerance, the lower pad's wins unless the
   * other's run is kOwnershipMargin stronger; the winner keeps all its points, the loser loses
   * those that duplicate them. So point n goes when some such neighbour m of a lower pad has
   * mean(m) >= mean(n) / margin, or of a higher pad has mean(m) > margin x mean(n). Per voxel
   * and input the points are sorted by their run's mean, strongest first: the search for such
   * an m stops at the first one within the tolerance, or at the first one too weak. Memory is linear (no list of pairs: 8000 co-located points made 64 M pairs,
   * 1 GB) and co-located points cost O(1) each instead of O(n). */
  const double inv = 1.0 / tolerance;
  auto cell = [&](float v) { return long(std::floor(double(v) * inv)); };
  const size_t inputs_count = inputs.size();
  std::unordered_map<int64_t, std::vector<std::vector<size_t>>> by_voxel;
  by_voxel.reserve(refs.size());
  for (size_t n = 0; n < refs.size(); ++n) {
    auto &lists = by_voxel[voxel_key(cell(refs[n].x), cell(refs[n].y), cell(refs[n].z))];
    if (lists.empty()) lists.resize(inputs_count);
    lists[size_t(refs[n].input)].push_back(n);
  }
  for (auto &[key, lists] : by_voxel)
    for (auto &members : lists)
      std::stable_sort(members.begin(), members.end(),
                       [&](size_t x, size_t y) { return mean_of(x) > mean_of(y); });
  const float tol2 = float(tolerance * tolerance);
  auto duplicated = [&](size_t n) {
    const PointRef &r = refs[n];
    const double mine = mean_of(n);
    const double from_lower = mine / kOwnershipMargin, from_higher = kOwnershipMargin * mine;
    const long cx = cell(r.x), cy = cell(r.y), cz = cell(r.z);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          const auto it = by_voxel.find(voxel_key(cx + dx, cy + dy, cz + dz));
          if (it == by_voxel.end()) continue;
          for (size_t k = 0; k < inputs_count; ++k) {
            if (int(k) == r.input) continue;
            const bool lower = int(k) < r.input;
            for (size_t m : it->second[k]) {
              const double theirs = mean_of(m);
              /* sorted strongest first: once one is too weak, all that follow are */
              if (lower ? theirs < from_lower : !(theirs > from_higher)) break;
              const PointRef &q = refs[m];
              const float ex = q.x - r.x, ey = q.y - r.y, ez = q.z - r.z;
              if (ex * ex + ey * ey + ez * ez < tol2) return true;
            }
          }
        }
    return false;
  };
  std::vector<uint8_t> dropped(refs.size(), 0);
  for (size_t n = 0; n < refs.size(); ++n) dropped[n] = duplicated(n);

  size_t removed = 0;
  for (size_t n = 0; n < refs.size(); ++n) {
    if (!dropped[n]) continue;
    CloudPoint &p = inputs[size_t(refs[n].input)].points[refs[n].index];
    p.x = p.y = p.z = std::nanf("");
    p.strength = 0;
    ++removed;
  }
  return removed;
}

struct Layout {
  bool organized = true;
  std::vector<std::string> pads; /* in slot order */
  std::vector<int> slots;
  int total = 0;
  int fps_n = 0, fps_d = 1;
};

}  // namespace

struct _GstCloudMerge {
  GstAggregator parent;
  Settings settings; /* guarded by the object lock */
  Layout layout;     /* aggregate thread (update_src_caps and aggregate) */
  guint64 steps, duplicates; /* guarded by the object lock */
};

enum { PROP_0, PROP_TOLERANCE, PROP_TIME_TOLERANCE, PROP_STEPS, PROP_DUPLICATES };

/* Any cloud is accepted at the pad so that a camera-frame cloud gets a clear error (below). */
static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink_%u", GST_PAD_SINK, GST_PAD_REQUEST, GST_STATIC_CAPS(LASER3D_CLOUD_CAPS));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS(LASER3D_CLOUD_CAPS ", frame = (string) scan"));

#define gst_cloud_merge_parent_class parent_class
G_DEFINE_TYPE(GstCloudMerge, gst_cloud_merge, GST_TYPE_AGGREGATOR);
GST_ELEMENT_REGISTER_DEFINE(cloudmerge, "cloudmerge", GST_RANK_NONE, GST_TYPE_CLOUD_MERGE);

/* References to the sink pads sorted by their number (sink_0, sink_1, ...). */
class SinkPads {
 public:
  explicit SinkPads(GstCloudMerge *self) {
    GST_OBJECT_LOCK(self);
    for (GList *l = GST_ELEMENT(self)->sinkpads; l; l = l->next)
      pads_.emplace_back(GST_AGGREGATOR_PAD(gst_object_ref(l->data)));
    GST_OBJECT_UNLOCK(self);
    auto number = [](const ObjectPtr<GstAggregatorPad> &p) {
      const char *digits = std::strrchr(GST_PAD_NAME(p.get()), '_');
      return digits ? std::atol(digits + 1) : 0L;
    };
    std::sort(pads_.begin(), pads_.end(),
              [&](const auto &a, const auto &b) { return number(a) < number(b); });
  }
  size_t size() const { return pads_.size(); }
  GstAggregatorPad *operator[](size_t i) const { return pads_[i].get(); }

 private:
  std::vector<ObjectPtr<GstAggregatorPad>> pads_;
};

static GstFlowReturn gst_cloud_merge_update_src_caps(GstAggregator *agg, GstCaps *downstream,
                                                     GstCaps **ret) {
  GstCloudMerge *self = GST_CLOUD_MERGE(agg);
  const SinkPads pads(self);
  Layout layout;
  for (size_t k = 0; k < pads.size(); ++k) {
    GstAggregatorPad *pad = pads[k];
    CapsPtr caps(gst_pad_get_current_caps(GST_PAD(pad)));
    if (!caps) return GST_AGGREGATOR_FLOW_NEED_DATA; /* wait until every input is negotiated */
    std::string why;
    const auto info = CloudInfo::from_caps(caps.get(), &why);
    if (!info) {
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("cloudmerge: %s: %s", GST_PAD_NAME(pad),
                                                  why.c_str()),
                        (nullptr));
      return GST_FLOW_NOT_NEGOTIATED;
    }
    layout.organized = layout.organized && info->organized;
    layout.pads.push_back(GST_PAD_NAME(pad));
    layout.slots.push_back(info->organized ? info->points : 0);
    layout.total += info->organized ? info->points : 0;
    if (layout.fps_n == 0 && info->fps_n > 0) {
      layout.fps_n = info->fps_n;
      layout.fps_d = info->fps_d;
    }
  }
  if (layout.pads.empty()) return GST_AGGREGATOR_FLOW_NEED_DATA;
  if (layout.total > kMaxRecords) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("cloudmerge: %d points per step exceed the limit of %d", layout.total,
                       kMaxRecords),
                      (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  CloudInfo out;
  out.organized = layout.organized;
  out.points = layout.organized ? layout.total : 0;
  out.frame = CloudFrame::Scan;
  out.fps_n = layout.fps_n;
  out.fps_d = layout.fps_d;
  CapsPtr caps(out.to_caps());
  if (!gst_caps_can_intersect(caps.get(), downstream)) {
    const std::string text =
        describe_caps_refusal("cloudmerge: downstream does not accept the merged cloud",
                              caps.get(), downstream);
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s", text.c_str()), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  self->layout = layout;
  *ret = caps.release();
  return GST_FLOW_OK;
}

static gboolean gst_cloud_merge_sink_event(GstAggregator *agg, GstAggregatorPad *pad,
                                           GstEvent *event) {
  if (GST_EVENT_TYPE(event) == GST_EVENT_CAPS) {
    GstCaps *caps = nullptr;
    gst_event_parse_caps(event, &caps);
    std::string why;
    const auto info = CloudInfo::from_caps(caps, &why);
    if (!info || info->frame != CloudFrame::Scan) {
      if (info)
        why = "clouds must be in the scan frame (linetriangulate's output), got frame=camera";
      GST_ELEMENT_ERROR(agg, CORE, NEGOTIATION, ("cloudmerge: %s: %s", GST_PAD_NAME(pad),
                                                 why.c_str()),
                        (nullptr));
      gst_event_unref(event);
      return FALSE;
    }
    gst_pad_mark_reconfigure(GST_AGGREGATOR_SRC_PAD(agg)); /* the layout changes */
  }
  return GST_AGGREGATOR_CLASS(parent_class)->sink_event(agg, pad, event);
}

static GstFlowReturn gst_cloud_merge_aggregate(GstAggregator *agg, gboolean timeout) {
  GstCloudMerge *self = GST_CLOUD_MERGE(agg);
  GST_OBJECT_LOCK(self);
  const Settings s = self->settings;
  GST_OBJECT_UNLOCK(self);

  const SinkPads pads(self);
  std::vector<BufferPtr> heads(pads.size());
  bool all_eos = true;
  GstClockTime earliest = GST_CLOCK_TIME_NONE;
  GstBuffer *first = nullptr;
  for (size_t k = 0; k < pads.size(); ++k) {
    heads[k].reset(gst_aggregator_pad_peek_buffer(pads[k]));
    if (!gst_aggregator_pad_is_eos(pads[k]) || heads[k]) all_eos = false;
    if (!heads[k]) continue;
    const GstClockTime pts = GST_BUFFER_PTS(heads[k].get());
    if (!first || (GST_CLOCK_TIME_IS_VALID(pts) &&
                   (!GST_CLOCK_TIME_IS_VALID(earliest) || pts < earliest))) {
      earliest = pts;
      first = heads[k].get();
    }
  }
  if (all_eos) return GST_FLOW_EOS;
  if (!first) return GST_AGGREGATOR_FLOW_NEED_DATA; /* live timeout without data */
  (void)timeout;

  GstClockTime window = s.time_tolerance;
  if (window == 0)
    window = GST_BUFFER_DURATION_IS_VALID(first) ? GST_BUFFER_DURATION(first) / 2
                                                 : 10 * GST_MSECOND;
  const Layout &layout = self->layout;
  std::vector<Input> inputs(pads.size());
  int offset = 0;
  bool bad = false;
  for (size_t k = 0; k < pads.size(); ++k) {
    const auto slot = std::find(layout.pads.begin(), layout.pads.end(), GST_PAD_NAME(pads[k]));
    inputs[k].slots = slot != layout.pads.end() ? layout.slots[size_t(slot - layout.pads.begin())] : 0;
    inputs[k].slot_offset = offset;
    offset += inputs[k].slots;
    GstBuffer *b = heads[k].get();
    if (!b) continue;
    const GstClockTime pts = GST_BUFFER_PTS(b);
    const bool in_step = !GST_CLOCK_TIME_IS_VALID(earliest) || !GST_CLOCK_TIME_IS_VALID(pts) ||
                         pts <= earliest + window;
    if (!in_step) continue; /* a later time step */
    GstBuffer *popped = gst_aggregator_pad_pop_buffer(pads[k]);
    if (popped) gst_buffer_unref(popped);
    CloudView view(b, GST_MAP_READ);
    if (!view.valid() || (layout.organized && view.size() != size_t(inputs[k].slots))) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                        ("cloudmerge: %s: buffer of %zu bytes does not match its caps (%d "
                         "points)",
                         GST_PAD_NAME(pads[k]), view.bytes(), inputs[k].slots),
                        (nullptr));
      bad = true;
      break;
    }
    inputs[k].points.assign(view.begin(), view.end());
  }
  if (bad) return GST_FLOW_ERROR;
  const size_t removed = remove_duplicates(inputs, s.tolerance_mm);

  GstBuffer *out;
  if (layout.organized) {
    out = new_cloud_buffer(layout.total);
    CloudView v(out, GST_MAP_WRITE);
    for (const Input &in : inputs)
      for (size_t i = 0; i < in.points.size() && i < size_t(in.slots); ++i)
        v[size_t(in.slot_offset) + i] = in.points[i];
  } else {
    std::vector<CloudPoint> kept;
    for (const Input &in : inputs)
      for (const CloudPoint &p : in.points)
        if (std::isfinite(p.x)) kept.push_back(p);
    out = new_cloud_buffer(int(kept.size()));
    CloudView v(out, GST_MAP_WRITE);
    std::copy(kept.begin(), kept.end(), v.begin());
  }
  GST_BUFFER_PTS(out) = GST_BUFFER_PTS(first);
  GST_BUFFER_DTS(out) = GST_BUFFER_DTS(first);
  GST_BUFFER_DURATION(out) = GST_BUFFER_DURATION(first);
  GST_BUFFER_OFFSET(out) = GST_BUFFER_OFFSET(first);
  GST_BUFFER_OFFSET_END(out) = GST_BUFFER_OFFSET_END(first);
  gst_aggregator_selected_samples(agg, GST_BUFFER_PTS(out), GST_BUFFER_DTS(out),
                                  GST_BUFFER_DURATION(out), nullptr);
  GST_OBJECT_LOCK(self);
  self->steps++;
  self->duplicates += removed;
  GST_OBJECT_UNLOCK(self);
  GST_LOG_OBJECT(self, "step at %" GST_TIME_FORMAT ": %zu duplicates removed",
                 GST_TIME_ARGS(GST_BUFFER_PTS(out)), removed);
  return gst_aggregator_finish_buffer(agg, out);
}

static gboolean gst_cloud_merge_start(GstAggregator *agg) {
  GstCloudMerge *self = GST_CLOUD_MERGE(agg);
  self->layout = Layout{};
  GST_OBJECT_LOCK(self);
  self->steps = 0;
  self->duplicates = 0;
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static void gst_cloud_merge_set_property(GObject *object, guint prop_id, const GValue *value,
                                         GParamSpec *pspec) {
  GstCloudMerge *self = GST_CLOUD_MERGE(object);
  GST_OBJECT_LOCK(self);
  switch (prop_id) {
    case PROP_TOLERANCE: self->settings.tolerance_mm = g_value_get_double(value); break;
    case PROP_TIME_TOLERANCE: self->settings.time_tolerance = g_value_get_uint64(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_cloud_merge_get_property(GObject *object, guint prop_id, GValue *value,
                                         GParamSpec *pspec) {
  GstCloudMerge *self = GST_CLOUD_MERGE(object);
  GST_OBJECT_LOCK(self);
  switch (prop_id) {
    case PROP_TOLERANCE: g_value_set_double(value, self->settings.tolerance_mm); break;
    case PROP_TIME_TOLERANCE: g_value_set_uint64(value, self->settings.time_tolerance); break;
    case PROP_STEPS: g_value_set_uint64(value, self->steps); break;
    case PROP_DUPLICATES: g_value_set_uint64(value, self->duplicates); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_cloud_merge_finalize(GObject *object) {
  GstCloudMerge *self = GST_CLOUD_MERGE(object);
  destroy_member(&self->settings);
  destroy_member(&self->layout);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_cloud_merge_init(GstCloudMerge *self) {
  construct_member(&self->settings);
  construct_member(&self->layout);
  self->steps = 0;
  self->duplicates = 0;
}

static void gst_cloud_merge_class_init(GstCloudMergeClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstAggregatorClass *agg_class = GST_AGGREGATOR_CLASS(klass);

  gobject_class->set_property = gst_cloud_merge_set_property;
  gobject_class->get_property = gst_cloud_merge_get_property;
  gobject_class->finalize = gst_cloud_merge_finalize;

  g_object_class_install_property(
      gobject_class, PROP_TOLERANCE,
      g_param_spec_double("tolerance", "Tolerance",
                          "Duplicate distance in mm between points of different inputs; 0 = keep everything",
                          0.0, 100.0, 1.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_TIME_TOLERANCE,
      g_param_spec_uint64("time-tolerance", "Time tolerance",
                          "PTS window in ns of one time step; 0 = half the buffer duration",
                          0, G_MAXUINT64, 0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_STEPS,
      g_param_spec_uint64("steps", "Steps", "Merged clouds pushed since start", 0, G_MAXUINT64, 0,
                          kParamReadable));
  g_object_class_install_property(
      gobject_class, PROP_DUPLICATES,
      g_param_spec_uint64("duplicates", "Duplicates", "Points removed as duplicates since start",
                          0, G_MAXUINT64, 0, kParamReadable));

  gst_element_class_add_static_pad_template_with_gtype(element_class, &sink_template,
                                                       GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_add_static_pad_template_with_gtype(element_class, &src_template,
                                                       GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_set_static_metadata(
      element_class, "Point cloud merge", "Filter/Converter",
      "Merges the clouds of several cameras on the same laser line into one cloud per time "
      "step, removing duplicates where the cameras see the same surface (voxel grid, the "
      "stronger sample wins); 000's second camera against occlusion",
      "gst-laser3d developers");

  agg_class->aggregate = GST_DEBUG_FUNCPTR(gst_cloud_merge_aggregate);
  agg_class->update_src_caps = GST_DEBUG_FUNCPTR(gst_cloud_merge_update_src_caps);
  agg_class->sink_event = GST_DEBUG_FUNCPTR(gst_cloud_merge_sink_event);
  agg_class->start = GST_DEBUG_FUNCPTR(gst_cloud_merge_start);
  agg_class->get_next_time = gst_aggregator_simple_get_next_time;

  GST_DEBUG_CATEGORY_INIT(gst_cloud_merge_debug, "cloudmerge", 0, "point cloud merge");
}
