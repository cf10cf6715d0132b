// SPDX-License-Identifier: LGPL-2.1-or-later
/**
 * SECTION:element-multiviewstereo
 * @title: multiviewstereo
 *
 * Reconstructs depth from N synchronised views of a calibrated camera rig (001's five-camera
 * '+'): one request sink pad per camera, sink_N = camera N of the rig file, sink_0 the
 * reference. Frames are paired by running time: a set is formed when the newest and the oldest
 * head buffers are at most `max-skew` apart (the skew of every set is posted in a
 * `multiviewstereo-set` element message); a frame that can never pair is dropped, counted
 * (`dropped-frames`) and reported with a warning.
 *
 * Outputs a GRAY16_LE depth map of the reference camera (`src`) and an organized point cloud
 * (`cloud`). The method, the outputs' layout and every property: docs/elements/multiviewstereo.md.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 multiviewstereo name=s rig-file=rig.yaml ! videoconvert ! pngenc ! \
 *     filesink location=depth.png s.cloud ! pointcloudsink location=face.ply \
 *   multifilesrc location=cam0-%05d.pgm caps=image/x-portable-graymap,framerate=1/1 ! pnmdec ! s.sink_0 \
 *   multifilesrc location=cam1-%05d.pgm caps=image/x-portable-graymap,framerate=1/1 ! pnmdec ! s.sink_1
 * ]|
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstmultiviewstereo.h"

#include "rig_stereo.h"

#include <laser3d/calibration/rig_file.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/video/video.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_multiview_stereo_debug);
#define GST_CAT_DEFAULT gst_multiview_stereo_debug

using namespace laser3d;
using multiviewstereo::Cost;

namespace {

struct Settings {
  std::string rig_file;
  double min_depth = 300, max_depth = 600;
  int planes = 0;
  double plane_step = 1.0;
  int window = 7;
  Cost cost = Cost::Zncc;
  int best_views = 0;
  double min_score = 0.5, min_margin = 0.05, min_view_score = 0.4, min_texture = 2.0;
  int speckle_size = 100;
  bool coarse_to_fine = true, slant_correction = true;
  guint64 max_skew = 1000000; /* ns */
  double depth_scale = 0.02, depth_offset = 0;
  int n_threads = 1;

  multiviewstereo::SweepSettings sweep() const {
    multiviewstereo::SweepSettings s;
    s.min_depth_mm = min_depth;
    s.max_depth_mm = max_depth;
    s.planes = planes;
    s.plane_step_px = plane_step;
    s.window = window;
    s.cost = cost;
    s.best_views = best_views;
    s.min_score = min_score;
    s.min_margin = min_margin;
    s.min_view_score = min_view_score;
    s.min_texture = min_texture;
    s.speckle_pixels = speckle_size;
    s.coarse_to_fine = coarse_to_fine;
    s.slant_correction = slant_correction;
    return s;
  }
};

/* What the current RigStereo was built for. */
struct Layout {
  std::vector<int> cameras;
  std::vector<int> widths, heights;
  std::vector<multiviewstereo::StreamLayout> streams;
  bool operator==(const Layout &o) const {
    if (cameras != o.cameras || widths != o.widths || heights != o.heights || streams.size() != o.streams.size())
      return false;
    for (size_t i = 0; i < streams.size(); ++i)
      if (streams[i].luma != o.streams[i].luma || streams[i].stride != o.streams[i].stride) return false;
    return true;
  }
};

/* Streaming state (the aggregator's source pad task), built on start. */
struct Stream {
  std::optional<Rig> rig;
  Settings settings; /* snapshot taken on start (the geometry properties are mutable in READY) */
  Layout layout;
  std::unique_ptr<multiviewstereo::RigStereo> stereo;
  multiviewstereo::SweepOutput out;
  bool cloud_started = false;
  int cloud_width = 0, cloud_height = 0;
  guint64 sets = 0;
};

std::optional<polarmap::LumaLayout> luma_layout(GstVideoFormat format) {
  switch (format) {
    case GST_VIDEO_FORMAT_GRAY8:
    case GST_VIDEO_FORMAT_I420:
    case GST_VIDEO_FORMAT_NV12: return polarmap::LumaLayout::Gray8;
    case GST_VIDEO_FORMAT_GRAY16_LE: return polarmap::LumaLayout::Gray16;
    case GST_VIDEO_FORMAT_YUY2: return polarmap::LumaLayout::Yuy2;
    case GST_VIDEO_FORMAT_UYVY: return polarmap::LumaLayout::Uyvy;
    default: return std::nullopt;
  }
}

/* The camera index of a pad named sink_N. */
int pad_camera(GstPad *pad) {
  const gchar *name = GST_PAD_NAME(pad);
  unsigned index = 0;
  if (!name || std::sscanf(name, "sink_%u", &index) != 1) return -1;
  return int(index);
}

}  // namespace

/* ---- the sink pad ---------------------------------------------------------------------------- */

struct _GstMultiviewStereoPad {
  GstAggregatorPad parent;
  GstVideoInfo info; /* object lock of the element: written in sink_event, read in aggregate */
  gboolean has_info;
};

G_DEFINE_TYPE(GstMultiviewStereoPad, gst_multiview_stereo_pad, GST_TYPE_AGGREGATOR_PAD);

static void gst_multiview_stereo_pad_class_init(GstMultiviewStereoPadClass *) {}
static void gst_multiview_stereo_pad_init(GstMultiviewStereoPad *pad) {
  gst_video_info_init(&pad->info);
  pad->has_info = FALSE;
}

/* ---- the element ----------------------------------------------------------------------------- */

struct _GstMultiviewStereo {
  GstAggregator parent;
  Settings settings; /* object lock */
  GstPad *cloud_pad;
  Stream stream;
  std::atomic<guint64> dropped;
};

enum {
  PROP_0,
  PROP_RIG_FILE,
  PROP_MIN_DEPTH,
  PROP_MAX_DEPTH,
  PROP_PLANES,
  PROP_PLANE_STEP,
  PROP_WINDOW,
  PROP_COST,
  PROP_BEST_VIEWS,
  PROP_MIN_SCORE,
  PROP_MIN_MARGIN,
  PROP_MIN_VIEW_SCORE,
  PROP_MIN_TEXTURE,
  PROP_SPECKLE_SIZE,
  PROP_COARSE_TO_FINE,
  PROP_SLANT_CORRECTION,
  PROP_MAX_SKEW,
  PROP_DEPTH_SCALE,
  PROP_DEPTH_OFFSET,
  PROP_N_THREADS,
  PROP_DROPPED_FRAMES,
};

#define GST_TYPE_MULTIVIEW_STEREO_COST (multiview_stereo_cost_get_type())
static GType multiview_stereo_cost_get_type() {
  static GType type = 0;
  static const GEnumValue values[] = {
      {int(Cost::Zncc), "Zero-mean normalised cross-correlation of locally normalised images (robust to gain "
                        "and offset differences between the cameras)",
       "zncc"},
      {int(Cost::Sssd), "Sum of squared differences over all baselines in inverse depth (Okutomi-Kanade, 001 "
                        "eq. 7-9); one global gain and offset per camera removed",
       "sssd"},
      {0, nullptr, nullptr}};
  if (g_once_init_enter(&type)) {
    GType t = g_enum_register_static("GstMultiviewStereoCost", values);
    g_once_init_leave(&type, t);
  }
  return type;
}

#define SINK_FORMATS "{ GRAY8, GRAY16_LE, YUY2, UYVY, I420, NV12 }"
static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink_%u", GST_PAD_SINK, GST_PAD_REQUEST,
    GST_STATIC_CAPS("video/x-raw, format = (string) " SINK_FORMATS
                    ", width = (int) [ 16, 16384 ], height = (int) [ 16, 16384 ], framerate = (fraction) [ 0/1, MAX ]"));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS("video/x-raw, format = (string) GRAY16_LE, width = (int) [ 16, 16384 ], height = (int) [ 16, "
                    "16384 ], framerate = (fraction) [ 0/1, MAX ]"));
static GstStaticPadTemplate cloud_template =
    GST_STATIC_PAD_TEMPLATE("cloud", GST_PAD_SRC, GST_PAD_ALWAYS,
                            GST_STATIC_CAPS(LASER3D_CLOUD_CAPS ", organized = (boolean) true, frame = (string) camera"));

#define gst_multiview_stereo_parent_class parent_class
G_DEFINE_TYPE(GstMultiviewStereo, gst_multiview_stereo, GST_TYPE_AGGREGATOR);
GST_ELEMENT_REGISTER_DEFINE(multiviewstereo, "multiviewstereo", GST_RANK_NONE, GST_TYPE_MULTIVIEW_STEREO);

/* ---- properties ------------------------------------------------------------------------------ */

static bool geometry_locked(GstMultiviewStereo *self, const char *name) {
  /* called with the object lock: the sweep, the LUTs and the output caps are built on start */
  if (GST_STATE(self) > GST_STATE_READY || GST_STATE_PENDING(self) > GST_STATE_READY) {
    GST_WARNING_OBJECT(self, "property '%s' can only be changed in the NULL or READY state", name);
    return true;
  }
  return false;
}

static void gst_multiview_stereo_set_property(GObject *object, guint id, const GValue *value, GParamSpec *pspec) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  if (id != PROP_MAX_SKEW && id != PROP_DROPPED_FRAMES && geometry_locked(self, pspec->name)) {
    GST_OBJECT_UNLOCK(self);
    return;
  }
  switch (id) {
    case PROP_RIG_FILE: s.rig_file = string_from_value(value); break;
    case PROP_MIN_DEPTH: s.min_depth = g_value_get_double(value); break;
    case PROP_MAX_DEPTH: s.max_depth = g_value_get_double(value); break;
    case PROP_PLANES: s.planes = g_value_get_int(value); break;
    case PROP_PLANE_STEP: s.plane_step = g_value_get_double(value); break;
    case PROP_WINDOW: {
      const int w = g_value_get_int(value);
      if (w % 2 == 0)
        GST_WARNING_OBJECT(self, "window must be odd, %d refused", w);
      else
        s.window = w;
      break;
    }
    case PROP_COST: s.cost = Cost(g_value_get_enum(value)); break;
    case PROP_BEST_VIEWS: s.best_views = g_value_get_int(value); break;
    case PROP_MIN_SCORE: s.min_score = g_value_get_double(value); break;
    case PROP_MIN_MARGIN: s.min_margin = g_value_get_double(value); break;
    case PROP_MIN_VIEW_SCORE: s.min_view_score = g_value_get_double(value); break;
    case PROP_MIN_TEXTURE: s.min_texture = g_value_get_double(value); break;
    case PROP_SPECKLE_SIZE: s.speckle_size = g_value_get_int(value); break;
    case PROP_COARSE_TO_FINE: s.coarse_to_fine = g_value_get_boolean(value); break;
    case PROP_SLANT_CORRECTION: s.slant_correction = g_value_get_boolean(value); break;
    case PROP_MAX_SKEW: s.max_skew = g_value_get_uint64(value); break;
    case PROP_DEPTH_SCALE: s.depth_scale = g_value_get_double(value); break;
    case PROP_DEPTH_OFFSET: s.depth_offset = g_value_get_double(value); break;
    case PROP_N_THREADS: s.n_threads = g_value_get_int(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_multiview_stereo_get_property(GObject *object, guint id, GValue *value, GParamSpec *pspec) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  switch (id) {
    case PROP_RIG_FILE: g_value_set_string(value, s.rig_file.empty() ? nullptr : s.rig_file.c_str()); break;
    case PROP_MIN_DEPTH: g_value_set_double(value, s.min_depth); break;
    case PROP_MAX_DEPTH: g_value_set_double(value, s.max_depth); break;
    case PROP_PLANES: g_value_set_int(value, s.planes); break;
    case PROP_PLANE_STEP: g_value_set_double(value, s.plane_step); break;
    case PROP_WINDOW: g_value_set_int(value, s.window); break;
    case PROP_COST: g_value_set_enum(value, int(s.cost)); break;
    case PROP_BEST_VIEWS: g_value_set_int(value, s.best_views); break;
    case PROP_MIN_SCORE: g_value_set_double(value, s.min_score); break;
    case PROP_MIN_MARGIN: g_value_set_double(value, s.min_margin); break;
    case PROP_MIN_VIEW_SCORE: g_value_set_double(value, s.min_view_score); break;
    case PROP_MIN_TEXTURE: g_value_set_double(value, s.min_texture); break;
    case PROP_SPECKLE_SIZE: g_value_set_int(value, s.speckle_size); break;
    case PROP_COARSE_TO_FINE: g_value_set_boolean(value, s.coarse_to_fine); break;
    case PROP_SLANT_CORRECTION: g_value_set_boolean(value, s.slant_correction); break;
    case PROP_MAX_SKEW: g_value_set_uint64(value, s.max_skew); break;
    case PROP_DEPTH_SCALE: g_value_set_double(value, s.depth_scale); break;
    case PROP_DEPTH_OFFSET: g_value_set_double(value, s.depth_offset); break;
    case PROP_N_THREADS: g_value_set_int(value, s.n_threads); break;
    case PROP_DROPPED_FRAMES: g_value_set_uint64(value, self->dropped.load()); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

/* ---- helpers --------------------------------------------------------------------------------- */

/* The sink pads, sorted by camera index. Each entry holds a reference. */
static std::vector<GstMultiviewStereoPad *> sorted_pads(GstMultiviewStereo *self) {
  std::vector<GstMultiviewStereoPad *> pads;
  GST_OBJECT_LOCK(self);
  for (GList *l = GST_ELEMENT(self)->sinkpads; l; l = l->next)
    pads.push_back(GST_MULTIVIEW_STEREO_PAD(gst_object_ref(l->data)));
  GST_OBJECT_UNLOCK(self);
  std::sort(pads.begin(), pads.end(),
            [](GstMultiviewStereoPad *a, GstMultiviewStereoPad *b) { return pad_camera(GST_PAD(a)) < pad_camera(GST_PAD(b)); });
  return pads;
}

static void unref_pads(std::vector<GstMultiviewStereoPad *> &pads) {
  for (GstMultiviewStereoPad *p : pads) gst_object_unref(p);
  pads.clear();
}

/* A pad whose camera is not in the rig file: one error naming the file and the key. */
static bool check_pad_cameras(GstMultiviewStereo *self, const std::vector<GstMultiviewStereoPad *> &pads) {
  const Stream &st = self->stream;
  if (!st.rig) return false;
  for (GstMultiviewStereoPad *p : pads) {
    const int camera = pad_camera(GST_PAD(p));
    if (camera >= 0 && camera < st.rig->size()) continue;
    const std::string key = "camera_" + std::to_string(camera) + "_camera_matrix";
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("%s: rig file '%s' has no camera %d (key '%s' missing; it has cameras 0 to %d)",
                       GST_PAD_NAME(p), st.settings.rig_file.c_str(), camera, key.c_str(), st.rig->size() - 1),
                      ("file '%s', key '%s'", st.settings.rig_file.c_str(), key.c_str()));
    return false;
  }
  return true;
}

/* ---- start / stop ---------------------------------------------------------------------------- */

static gboolean gst_multiview_stereo_start(GstAggregator *agg) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(agg);
  Stream &st = self->stream;
  GST_OBJECT_LOCK(self);
  st.settings = self->settings;
  GST_OBJECT_UNLOCK(self);
  st.rig.reset();
  st.stereo.reset();
  st.layout = Layout{};
  st.cloud_started = false;
  st.sets = 0;
  self->dropped.store(0);
  const Settings &s = st.settings;
  if (s.rig_file.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND, ("no rig file: set the rig-file property (docs/formats.md, \"Rig file\")"),
                      (nullptr));
    return FALSE;
  }
  try {
    st.rig = load_rig(s.rig_file);
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return FALSE;
  }
  if (!(s.min_depth < s.max_depth)) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("depth range [%g, %g] mm is empty: min-depth must be below max-depth", s.min_depth, s.max_depth),
                      (nullptr));
    return FALSE;
  }
  double nearest = 0;
  for (const RigCamera &c : st.rig->cameras) nearest = std::max(nearest, c.centre_mm().z());
  if (!(s.min_depth > nearest + 1.0)) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("depth range [%g, %g] mm is behind or at the cameras: min-depth must exceed every camera "
                       "centre's z (%.1f mm in '%s') by more than 1 mm",
                       s.min_depth, s.max_depth, nearest, s.rig_file.c_str()),
                      (nullptr));
    return FALSE;
  }
  if (s.depth_offset + 65535.0 * s.depth_scale < s.max_depth || s.depth_offset >= s.min_depth) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("depth-offset %g mm + 65535 x depth-scale %g mm does not cover the depth range [%g, %g] mm",
                       s.depth_offset, s.depth_scale, s.min_depth, s.max_depth),
                      (nullptr));
    return FALSE;
  }
  std::vector<GstMultiviewStereoPad *> pads = sorted_pads(self);
  const bool ok = check_pad_cameras(self, pads);
  unref_pads(pads);
  return ok;
}

static gboolean gst_multiview_stereo_stop(GstAggregator *agg) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(agg);
  Stream &st = self->stream;
  st.stereo.reset();
  st.rig.reset();
  st.out = multiviewstereo::SweepOutput{};
  return TRUE;
}

/* ---- caps ------------------------------------------------------------------------------------ */

/* The reference camera at the reference stream's size (the virtual camera of the depth map). */
static std::optional<CameraModel> reference_camera(GstMultiviewStereo *self, GstVideoInfo *info) {
  const Stream &st = self->stream;
  if (!st.rig) return std::nullopt;
  std::optional<CameraModel> out;
  GST_OBJECT_LOCK(self);
  for (GList *l = GST_ELEMENT(self)->sinkpads; l; l = l->next) {
    GstMultiviewStereoPad *p = GST_MULTIVIEW_STEREO_PAD(l->data);
    if (pad_camera(GST_PAD(p)) != 0 || !p->has_info) continue;
    *info = p->info;
    out = st.rig->cameras[0].camera.scaled_to(GST_VIDEO_INFO_WIDTH(&p->info), GST_VIDEO_INFO_HEIGHT(&p->info));
  }
  GST_OBJECT_UNLOCK(self);
  return out;
}

static GstFlowReturn gst_multiview_stereo_update_src_caps(GstAggregator *agg, GstCaps *downstream, GstCaps **ret) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(agg);
  GstVideoInfo info;
  gst_video_info_init(&info);
  const auto camera = reference_camera(self, &info);
  if (!camera) return GST_AGGREGATOR_FLOW_NEED_DATA;
  const Settings &s = self->stream.settings;
  GstCaps *caps = gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "GRAY16_LE", "width", G_TYPE_INT,
                                      camera->width, "height", G_TYPE_INT, camera->height, "framerate",
                                      GST_TYPE_FRACTION, GST_VIDEO_INFO_FPS_N(&info), GST_VIDEO_INFO_FPS_D(&info),
                                      "depth-scale", G_TYPE_DOUBLE, s.depth_scale, "depth-offset", G_TYPE_DOUBLE,
                                      s.depth_offset, "fx", G_TYPE_DOUBLE, camera->fx, "fy", G_TYPE_DOUBLE, camera->fy,
                                      "cx", G_TYPE_DOUBLE, camera->cx, "cy", G_TYPE_DOUBLE, camera->cy, nullptr);
  if (downstream && !gst_caps_can_intersect(caps, downstream)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("%s", describe_caps_refusal("downstream does not accept the depth map", downstream, caps).c_str()),
                      (nullptr));
    gst_caps_unref(caps);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  *ret = caps;
  return GST_FLOW_OK;
}

static gboolean gst_multiview_stereo_sink_event(GstAggregator *agg, GstAggregatorPad *aggpad, GstEvent *event) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(agg);
  GstMultiviewStereoPad *pad = GST_MULTIVIEW_STEREO_PAD(aggpad);
  const int camera = pad_camera(GST_PAD(pad));
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_CAPS: {
      GstCaps *caps = nullptr;
      gst_event_parse_caps(event, &caps);
      GstVideoInfo info;
      if (!gst_video_info_from_caps(&info, caps) || !luma_layout(GST_VIDEO_INFO_FORMAT(&info))) {
        GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                          ("%s", describe_caps_refusal(GST_PAD_NAME(pad), caps,
                                                       gst_pad_template_get_caps(GST_PAD_PAD_TEMPLATE(pad)))
                                     .c_str()),
                          (nullptr));
        gst_event_unref(event);
        return FALSE;
      }
      const Stream &st = self->stream;
      if (st.rig && camera >= 0 && camera < st.rig->size()) {
        /* a stream is the calibrated size or a uniform scaling of it (binning) */
        const CameraModel &c = st.rig->cameras[size_t(camera)].camera;
        const int w = GST_VIDEO_INFO_WIDTH(&info), h = GST_VIDEO_INFO_HEIGHT(&info);
        if (std::abs(double(w) * c.height - double(h) * c.width) > 0.5 * std::max(c.width, c.height)) {
          const std::string key = "camera_" + std::to_string(camera) + "_image_width";
          GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                            ("%s: %dx%d does not match camera %d of rig file '%s' (%dx%d): the stream must be the "
                             "calibrated size or a uniform scaling of it",
                             GST_PAD_NAME(pad), w, h, camera, st.settings.rig_file.c_str(), c.width, c.height),
                            ("file '%s', key '%s'", st.settings.rig_file.c_str(), key.c_str()));
          gst_event_unref(event);
          return FALSE;
        }
      }
      GST_OBJECT_LOCK(self);
      pad->info = info;
      pad->has_info = TRUE;
      GST_OBJECT_UNLOCK(self);
      if (camera == 0) gst_pad_mark_reconfigure(GST_AGGREGATOR_SRC_PAD(agg));
      break;
    }
    case GST_EVENT_FLUSH_START:
    case GST_EVENT_FLUSH_STOP:
      /* the reference's flush (a seek) travels on the cloud pad too */
      if (camera == 0) gst_pad_push_event(self->cloud_pad, gst_event_ref(event));
      break;
    default: break;
  }
  return GST_AGGREGATOR_CLASS(parent_class)->sink_event(agg, aggpad, event);
}

static gboolean gst_multiview_stereo_cloud_query(GstPad *pad, GstObject *parent, GstQuery *query) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(parent);
  if (GST_QUERY_TYPE(query) == GST_QUERY_CAPS) {
    GstCaps *filter = nullptr;
    gst_query_parse_caps(query, &filter);
    GstCaps *caps = gst_pad_get_current_caps(pad);
    if (!caps) caps = gst_pad_get_pad_template_caps(pad);
    if (filter) {
      GstCaps *i = gst_caps_intersect_full(filter, caps, GST_CAPS_INTERSECT_FIRST);
      gst_caps_unref(caps);
      caps = i;
    }
    gst_query_set_caps_result(query, caps);
    gst_caps_unref(caps);
    return TRUE;
  }
  return gst_pad_query_default(pad, GST_OBJECT(self), query);
}

/* ---- aggregation ----------------------------------------------------------------------------- */

struct Head {
  GstMultiviewStereoPad *pad;
  GstBuffer *buffer; /* peeked, owned */
  GstClockTime running_time;
};

static void drop_head(GstMultiviewStereo *self, const Head &h, GstClockTime newest, const char *why) {
  GstBuffer *b = gst_aggregator_pad_pop_buffer(GST_AGGREGATOR_PAD(h.pad));
  if (b) gst_buffer_unref(b);
  const guint64 n = ++self->dropped;
  const double behind_ms = GST_CLOCK_TIME_IS_VALID(newest) && GST_CLOCK_TIME_IS_VALID(h.running_time)
                               ? double(GstClockTimeDiff(newest - h.running_time)) / 1e6
                               : NAN;
  GST_ELEMENT_WARNING(self, STREAM, FAILED,
                      ("%s: frame at running time %" GST_TIME_FORMAT " dropped (%s; %.3f ms behind the newest head, "
                       "max-skew %.3f ms); %" G_GUINT64_FORMAT " dropped so far",
                       GST_PAD_NAME(h.pad), GST_TIME_ARGS(h.running_time), why, behind_ms,
                       double(self->stream.settings.max_skew) / 1e6, n),
                      (nullptr));
}

static bool ensure_stereo(GstMultiviewStereo *self, const std::vector<GstMultiviewStereoPad *> &pads,
                          const std::vector<GstVideoFrame> &frames) {
  Stream &st = self->stream;
  Layout layout;
  for (size_t i = 0; i < pads.size(); ++i) {
    const GstVideoInfo &info = frames[i].info;
    layout.cameras.push_back(pad_camera(GST_PAD(pads[i])));
    layout.widths.push_back(GST_VIDEO_INFO_WIDTH(&info));
    layout.heights.push_back(GST_VIDEO_INFO_HEIGHT(&info));
    layout.streams.push_back(multiviewstereo::StreamLayout{*luma_layout(GST_VIDEO_INFO_FORMAT(&info)),
                                                          size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frames[i], 0))});
  }
  if (st.stereo && layout == st.layout) return true;
  Rig rig = *st.rig;
  for (size_t i = 0; i < pads.size(); ++i) {
    RigCamera &c = rig.cameras[size_t(layout.cameras[i])];
    c.camera = c.camera.scaled_to(layout.widths[i], layout.heights[i]);
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    st.stereo = std::make_unique<multiviewstereo::RigStereo>(rig, layout.cameras, st.settings.sweep(), layout.streams);
    GST_INFO_OBJECT(self, "%zu views, %d planes, built in %.1f ms", pads.size(), st.stereo->sweep().plane_count(),
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  } catch (const std::exception &e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("%s (rig file '%s')", e.what(), st.settings.rig_file.c_str()),
                      (nullptr));
    st.stereo.reset();
    return false;
  }
  st.layout = layout;
  return true;
}

/* The cloud's stream: the depth map's stream id + "/cloud" (gst_pad_create_stream_id wants an
 * element with at most one sink pad). */
static void push_cloud_stream_start(GstMultiviewStereo *self) {
  gchar *upstream = gst_pad_get_stream_id(GST_AGGREGATOR_SRC_PAD(self));
  gchar *id = upstream ? g_strdup_printf("%s/cloud", upstream)
                       : g_strdup_printf("multiviewstereo-%08x%08x/cloud", g_random_int(), g_random_int());
  gst_pad_push_event(self->cloud_pad, gst_event_new_stream_start(id));
  g_free(id);
  g_free(upstream);
}

static void push_cloud(GstMultiviewStereo *self, GstBuffer *reference, const CameraModel &camera) {
  Stream &st = self->stream;
  if (!gst_pad_is_linked(self->cloud_pad)) return;
  const int W = st.out.width, H = st.out.height;
  if (!st.cloud_started || st.cloud_width != W || st.cloud_height != H) {
    if (!st.cloud_started) push_cloud_stream_start(self);
    CloudInfo info;
    info.organized = true;
    info.points = W * H;
    info.frame = CloudFrame::Camera;
    GstCaps *caps = info.to_caps();
    gst_caps_set_simple(caps, "width", G_TYPE_INT, W, "height", G_TYPE_INT, H, nullptr);
    gst_pad_push_event(self->cloud_pad, gst_event_new_caps(caps));
    gst_caps_unref(caps);
    GstEvent *segment = gst_pad_get_sticky_event(GST_AGGREGATOR_SRC_PAD(self), GST_EVENT_SEGMENT, 0);
    if (!segment) {
      GstSegment s;
      gst_segment_init(&s, GST_FORMAT_TIME);
      segment = gst_event_new_segment(&s);
    }
    gst_pad_push_event(self->cloud_pad, segment);
    st.cloud_started = true;
    st.cloud_width = W;
    st.cloud_height = H;
  }
  GstBuffer *buffer = new_cloud_buffer(W * H);
  {
    CloudView view(buffer, GST_MAP_WRITE);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const size_t i = size_t(v) * size_t(W) + size_t(u);
        const float z = st.out.depth_mm[i];
        if (!std::isfinite(z)) continue;
        CloudPoint &p = view[i];
        p.x = float(z * (u - camera.cx) / camera.fx);
        p.y = float(z * (v - camera.cy) / camera.fy);
        p.z = z;
        p.strength = st.out.confidence[i];
        p.flags = 0;
      }
  }
  gst_buffer_copy_into(buffer, reference, GstBufferCopyFlags(GST_BUFFER_COPY_TIMESTAMPS | GST_BUFFER_COPY_FLAGS), 0,
                       0);
  const GstFlowReturn ret = gst_pad_push(self->cloud_pad, buffer);
  if (ret != GST_FLOW_OK && ret != GST_FLOW_NOT_LINKED && ret != GST_FLOW_FLUSHING)
    GST_WARNING_OBJECT(self, "cloud pad: %s", gst_flow_get_name(ret));
}

static GstFlowReturn push_eos(GstMultiviewStereo *self) {
  if (self->stream.cloud_started || gst_pad_is_linked(self->cloud_pad)) {
    if (!self->stream.cloud_started) {
      push_cloud_stream_start(self);
      GstSegment s;
      gst_segment_init(&s, GST_FORMAT_TIME);
      gst_pad_push_event(self->cloud_pad, gst_event_new_segment(&s));
      self->stream.cloud_started = true;
    }
    gst_pad_push_event(self->cloud_pad, gst_event_new_eos());
  }
  return GST_FLOW_EOS;
}

static GstFlowReturn process_set(GstMultiviewStereo *self, std::vector<GstMultiviewStereoPad *> &pads,
                                 std::vector<Head> &heads, GstClockTime skew) {
  Stream &st = self->stream;
  /* take the set */
  std::vector<GstBuffer *> buffers;
  for (Head &h : heads) {
    GstBuffer *b = gst_aggregator_pad_pop_buffer(GST_AGGREGATOR_PAD(h.pad));
    buffers.push_back(b ? b : gst_buffer_ref(h.buffer));
  }
  std::vector<GstVideoFrame> frames(pads.size());
  std::vector<bool> mapped(pads.size(), false);
  GstFlowReturn ret = GST_FLOW_OK;
  for (size_t i = 0; i < pads.size(); ++i) {
    GstVideoInfo info;
    GST_OBJECT_LOCK(self);
    info = pads[i]->info;
    const gboolean has = pads[i]->has_info;
    GST_OBJECT_UNLOCK(self);
    if (!has || !gst_video_frame_map(&frames[i], &info, buffers[i], GST_MAP_READ)) {
      GST_ELEMENT_ERROR(self, STREAM, FAILED, ("%s: cannot map the frame (no caps or a short buffer)",
                                               GST_PAD_NAME(pads[i])),
                        (nullptr));
      ret = GST_FLOW_ERROR;
      break;
    }
    mapped[i] = true;
  }
  if (ret == GST_FLOW_OK && !ensure_stereo(self, pads, frames)) ret = GST_FLOW_ERROR;
  GstBuffer *depth = nullptr;
  double compute_ms = 0;
  multiviewstereo::SweepStats stats;
  if (ret == GST_FLOW_OK) {
    std::vector<const uint8_t *> planes;
    for (GstVideoFrame &f : frames) planes.push_back(static_cast<const uint8_t *>(GST_VIDEO_FRAME_PLANE_DATA(&f, 0)));
    const auto t0 = std::chrono::steady_clock::now();
    st.stereo->compute(planes, &st.out, &stats, std::max(1, st.settings.n_threads));
    compute_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const int W = st.out.width, H = st.out.height;
    GstVideoInfo out_info;
    gst_video_info_set_format(&out_info, GST_VIDEO_FORMAT_GRAY16_LE, guint(W), guint(H));
    depth = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&out_info), nullptr);
    GstMapInfo map;
    gst_buffer_map(depth, &map, GST_MAP_WRITE);
    const double inv_scale = 1.0 / st.settings.depth_scale;
    for (int v = 0; v < H; ++v) {
      uint16_t *row = reinterpret_cast<uint16_t *>(map.data + size_t(v) * size_t(GST_VIDEO_INFO_PLANE_STRIDE(&out_info, 0)));
      for (int u = 0; u < W; ++u) {
        const float z = st.out.depth_mm[size_t(v) * size_t(W) + size_t(u)];
        const double level = std::isfinite(z) ? std::round((z - st.settings.depth_offset) * inv_scale) : 0;
        row[u] = level >= 1 && level <= 65535 ? uint16_t(level) : 0;
      }
    }
    gst_buffer_unmap(depth, &map);
    gst_buffer_copy_into(depth, buffers[0], GstBufferCopyFlags(GST_BUFFER_COPY_TIMESTAMPS | GST_BUFFER_COPY_FLAGS), 0,
                         0);
  }
  for (size_t i = 0; i < frames.size(); ++i)
    if (mapped[i]) gst_video_frame_unmap(&frames[i]);
  if (ret != GST_FLOW_OK) {
    for (GstBuffer *b : buffers) gst_buffer_unref(b);
    return ret;
  }
  ++st.sets;
  const CameraModel &camera = st.stereo->virtual_camera();
  /* the set's message: skew, views, result */
  GstStructure *s = gst_structure_new(
      "multiviewstereo-set", "pts", G_TYPE_UINT64, GST_BUFFER_PTS(buffers[0]), "running-time", G_TYPE_UINT64,
      heads[0].running_time, "skew", G_TYPE_UINT64, skew, "views", G_TYPE_INT, int(pads.size()), "planes", G_TYPE_INT,
      stats.planes, "best-views", G_TYPE_INT, stats.best_views, "valid-pixels", G_TYPE_UINT64, guint64(stats.valid),
      "low-texture", G_TYPE_UINT64, guint64(stats.low_texture), "ambiguous", G_TYPE_UINT64, guint64(stats.ambiguous), "inconsistent", G_TYPE_UINT64, guint64(stats.inconsistent),
      "out-of-range", G_TYPE_UINT64, guint64(stats.out_of_range), "compute-ms", G_TYPE_DOUBLE, compute_ms,
      "dropped-frames", G_TYPE_UINT64, self->dropped.load(), "kernel", G_TYPE_STRING, stats.kernel, nullptr);
  std::vector<double> times;
  for (const Head &h : heads) times.push_back(double(h.running_time) * 1e-9);
  set_structure_doubles(s, "running-times", times.data(), times.size());
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
  gst_aggregator_selected_samples(GST_AGGREGATOR(self), GST_BUFFER_PTS(buffers[0]), GST_BUFFER_DTS(buffers[0]),
                                  GST_BUFFER_DURATION(buffers[0]), nullptr);
  ret = gst_aggregator_finish_buffer(GST_AGGREGATOR(self), depth);
  if (ret == GST_FLOW_OK || ret == GST_FLOW_NOT_LINKED) push_cloud(self, buffers[0], camera);
  for (GstBuffer *b : buffers) gst_buffer_unref(b);
  return ret;
}

static GstFlowReturn gst_multiview_stereo_aggregate(GstAggregator *agg, gboolean timeout) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(agg);
  Stream &st = self->stream;
  GST_OBJECT_LOCK(self);
  st.settings.max_skew = self->settings.max_skew; /* the one setting that may change while playing */
  GST_OBJECT_UNLOCK(self);
  std::vector<GstMultiviewStereoPad *> pads = sorted_pads(self);
  GstFlowReturn ret = GST_FLOW_OK;
  std::vector<Head> heads;
  bool all = true, eos = false;
  GstClockTime newest = GST_CLOCK_TIME_NONE, oldest = GST_CLOCK_TIME_NONE;
  bool timestamps = true;

  if (pads.empty() || pad_camera(GST_PAD(pads[0])) != 0) {
    GST_ELEMENT_ERROR(self, CORE, PAD, ("no sink_0: the reference camera's pad (camera 0 of the rig) is required"),
                      (nullptr));
    ret = GST_FLOW_ERROR;
    goto done;
  }
  if (pads.size() < 2) {
    GST_ELEMENT_ERROR(self, CORE, PAD, ("only one sink pad: stereo needs the reference and at least one more view"),
                      (nullptr));
    ret = GST_FLOW_ERROR;
    goto done;
  }
  if (!check_pad_cameras(self, pads)) {
    ret = GST_FLOW_ERROR;
    goto done;
  }
  for (GstMultiviewStereoPad *p : pads) {
    GstAggregatorPad *ap = GST_AGGREGATOR_PAD(p);
    GstBuffer *b = gst_aggregator_pad_peek_buffer(ap);
    if (!b) {
      all = false;
      if (gst_aggregator_pad_is_eos(ap)) eos = true;
      continue;
    }
    GstClockTime rt = GST_BUFFER_PTS(b);
    GST_OBJECT_LOCK(ap);
    if (GST_CLOCK_TIME_IS_VALID(rt) && ap->segment.format == GST_FORMAT_TIME)
      rt = gst_segment_to_running_time(&ap->segment, GST_FORMAT_TIME, rt);
    GST_OBJECT_UNLOCK(ap);
    if (!GST_CLOCK_TIME_IS_VALID(rt)) timestamps = false;
    heads.push_back(Head{p, b, rt});
    if (GST_CLOCK_TIME_IS_VALID(rt)) {
      newest = GST_CLOCK_TIME_IS_VALID(newest) ? std::max(newest, rt) : rt;
      oldest = GST_CLOCK_TIME_IS_VALID(oldest) ? std::min(oldest, rt) : rt;
    }
  }
  if (!all) {
    if (eos) {
      /* a view has ended: what the others still hold can never form a set */
      for (const Head &h : heads) drop_head(self, h, newest, "its partner's stream has ended");
      if (heads.empty()) ret = push_eos(self);
      goto done;
    }
    if (timeout && timestamps) {
      /* live: heads that are older than the newest by more than max-skew can never pair */
      for (const Head &h : heads)
        if (newest - h.running_time > st.settings.max_skew) drop_head(self, h, newest, "no partner within max-skew");
    }
    ret = GST_AGGREGATOR_FLOW_NEED_DATA;
    goto done;
  }
  if (timestamps && newest - oldest > st.settings.max_skew) {
    for (const Head &h : heads)
      if (newest - h.running_time > st.settings.max_skew) drop_head(self, h, newest, "no partner within max-skew");
    goto done;
  }
  ret = process_set(self, pads, heads, timestamps ? newest - oldest : GST_CLOCK_TIME_NONE);

done:
  for (Head &h : heads) gst_buffer_unref(h.buffer);
  unref_pads(pads);
  return ret;
}

/* ---- GObject --------------------------------------------------------------------------------- */

static void gst_multiview_stereo_finalize(GObject *object) {
  GstMultiviewStereo *self = GST_MULTIVIEW_STEREO(object);
  destroy_member(&self->settings);
  destroy_member(&self->stream);
  destroy_member(&self->dropped);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_multiview_stereo_init(GstMultiviewStereo *self) {
  construct_member(&self->settings);
  construct_member(&self->stream);
  construct_member(&self->dropped, 0u);
  self->cloud_pad = gst_pad_new_from_static_template(&cloud_template, "cloud");
  gst_pad_set_query_function(self->cloud_pad, GST_DEBUG_FUNCPTR(gst_multiview_stereo_cloud_query));
  gst_pad_use_fixed_caps(self->cloud_pad);
  gst_element_add_pad(GST_ELEMENT(self), self->cloud_pad);
}

static void install_double(GObjectClass *klass, guint id, const char *name, const char *nick, const char *blurb,
                           double min, double max, double def) {
  g_object_class_install_property(klass, id, g_param_spec_double(name, nick, blurb, min, max, def, kParamReadWriteReady));
}

static void install_int(GObjectClass *klass, guint id, const char *name, const char *nick, const char *blurb, int min,
                        int max, int def) {
  g_object_class_install_property(klass, id, g_param_spec_int(name, nick, blurb, min, max, def, kParamReadWriteReady));
}

static void gst_multiview_stereo_class_init(GstMultiviewStereoClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstAggregatorClass *agg_class = GST_AGGREGATOR_CLASS(klass);

  gobject_class->set_property = gst_multiview_stereo_set_property;
  gobject_class->get_property = gst_multiview_stereo_get_property;
  gobject_class->finalize = gst_multiview_stereo_finalize;

  g_object_class_install_property(
      gobject_class, PROP_RIG_FILE,
      g_param_spec_string("rig-file", "Rig file",
                          "Rig file of laser3d-calibrate-rig (docs/formats.md); sink_N is its camera N",
                          nullptr, kParamReadWriteReady));
  install_double(gobject_class, PROP_MIN_DEPTH, "min-depth", "Minimum depth",
                 "Nearest depth searched, mm along the reference camera's optical axis (must be in front of "
                 "every camera)",
                 -100000, 100000, 300);
  install_double(gobject_class, PROP_MAX_DEPTH, "max-depth", "Maximum depth",
                 "Farthest depth searched, mm along the reference camera's optical axis", 1, 1000000, 600);
  install_int(gobject_class, PROP_PLANES, "planes", "Planes",
              "Inverse-depth planes between min-depth and max-depth; 0 = from plane-step", 0, 100000, 0);
  install_double(gobject_class, PROP_PLANE_STEP, "plane-step", "Plane step",
                 "Disparity between neighbouring planes for the longest baseline, px (used when planes = 0)", 0.05, 16,
                 1);
  install_int(gobject_class, PROP_WINDOW, "window", "Window",
              "Matching window side, px (odd); the coarse pass uses the same window at half resolution", 3, 31, 7);
  g_object_class_install_property(
      gobject_class, PROP_COST,
      g_param_spec_enum("cost", "Cost", "Matching cost summed over the baselines in inverse depth",
                        GST_TYPE_MULTIVIEW_STEREO_COST, int(Cost::Zncc), kParamReadWriteReady));
  install_int(gobject_class, PROP_BEST_VIEWS, "best-views", "Best views",
              "Best-scoring views besides the reference averaged per plane (occlusion); 0 = all but one",
              0, 15, 0);
  install_double(gobject_class, PROP_MIN_SCORE, "min-score", "Minimum score",
                 "Smallest combined score (correlation, -1..1) of a depth; below it the pixel has none", -1, 1, 0.5);
  install_double(gobject_class, PROP_MIN_MARGIN, "min-margin", "Minimum margin",
                 "Least score margin of the best plane over the second local maximum; below it no depth",
                 0, 2, 0.05);
  install_double(gobject_class, PROP_MIN_VIEW_SCORE, "min-view-score", "Minimum view score",
                 "Least score of each kept view at the chosen plane (multi-view consistency); below it no depth",
                 -1, 1, 0.4);
  install_double(gobject_class, PROP_MIN_TEXTURE, "min-texture", "Minimum texture",
                 "Least standard deviation of the reference window, 8-bit DN; flatter windows have no depth",
                 0, 255, 2);
  install_int(gobject_class, PROP_SPECKLE_SIZE, "speckle-size", "Speckle size",
              "Connected regions of fewer depths than this are removed as false matches; 0 or 1 = off",
              0, 1000000, 100);
  g_object_class_install_property(
      gobject_class, PROP_COARSE_TO_FINE,
      g_param_spec_boolean("coarse-to-fine", "Coarse to fine",
                           "Search each tile only near the planes a half-resolution sweep found; false = every plane",
                           TRUE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SLANT_CORRECTION,
      g_param_spec_boolean("slant-correction", "Slant correction",
                           "Correct the fronto-parallel window's depth bias on slanted surfaces from the depth gradient",
                           TRUE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_MAX_SKEW,
      g_param_spec_uint64("max-skew", "Maximum skew",
                          "Largest spread of the running times of one frame set, ns; unpaired frames are dropped",
                          0, G_MAXUINT64, 1000000, kParamReadWritePlaying));
  install_double(gobject_class, PROP_DEPTH_SCALE, "depth-scale", "Depth scale",
                 "Millimetres per level of the GRAY16_LE depth map (depth = depth-offset + depth-scale x level)",
                 1e-4, 100, 0.02);
  install_double(gobject_class, PROP_DEPTH_OFFSET, "depth-offset", "Depth offset",
                 "Depth of level 0 of the depth map, mm (level 0 itself means no depth)", 0, 1000000, 0);
  install_int(gobject_class, PROP_N_THREADS, "n-threads", "Threads",
              "Threads that share one frame set (tiles of the reference image)", 1, 64, 1);
  g_object_class_install_property(
      gobject_class, PROP_DROPPED_FRAMES,
      g_param_spec_uint64("dropped-frames", "Dropped frames",
                          "Frames dropped because they could not pair within max-skew (or their partners ended)", 0,
                          G_MAXUINT64, 0, kParamReadable));

  gst_element_class_add_static_pad_template_with_gtype(element_class, &sink_template, GST_TYPE_MULTIVIEW_STEREO_PAD);
  gst_element_class_add_static_pad_template_with_gtype(element_class, &src_template, GST_TYPE_AGGREGATOR_PAD);
  gst_element_class_add_static_pad_template(element_class, &cloud_template);
  gst_element_class_set_static_metadata(
      element_class, "Multi-baseline stereo over N views", "Filter/Converter/Video",
      "Pairs the frames of N calibrated cameras by timestamp and reconstructs depth with a multi-baseline plane "
      "sweep in inverse depth (001 eq. 7-9: SSSD or ZNCC over all baselines, best views per plane, sub-pixel): "
      "a GRAY16_LE depth map of the reference camera and an organized point cloud",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_MULTIVIEW_STEREO_COST, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_MULTIVIEW_STEREO_PAD, GstPluginAPIFlags(0));

  agg_class->start = GST_DEBUG_FUNCPTR(gst_multiview_stereo_start);
  agg_class->stop = GST_DEBUG_FUNCPTR(gst_multiview_stereo_stop);
  agg_class->aggregate = GST_DEBUG_FUNCPTR(gst_multiview_stereo_aggregate);
  agg_class->sink_event = GST_DEBUG_FUNCPTR(gst_multiview_stereo_sink_event);
  agg_class->update_src_caps = GST_DEBUG_FUNCPTR(gst_multiview_stereo_update_src_caps);

  GST_DEBUG_CATEGORY_INIT(gst_multiview_stereo_debug, "multiviewstereo", 0, "multi-baseline stereo");
}
