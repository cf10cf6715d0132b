// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-rigscenesrc
 *
 * One board camera of 001's synthetic five-camera rig (laser3d::RigScene: five pinhole cameras
 * in a '+', 75 mm baselines, toed in, lens distortion, noise, a textured face at 0.4 m that
 * moves at `velocity-x/y/z`). Camera `rig-camera` is rendered at the buffer's time: the scene
 * time of a frame is its PTS, a running time of the pipeline. With the base time every board
 * of a rig shares (tools/laser3d-rig), a running time is one instant on the shared clock, so
 * five of these elements on five boards see one moving subject.
 *
 * - Free-running (`trigger-mode=false`): frames at the negotiated frame rate, like a camera;
 *   live (`is-live=true`) from the running time at which streaming started, paced by the clock.
 * - Triggered (`trigger-mode=true`, always live): nothing is produced until the action signal
 *   `trigger` (guint64 running time T, ns) asks for a frame; that frame is rendered for exactly
 *   T, gets PTS = T and leaves when the clock reaches T (a triggered camera delivers after its
 *   exposure). Triggers queue (at most 64).
 *
 * The scene is rendered at the negotiated size (the rig's intrinsics scaled to it): a 160x120
 * preview costs 1/16 of a 640x480 frame. Every buffer carries a Laser3dSceneTruthMeta named
 * `rigscene-truth` (and, with `truth-messages`, an element message with the same fields):
 * camera, frame, pts, duration, time-ns, width, height, velocity-x/y/z and subject-x/y/z (mm,
 * reference camera frame, at the frame's time), depth-centre-mm and `depth` (GBytes of
 * width x height float32 mm, z in this camera's frame, NaN where nothing is hit).
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 rigscenesrc rig-camera=2 num-buffers=1 ! \
 *     video/x-raw,width=320,height=240 ! pngenc ! filesink location=cam2.png
 * gst-launch-1.0 rigscenesrc rig-camera=0 is-live=true samples=1 edge-samples=1 ! \
 *     video/x-raw,width=160,height=120,framerate=10/1 ! videoconvert ! autovideosink
 * ]|
 */
#include "gstrigscenesrc.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/meta.h>
#include <laser3d/simulation/rig_scene.h>

#include <gst/video/video.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <memory>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_rig_scene_src_debug);
#define GST_CAT_DEFAULT gst_rig_scene_src_debug

using namespace laser3d;

namespace {

constexpr size_t kMaxPendingTriggers = 64;

/* Everything the properties set; object lock. */
struct RigSettings {
  int camera = 0;
  bool trigger_mode = false;
  bool is_live = false;
  bool truth_messages = true;
  double velocity[3] = {0, 0, 0};
  int samples = 2, edge_samples = 6;
  guint seed = 1;
  double read_noise = 1.0;
  int threads = 1;
  guint64 generation = 1;
};

/* Streaming-thread state, set up in set_caps(), released in stop(). */
struct RigState {
  RigSettings active;
  guint64 active_generation = 0;
  bool have_info = false;
  GstVideoInfo info;
  std::unique_ptr<RigScene> scene;
  guint64 frame = 0;
  GstClockTime live_base = GST_CLOCK_TIME_NONE;
};

/* Commanded instants; object lock, `trigger_cond` signals a new one or flushing. */
struct TriggerQueue {
  std::deque<GstClockTime> times;
  bool flushing = false;
  GstClockID wait_id = nullptr; /* the clock wait of wait_for_frame_time(), unscheduled by unlock */
};

}  // namespace

struct _GstRigSceneSrc {
  GstPushSrc parent;
  RigSettings settings;        /* object lock */
  TriggerQueue triggers;       /* object lock */
  GCond trigger_cond;
  GstClockTime frame_duration; /* object lock */
  RigState state;              /* streaming thread */
};

enum {
  PROP_0,
  PROP_RIG_CAMERA,
  PROP_TRIGGER_MODE,
  PROP_IS_LIVE,
  PROP_TRUTH_MESSAGES,
  PROP_VELOCITY_X,
  PROP_VELOCITY_Y,
  PROP_VELOCITY_Z,
  PROP_SAMPLES,
  PROP_EDGE_SAMPLES,
  PROP_SEED,
  PROP_READ_NOISE,
  PROP_THREADS,
};

namespace {

#define RIGSCENE_CAPS                                                                       \
  "video/x-raw, format = (string) { GRAY8, GRAY16_LE }, width = (int) [ 16, 4096 ], "       \
  "height = (int) [ 16, 4096 ], framerate = (fraction) [ 1/10000, 1000/1 ], "              \
  "pixel-aspect-ratio = (fraction) 1/1"

GstStaticPadTemplate rig_src_template =
    GST_STATIC_PAD_TEMPLATE("src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS(RIGSCENE_CAPS));

GstClockTime rig_frame_time(guint64 frame, const GstVideoInfo &info) {
  return gst_util_uint64_scale(frame, guint64(GST_VIDEO_INFO_FPS_D(&info)) * GST_SECOND,
                               guint64(GST_VIDEO_INFO_FPS_N(&info)));
}

RigSceneParams rig_params(const RigSettings &s, int width, int height) {
  RigSceneParams p = RigSceneParams::defaults(RigSceneMode::Face);
  p.width = width;
  p.height = height;
  p.velocity_mm_s = Eigen::Vector3d(s.velocity[0], s.velocity[1], s.velocity[2]);
  p.samples = s.samples;
  p.edge_samples = s.edge_samples;
  p.seed = s.seed;
  p.read_noise = s.read_noise;
  p.threads = s.threads;
  return p;
}

}  // namespace

#define gst_rig_scene_src_parent_class parent_class
G_DEFINE_TYPE(GstRigSceneSrc, gst_rig_scene_src, GST_TYPE_PUSH_SRC);
GST_ELEMENT_REGISTER_DEFINE(rigscenesrc, "rigscenesrc", GST_RANK_NONE, GST_TYPE_RIG_SCENE_SRC);

static void gst_rig_scene_src_set_property(GObject *object, guint prop_id, const GValue *value,
                                           GParamSpec *pspec) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(object);
  GST_OBJECT_LOCK(self);
  RigSettings &s = self->settings;
  switch (prop_id) {
    case PROP_RIG_CAMERA: s.camera = g_value_get_int(value); break;
    case PROP_TRIGGER_MODE: s.trigger_mode = g_value_get_boolean(value); break;
    case PROP_IS_LIVE: s.is_live = g_value_get_boolean(value); break;
    case PROP_TRUTH_MESSAGES: s.truth_messages = g_value_get_boolean(value); break;
    case PROP_VELOCITY_X: s.velocity[0] = g_value_get_double(value); break;
    case PROP_VELOCITY_Y: s.velocity[1] = g_value_get_double(value); break;
    case PROP_VELOCITY_Z: s.velocity[2] = g_value_get_double(value); break;
    case PROP_SAMPLES: s.samples = g_value_get_int(value); break;
    case PROP_EDGE_SAMPLES: s.edge_samples = g_value_get_int(value); break;
    case PROP_SEED: s.seed = g_value_get_uint(value); break;
    case PROP_READ_NOISE: s.read_noise = g_value_get_double(value); break;
    case PROP_THREADS: s.threads = g_value_get_int(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  s.generation++;
  const bool live = s.is_live || s.trigger_mode;
  GST_OBJECT_UNLOCK(self);
  if (prop_id == PROP_IS_LIVE || prop_id == PROP_TRIGGER_MODE)
    gst_base_src_set_live(GST_BASE_SRC(self), live);
}

static void gst_rig_scene_src_get_property(GObject *object, guint prop_id, GValue *value,
                                           GParamSpec *pspec) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(object);
  GST_OBJECT_LOCK(self);
  const RigSettings &s = self->settings;
  switch (prop_id) {
    case PROP_RIG_CAMERA: g_value_set_int(value, s.camera); break;
    case PROP_TRIGGER_MODE: g_value_set_boolean(value, s.trigger_mode); break;
    case PROP_IS_LIVE: g_value_set_boolean(value, s.is_live); break;
    case PROP_TRUTH_MESSAGES: g_value_set_boolean(value, s.truth_messages); break;
    case PROP_VELOCITY_X: g_value_set_double(value, s.velocity[0]); break;
    case PROP_VELOCITY_Y: g_value_set_double(value, s.velocity[1]); break;
    case PROP_VELOCITY_Z: g_value_set_double(value, s.velocity[2]); break;
    case PROP_SAMPLES: g_value_set_int(value, s.samples); break;
    case PROP_EDGE_SAMPLES: g_value_set_int(value, s.edge_samples); break;
    case PROP_SEED: g_value_set_uint(value, s.seed); break;
    case PROP_READ_NOISE: g_value_set_double(value, s.read_noise); break;
    case PROP_THREADS: g_value_set_int(value, s.threads); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_rig_scene_src_finalize(GObject *object) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(object);
  destroy_member(&self->settings);
  destroy_member(&self->triggers);
  destroy_member(&self->state);
  g_cond_clear(&self->trigger_cond);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

/* The action signal: queue a frame for running time `time_ns`. FALSE when not in trigger mode
 * or when kMaxPendingTriggers are already waiting. */
static gboolean gst_rig_scene_src_trigger(GstRigSceneSrc *self, guint64 time_ns) {
  GST_OBJECT_LOCK(self);
  const bool accepted = self->settings.trigger_mode && GST_CLOCK_TIME_IS_VALID(time_ns) &&
                        self->triggers.times.size() < kMaxPendingTriggers;
  if (accepted) {
    self->triggers.times.push_back(time_ns);
    g_cond_broadcast(&self->trigger_cond);
  }
  GST_OBJECT_UNLOCK(self);
  if (!accepted) GST_WARNING_OBJECT(self, "trigger for %" G_GUINT64_FORMAT " ns refused", time_ns);
  return accepted ? TRUE : FALSE;
}

static bool rebuild_rig_scene(GstRigSceneSrc *self) {
  RigState &st = self->state;
  GST_OBJECT_LOCK(self);
  st.active = self->settings;
  GST_OBJECT_UNLOCK(self);
  st.active_generation = st.active.generation;
  st.scene.reset();
  if (!st.have_info) return true;
  try {
    st.scene = std::make_unique<RigScene>(
        rig_params(st.active, GST_VIDEO_INFO_WIDTH(&st.info), GST_VIDEO_INFO_HEIGHT(&st.info)));
  } catch (const std::exception &e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("rigscenesrc: %s", e.what()), (nullptr));
    return false;
  }
  return true;
}

static gboolean gst_rig_scene_src_start(GstBaseSrc *src) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  self->state = RigState{};
  GST_OBJECT_LOCK(self);
  self->triggers = TriggerQueue{};
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static gboolean gst_rig_scene_src_stop(GstBaseSrc *src) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  self->state = RigState{};
  GST_OBJECT_LOCK(self);
  self->frame_duration = GST_CLOCK_TIME_NONE;
  self->triggers.times.clear();
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static gboolean gst_rig_scene_src_unlock(GstBaseSrc *src) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  GST_OBJECT_LOCK(self);
  self->triggers.flushing = true;
  if (self->triggers.wait_id) gst_clock_id_unschedule(self->triggers.wait_id);
  g_cond_broadcast(&self->trigger_cond);
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static gboolean gst_rig_scene_src_unlock_stop(GstBaseSrc *src) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  GST_OBJECT_LOCK(self);
  self->triggers.flushing = false;
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static GstCaps *gst_rig_scene_src_fixate(GstBaseSrc *src, GstCaps *caps) {
  return GST_BASE_SRC_CLASS(parent_class)->fixate(src, fixate_synthetic_video_caps(caps, 10));
}

static gboolean gst_rig_scene_src_negotiate(GstBaseSrc *src) {
  if (GST_BASE_SRC_CLASS(parent_class)->negotiate(src)) return TRUE;
  post_source_negotiation_error(GST_ELEMENT(src), GST_BASE_SRC_PAD(src), "rigscenesrc");
  return FALSE;
}

static gboolean gst_rig_scene_src_set_caps(GstBaseSrc *src, GstCaps *caps) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  RigState &st = self->state;
  GstVideoInfo info;
  if (!gst_video_info_from_caps(&info, caps) || GST_VIDEO_INFO_FPS_N(&info) <= 0) {
    CapsPtr accepted(gst_pad_get_pad_template_caps(GST_BASE_SRC_PAD(src)));
    const std::string why = describe_caps_refusal("rigscenesrc: unusable caps", caps, accepted.get());
    GST_ELEMENT_ERROR(src, CORE, NEGOTIATION, ("%s", why.c_str()), (nullptr));
    return FALSE;
  }
  st.info = info;
  st.have_info = true;
  GST_OBJECT_LOCK(self);
  self->frame_duration = rig_frame_time(1, info);
  GST_OBJECT_UNLOCK(self);
  return rebuild_rig_scene(self) ? TRUE : FALSE;
}

static gboolean gst_rig_scene_src_query(GstBaseSrc *src, GstQuery *query) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  if (GST_QUERY_TYPE(query) == GST_QUERY_LATENCY) {
    GST_OBJECT_LOCK(self);
    const GstClockTime frame = self->frame_duration;
    GST_OBJECT_UNLOCK(self);
    if (!GST_CLOCK_TIME_IS_VALID(frame)) return FALSE;
    const bool live = gst_base_src_is_live(src);
    gst_query_set_latency(query, live, live ? frame : 0, GST_CLOCK_TIME_NONE);
    return TRUE;
  }
  return GST_BASE_SRC_CLASS(parent_class)->query(src, query);
}

/* Live: waits until the clock reaches the frame's time (base time + PTS), as a camera delivers a
 * frame once exposed. Done here rather than through get_times(): basesrc shifts a pseudo-live
 * source's timestamps so that its first buffer is "now", which would separate the PTS from the
 * instant the frame was rendered for. Returns false when unlocked (flushing). */
static bool wait_for_frame_time(GstRigSceneSrc *self, GstClockTime pts) {
  GstClock *clock = gst_element_get_clock(GST_ELEMENT(self));
  if (!clock) return true;
  const GstClockTime due = gst_element_get_base_time(GST_ELEMENT(self)) + pts;
  GST_OBJECT_LOCK(self);
  if (self->triggers.flushing) {
    GST_OBJECT_UNLOCK(self);
    gst_object_unref(clock);
    return false;
  }
  GstClockID id = gst_clock_new_single_shot_id(clock, due);
  self->triggers.wait_id = id;
  GST_OBJECT_UNLOCK(self);
  const GstClockReturn ret = gst_clock_id_wait(id, nullptr);
  GST_OBJECT_LOCK(self);
  self->triggers.wait_id = nullptr;
  GST_OBJECT_UNLOCK(self);
  gst_clock_id_unref(id);
  gst_object_unref(clock);
  return ret != GST_CLOCK_UNSCHEDULED;
}

/* The PTS of the next frame: a commanded instant (trigger mode) or the next frame time. Returns
 * false when flushing. */
static bool next_frame_time(GstRigSceneSrc *self, GstClockTime *pts) {
  RigState &st = self->state;
  if (st.active.trigger_mode) {
    GST_OBJECT_LOCK(self);
    while (self->triggers.times.empty() && !self->triggers.flushing)
      g_cond_wait(&self->trigger_cond, GST_OBJECT_GET_LOCK(self));
    const bool flushing = self->triggers.flushing;
    if (!flushing) {
      *pts = self->triggers.times.front();
      self->triggers.times.pop_front();
    }
    GST_OBJECT_UNLOCK(self);
    return !flushing;
  }
  GstClockTime base = 0;
  if (gst_base_src_is_live(GST_BASE_SRC(self))) {
    if (!GST_CLOCK_TIME_IS_VALID(st.live_base)) {
      st.live_base = 0;
      GstClock *clock = gst_element_get_clock(GST_ELEMENT(self));
      if (clock) {
        const GstClockTime now = gst_clock_get_time(clock);
        const GstClockTime base_time = gst_element_get_base_time(GST_ELEMENT(self));
        if (now > base_time) st.live_base = now - base_time;
        gst_object_unref(clock);
      }
    }
    base = st.live_base;
  }
  *pts = base + rig_frame_time(st.frame, st.info);
  return true;
}

static GstBuffer *rig_buffer_from_view(const RigView &view, const GstVideoInfo &info) {
  GstBuffer *buffer = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  if (!buffer) return nullptr;
  GstMapInfo map;
  if (!gst_buffer_map(buffer, &map, GST_MAP_WRITE)) {
    gst_buffer_unref(buffer);
    return nullptr;
  }
  const size_t stride = size_t(GST_VIDEO_INFO_PLANE_STRIDE(&info, 0));
  guint8 *plane = map.data + GST_VIDEO_INFO_PLANE_OFFSET(&info, 0);
  const size_t w = size_t(view.width);
  if (GST_VIDEO_INFO_FORMAT(&info) == GST_VIDEO_FORMAT_GRAY16_LE) {
    const std::vector<uint16_t> px = view.gray16();
    for (int y = 0; y < view.height; ++y) {
      guint8 *row = plane + size_t(y) * stride;
      for (size_t x = 0; x < w; ++x) GST_WRITE_UINT16_LE(row + 2 * x, px[size_t(y) * w + x]);
    }
  } else {
    const std::vector<uint8_t> px = view.gray8();
    for (int y = 0; y < view.height; ++y)
      std::memcpy(plane + size_t(y) * stride, px.data() + size_t(y) * w, w);
  }
  gst_buffer_unmap(buffer, &map);
  return buffer;
}

static void fill_rig_truth(GstStructure *s, const RigState &st, const RigView &view,
                           GstBuffer *buffer, GBytes *depth) {
  const Eigen::Vector3d origin = st.scene->subject_origin(view.time_ns);
  const size_t centre = size_t(view.height / 2) * size_t(view.width) + size_t(view.width / 2);
  gst_structure_set(
      s, "camera", G_TYPE_INT, view.camera, "frame", G_TYPE_UINT64, GST_BUFFER_OFFSET(buffer),
      "pts", G_TYPE_UINT64, GST_BUFFER_PTS(buffer), "duration", G_TYPE_UINT64,
      GST_BUFFER_DURATION(buffer), "time-ns", G_TYPE_INT64, gint64(view.time_ns), "width",
      G_TYPE_INT, view.width, "height", G_TYPE_INT, view.height, "triggered", G_TYPE_BOOLEAN,
      st.active.trigger_mode, "velocity-x", G_TYPE_DOUBLE, st.active.velocity[0], "velocity-y",
      G_TYPE_DOUBLE, st.active.velocity[1], "velocity-z", G_TYPE_DOUBLE, st.active.velocity[2],
      "subject-x", G_TYPE_DOUBLE, origin.x(), "subject-y", G_TYPE_DOUBLE, origin.y(),
      "subject-z", G_TYPE_DOUBLE, origin.z(), "depth-centre-mm", G_TYPE_DOUBLE,
      double(view.depth_mm[centre]), "depth", G_TYPE_BYTES, depth, nullptr);
}

static GstFlowReturn gst_rig_scene_src_create(GstPushSrc *src, GstBuffer **out) {
  GstRigSceneSrc *self = GST_RIG_SCENE_SRC(src);
  RigState &st = self->state;
  if (!st.have_info) return GST_FLOW_NOT_NEGOTIATED;
  GST_OBJECT_LOCK(self);
  const bool changed = self->settings.generation != st.active_generation;
  GST_OBJECT_UNLOCK(self);
  if ((changed || !st.scene) && !rebuild_rig_scene(self)) return GST_FLOW_ERROR;

  GstClockTime pts = 0;
  if (!next_frame_time(self, &pts)) return GST_FLOW_FLUSHING;
  RigView view;
  try {
    view = st.scene->render(st.active.camera, gint64(pts));
  } catch (const std::exception &e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("rigscenesrc: %s", e.what()), (nullptr));
    return GST_FLOW_ERROR;
  }
  if (gst_base_src_is_live(GST_BASE_SRC(self)) && !wait_for_frame_time(self, pts))
    return GST_FLOW_FLUSHING;
  GstBuffer *buffer = rig_buffer_from_view(view, st.info);
  if (!buffer) {
    GST_ELEMENT_ERROR(self, RESOURCE, FAILED, ("rigscenesrc: cannot allocate a frame"), (nullptr));
    return GST_FLOW_ERROR;
  }
  const guint64 frame = st.frame;
  GST_BUFFER_PTS(buffer) = pts;
  GST_BUFFER_DTS(buffer) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION(buffer) = rig_frame_time(frame + 1, st.info) - rig_frame_time(frame, st.info);
  GST_BUFFER_OFFSET(buffer) = frame;
  GST_BUFFER_OFFSET_END(buffer) = frame + 1;

  GBytes *depth = g_bytes_new(view.depth_mm.data(), view.depth_mm.size() * sizeof(float));
  GstStructure *meta = add_structure_meta(buffer, kSceneTruthMeta);
  if (meta) fill_rig_truth(meta, st, view, buffer, depth);
  if (st.active.truth_messages) {
    GstStructure *s = gst_structure_new_empty("rigscene-truth");
    fill_rig_truth(s, st, view, buffer, depth);
    gst_element_post_message(GST_ELEMENT(src), gst_message_new_element(GST_OBJECT(src), s));
  }
  g_bytes_unref(depth);
  st.frame = frame + 1;
  *out = buffer;
  return GST_FLOW_OK;
}

static void gst_rig_scene_src_class_init(GstRigSceneSrcClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseSrcClass *base_class = GST_BASE_SRC_CLASS(klass);
  GstPushSrcClass *push_class = GST_PUSH_SRC_CLASS(klass);

  gobject_class->set_property = gst_rig_scene_src_set_property;
  gobject_class->get_property = gst_rig_scene_src_get_property;
  gobject_class->finalize = gst_rig_scene_src_finalize;

  g_object_class_install_property(
      gobject_class, PROP_RIG_CAMERA,
      g_param_spec_int("rig-camera", "Rig camera",
                       "Camera of the '+' to render: 0 centre, 1 left, 2 right, 3 top, 4 bottom.",
                       0, 4, 0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_TRIGGER_MODE,
      g_param_spec_boolean("trigger-mode", "Trigger mode",
                           "Render a frame only for the running times the trigger signal asks "
                           "for (implies live).",
                           FALSE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_IS_LIVE,
      g_param_spec_boolean("is-live", "Is live",
                           "Behave like a live camera, frames paced by the clock.", FALSE,
                           kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_TRUTH_MESSAGES,
      g_param_spec_boolean("truth-messages", "Truth messages",
                           "Post a rigscene-truth element message for every frame.", TRUE,
                           kParamReadWritePlaying));
  const char *axes[] = {"velocity-x", "velocity-y", "velocity-z"};
  const char *nicks[] = {"Velocity x", "Velocity y", "Velocity z"};
  const char *blurbs[] = {
      "Subject velocity along the reference camera's x (right), mm/s.",
      "Subject velocity along the reference camera's y (down), mm/s.",
      "Subject velocity along the reference camera's z (away from the rig), mm/s."};
  for (int i = 0; i < 3; ++i)
    g_object_class_install_property(
        gobject_class, PROP_VELOCITY_X + i,
        g_param_spec_double(axes[i], nicks[i], blurbs[i], -10000, 10000, 0,
                            kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_SAMPLES,
      g_param_spec_int("samples", "Samples", "Rays per pixel per axis (2: 2 x 2).", 1, 8, 2,
                       kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_EDGE_SAMPLES,
      g_param_spec_int("edge-samples", "Edge samples",
                       "Rays per pixel per axis where the samples disagree (silhouettes).", 1, 16,
                       6, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_SEED,
      g_param_spec_uint("seed", "Seed", "Noise seed: the same seed gives the same frames.", 0,
                        G_MAXUINT, 1, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_READ_NOISE,
      g_param_spec_double("read-noise", "Read noise", "Sensor read noise, DN (8-bit scale).", 0,
                          50, 1.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_THREADS,
      g_param_spec_int("threads", "Threads", "Rendering threads, 0 = one per hardware thread.",
                       0, 64, 1, kParamReadWritePlaying));

  /**
   * GstRigSceneSrc::trigger:
   * @src: the element
   * @time: running time (ns) of the frame to render
   *
   * Queues a frame for @time (trigger-mode only). Returns FALSE when refused.
   */
  g_signal_new_class_handler("trigger", G_TYPE_FROM_CLASS(klass),
                             GSignalFlags(G_SIGNAL_RUN_LAST | G_SIGNAL_ACTION),
                             G_CALLBACK(gst_rig_scene_src_trigger), nullptr, nullptr, nullptr,
                             G_TYPE_BOOLEAN, 1, G_TYPE_UINT64);

  gst_element_class_add_static_pad_template(element_class, &rig_src_template);
  gst_element_class_set_static_metadata(
      element_class, "Synthetic five-camera rig camera", "Source/Video",
      "Renders one camera of the synthetic five-camera face rig with exact depth per frame",
      "gst-laser3d developers");

  base_class->start = gst_rig_scene_src_start;
  base_class->stop = gst_rig_scene_src_stop;
  base_class->unlock = gst_rig_scene_src_unlock;
  base_class->unlock_stop = gst_rig_scene_src_unlock_stop;
  base_class->fixate = gst_rig_scene_src_fixate;
  base_class->negotiate = gst_rig_scene_src_negotiate;
  base_class->set_caps = gst_rig_scene_src_set_caps;
  base_class->query = gst_rig_scene_src_query;
  push_class->create = gst_rig_scene_src_create;

  GST_DEBUG_CATEGORY_INIT(gst_rig_scene_src_debug, "rigscenesrc", 0,
                          "synthetic five-camera rig");
}

static void gst_rig_scene_src_init(GstRigSceneSrc *self) {
  construct_member(&self->settings);
  construct_member(&self->triggers);
  construct_member(&self->state);
  g_cond_init(&self->trigger_cond);
  self->frame_duration = GST_CLOCK_TIME_NONE;
  gst_base_src_set_format(GST_BASE_SRC(self), GST_FORMAT_TIME);
  gst_base_src_set_live(GST_BASE_SRC(self), FALSE);
}
