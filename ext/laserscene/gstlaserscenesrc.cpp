// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-laserscenesrc
 *
 * A synthetic camera for laser triangulation: it renders physically plausible laser images of
 * a described scene and tells the exact truth about every frame.
 *
 * - `scene=pipe` (002, PIRATE): a cone laser (002 eq. 3-5, Table I: half angle 17.4 deg, base
 *   distance t_z 76.3 mm, optional misalignment t_x, t_y, phi, omega) inside a pipe (radius,
 *   axis offset and tilt, ovality, a dent), the sensor moving along the pipe at `speed`, seen by
 *   the 002 camera (f = 375.5 px at 640x480, barrel distortion) or a calibration file.
 *   Optional: the undiffracted centre spot with stray-light glow (002 III.A), the angular sector
 *   blocked by the camera wiring (002 Fig. 7).
 * - `scene=conveyor` (000): a line-laser sheet over boxes, calibration slabs and a bottle with
 *   buds moving on a belt at `speed`, seen by a tilted camera (`camera=left|right` or
 *   `camera-pose`), with laser shadowing and camera occlusion.
 * - `scene=plane`: a flat target (optionally a checkerboard) at one or a cycle of poses, lit by
 *   the cone, by the line laser or unlit: camera, mirror and cone/laser-plane calibration views.
 *
 * The stripe is a Gaussian of `stripe-sigma` px across the exact projected curve, area-
 * integrated over each pixel, with peak level, saturation, speckle, ambient light with a
 * gradient and sensor noise; a `seed` makes every frame bit-identical between runs.
 *
 * Every buffer carries a Laser3dSceneTruthMeta and (with `truth-messages`) the element posts a
 * `laserscene-truth` element message with the same fields: the scene kind, frame numbers, PTS,
 * the camera (at the output size), the cone sensor, the pipe, the conveyor objects, the plane
 * pose, the image model; laser3d::scene_params_from_structure() turns it back into the
 * parameters, and laser3d::Scene::truth() gives the exact curve (docs/elements/laserscenesrc.md).
 *
 * Timestamps are a camera's: PTS = frame number x frame duration (live: plus the running time at
 * which streaming started, and frames are paced by the clock), duration set, offsets = frame
 * numbers. `cache-frames=N` renders N frames once and replays them with fresh timestamps.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 laserscenesrc scene=pipe num-buffers=1 ! pngenc ! filesink location=pipe.png
 * gst-launch-1.0 laserscenesrc scene=pipe dent-depth=3 pipe-offset-x=4 pipe-tilt-y=2 \
 *     spot-level=200 glow-level=20 occluded-start=80 occluded-width=12 ! \
 *     video/x-raw,format=YUY2,width=640,height=480,framerate=15/1 ! videoconvert ! autovideosink
 * gst-launch-1.0 laserscenesrc scene=conveyor conveyor-preset=bottle num-buffers=120 ! \
 *     videoconvert ! autovideosink
 * gst-launch-1.0 laserscenesrc scene=plane plane-laser=none checkerboard-cols=9 \
 *     checkerboard-rows=6 plane-poses="300,0,0;320,15,0;340,0,-15" num-buffers=3 ! \
 *     pngenc ! multifilesink location=view%02d.png
 * ]|
 */
#include "gstlaserscenesrc.h"

#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/scene_structure.h>
#include <laser3d/simulation/scene_parameters.h>
#include <laser3d/simulation/scene.h>

#include <gst/video/video.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_laser_scene_src_debug);
#define GST_CAT_DEFAULT gst_laser_scene_src_debug

using namespace laser3d;

namespace {

enum class CameraPreset { Left, Right, Oblique };

/* The values of the table's properties (laser3d/simulation/scene_parameters.h): every row at
 * its default, ambient at -1 (the scene's default, resolved in build_params()). */
SceneParams table_defaults() {
  SceneParams p;
  for (const SceneParameter &row : scene_parameter_rows())
    row.set(p, row.has_automatic ? -1 : row.fallback);
  return p;
}

/* Everything the properties set; guarded by the object lock. The streaming thread takes a
 * copy whenever `generation` changed. */
struct Settings {
  SceneKind scene = SceneKind::Pipe;
  bool is_live = false;
  guint cache_frames = 0;
  bool truth_messages = true;
  std::string camera_file, sensor_file, scene_file;
  SceneParams values = table_defaults(); /* the table's rows only */
  ConveyorPreset preset = ConveyorPreset::Mixed;
  CameraPreset camera = CameraPreset::Left;
  std::string camera_pose;
  std::string plane_poses;
  PlaneLaser plane_laser = PlaneLaser::Cone;
  guint64 generation = 1;
};

/* Streaming-thread state, set up in start() and set_caps(), released in stop(). */
struct State {
  Settings active;
  guint64 active_generation = 0;
  std::optional<CameraModel> file_camera;
  std::optional<ConeSensor> file_sensor;
  bool have_info = false;
  GstVideoInfo info;
  SceneFormat format = SceneFormat::Gray8;
  std::unique_ptr<Scene> scene;
  StructurePtr truth_template; /* the parameter fields of every truth structure */
  std::vector<BufferPtr> cache; /* rendered frames, replayed when cache-frames > 0 */
  std::vector<FrameTruth> cache_truth;
  std::vector<float> luma;
  guint64 frame = 0; /* next output frame number */
  GstClockTime live_base = GST_CLOCK_TIME_NONE;
};

}  // namespace

struct _GstLaserSceneSrc {
  GstPushSrc parent;
  Settings settings;           /* object lock */
  GstClockTime frame_duration; /* object lock: of the negotiated caps, for the latency query */
  State state;                 /* streaming thread */
};

enum {
  PROP_0,
  PROP_SCENE,
  PROP_IS_LIVE,
  PROP_CACHE_FRAMES,
  PROP_TRUTH_MESSAGES,
  PROP_CAMERA_FILE,
  PROP_SENSOR_FILE,
  PROP_SCENE_FILE,
  PROP_CONVEYOR_PRESET,
  PROP_CAMERA,
  PROP_CAMERA_POSE,
  PROP_PLANE_POSES,
  PROP_PLANE_LASER,
  PROP_FIRST_ROW, /* the scene parameter table, in its order */
};

namespace {

LASER3D_DEFINE_ENUM_TYPE(scene_kind_type, "GstLaserSceneKind",
      {int(SceneKind::Pipe), "Cone laser inside a pipe (002)", "pipe"},
      {int(SceneKind::Conveyor), "Line laser over objects on a conveyor (000)", "conveyor"},
      {int(SceneKind::Plane), "Flat target / checkerboard for calibration", "plane"})

LASER3D_DEFINE_ENUM_TYPE(conveyor_preset_type, "GstLaserSceneConveyorPreset",
      {int(ConveyorPreset::Mixed), "Two boxes and a bottle with buds", "mixed"},
      {int(ConveyorPreset::Blocks), "Three boxes of 20, 40 and 60 mm", "blocks"},
      {int(ConveyorPreset::Bottle), "One bottle with mushroom buds", "bottle"},
      {int(ConveyorPreset::Slabs), "Calibration slabs of 10, 25, 40, 60 mm across the belt", "slabs"},
      {int(ConveyorPreset::Empty), "The bare belt", "empty"},
      {int(ConveyorPreset::Edges), "Boxes of 10, 25 and 40 mm across the belt (part edges)", "edges"})

LASER3D_DEFINE_ENUM_TYPE(camera_preset_type, "GstLaserSceneCamera",
      {int(CameraPreset::Left), "Upstream of the sheet (y < 0) looking toward +y", "left"},
      {int(CameraPreset::Right), "Downstream of the sheet (y > 0) looking back", "right"},
      {int(CameraPreset::Oblique), "Upstream and 200 mm to the side, looking across the objects", "oblique"})

LASER3D_DEFINE_ENUM_TYPE(plane_laser_type, "GstLaserScenePlaneLaser",
      {int(PlaneLaser::None), "Unlit (camera calibration views)", "none"},
      {int(PlaneLaser::Cone), "The cone laser: rings (002 III.C)", "cone"},
      {int(PlaneLaser::Line), "The conveyor rig's line laser (laser-plane calibration)", "line"})

#define LASERSCENE_CAPS                                                                     \
  "video/x-raw, format = (string) { GRAY8, GRAY16_LE, YUY2 }, width = (int) [ 16, 16384 ], " \
  "height = (int) [ 16, 16384 ], framerate = (fraction) [ 1/10000, 1000/1 ], "             \
  "pixel-aspect-ratio = (fraction) 1/1"

GstStaticPadTemplate src_template =
    GST_STATIC_PAD_TEMPLATE("src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS(LASERSCENE_CAPS));

/* ---- the scene parameter table as GObject properties: the same key, range and default;
 * a row with an automatic value also takes -1 (the scene's default) */
double property_minimum(const SceneParameter &row) {
  return row.has_automatic ? -1 : row.minimum;
}

double property_default(const SceneParameter &row) {
  return row.has_automatic ? -1 : row.fallback;
}

void install_scene_parameter_properties(GObjectClass *klass, guint first_id, GParamFlags flags) {
  guint id = first_id;
  for (const SceneParameter &row : scene_parameter_rows()) {
    GParamSpec *spec = nullptr;
    switch (row.type) {
      case SceneParameterType::Real:
        spec = g_param_spec_double(row.key, row.nick, row.blurb, property_minimum(row),
                                   row.maximum, property_default(row), flags);
        break;
      case SceneParameterType::Int:
        spec = g_param_spec_int(row.key, row.nick, row.blurb, int(property_minimum(row)),
                                int(row.maximum), int(property_default(row)), flags);
        break;
      case SceneParameterType::UInt:
        spec = g_param_spec_uint(row.key, row.nick, row.blurb, guint(property_minimum(row)),
                                 guint(row.maximum), guint(property_default(row)), flags);
        break;
    }
    g_object_class_install_property(klass, id++, spec);
  }
}

void set_row_from_value(const SceneParameter &row, SceneParams &values, const GValue *value) {
  switch (row.type) {
    case SceneParameterType::Real: row.set(values, g_value_get_double(value)); break;
    case SceneParameterType::Int: row.set(values, g_value_get_int(value)); break;
    case SceneParameterType::UInt: row.set(values, g_value_get_uint(value)); break;
  }
}

void set_value_from_row(const SceneParameter &row, const SceneParams &values, GValue *value) {
  switch (row.type) {
    case SceneParameterType::Real: g_value_set_double(value, row.get(values)); break;
    case SceneParameterType::Int: g_value_set_int(value, int(row.get(values))); break;
    case SceneParameterType::UInt: g_value_set_uint(value, guint(row.get(values))); break;
  }
}

/* The scene parameters the settings describe (files loaded in start()). Throws
 * CalibrationError (scene file) or std::invalid_argument (inconsistent values). */
SceneParams build_params(const Settings &s, const State &st) {
  SceneParams p = SceneParams::defaults(s.scene);
  p.plane.laser = s.plane_laser;
  for (const SceneParameter &row : scene_parameter_rows()) row.set(p, row.get(s.values));
  if (st.file_sensor) p.cone = *st.file_sensor;
  p.conveyor.objects = ConveyorParams::preset(s.preset);
  if (!s.camera_pose.empty()) {
    const auto pose = CameraPose::parse(s.camera_pose);
    if (!pose)
      throw std::invalid_argument("camera-pose '" + s.camera_pose +
                                  "': expected x,y,z,yaw,pitch,roll (mm, deg)");
    p.conveyor.camera = *pose;
  } else {
    p.conveyor.camera =
        s.camera == CameraPreset::Right     ? CameraPose::conveyor_right()
        : s.camera == CameraPreset::Oblique ? CameraPose::conveyor_oblique()
                                            : CameraPose::conveyor_left();
  }
  if (!s.plane_poses.empty()) {
    const auto poses = PlanePose::parse_list(s.plane_poses);
    if (!poses)
      throw std::invalid_argument("plane-poses '" + s.plane_poses +
                                  "': expected distance,tilt_x,tilt_y[,offset_x,offset_y];...");
    p.plane.poses = *poses;
  }
  if (!s.scene_file.empty()) p.load_scene_file(s.scene_file);
  /* ambient = -1: the default of the scene the file may have chosen */
  const bool file_ambient = p.image.ambient >= 0;
  if (!file_ambient) {
    if (p.kind == SceneKind::Plane)
      p.image.ambient = p.plane.board.enabled() ? 160 : 12;
    else
      p.image.ambient = p.kind == SceneKind::Conveyor ? 12 : 4;
  }
  p.camera = st.file_camera ? *st.file_camera
                            : (p.uses_conveyor_rig() ? conveyor_camera() : pirate_camera());
  return p;
}

GstClockTime frame_time(guint64 frame, const GstVideoInfo &info) {
  return gst_util_uint64_scale(frame, guint64(GST_VIDEO_INFO_FPS_D(&info)) * GST_SECOND,
                               guint64(GST_VIDEO_INFO_FPS_N(&info)));
}

}  // namespace

#define gst_laser_scene_src_parent_class parent_class
G_DEFINE_TYPE(GstLaserSceneSrc, gst_laser_scene_src, GST_TYPE_PUSH_SRC);
GST_ELEMENT_REGISTER_DEFINE(laserscenesrc, "laserscenesrc", GST_RANK_NONE,
                            GST_TYPE_LASER_SCENE_SRC);

static void gst_laser_scene_src_set_property(GObject *object, guint prop_id, const GValue *value,
                                             GParamSpec *pspec) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(object);
  bool live_changed = false;
  gboolean live = FALSE;
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_SCENE: s.scene = SceneKind(g_value_get_enum(value)); break;
    case PROP_IS_LIVE:
      s.is_live = g_value_get_boolean(value);
      live_changed = true;
      live = s.is_live;
      break;
    case PROP_CACHE_FRAMES: s.cache_frames = g_value_get_uint(value); break;
    case PROP_TRUTH_MESSAGES: s.truth_messages = g_value_get_boolean(value); break;
    case PROP_CAMERA_FILE: s.camera_file = string_from_value(value); break;
    case PROP_SENSOR_FILE: s.sensor_file = string_from_value(value); break;
    case PROP_SCENE_FILE: s.scene_file = string_from_value(value); break;
    case PROP_CONVEYOR_PRESET: s.preset = ConveyorPreset(g_value_get_enum(value)); break;
    case PROP_CAMERA: s.camera = CameraPreset(g_value_get_enum(value)); break;
    case PROP_CAMERA_POSE: s.camera_pose = string_from_value(value); break;
    case PROP_PLANE_POSES: s.plane_poses = string_from_value(value); break;
    case PROP_PLANE_LASER: s.plane_laser = PlaneLaser(g_value_get_enum(value)); break;
    default:
      if (prop_id >= PROP_FIRST_ROW && prop_id < PROP_FIRST_ROW + scene_parameter_count()) {
        set_row_from_value(scene_parameters_begin()[prop_id - PROP_FIRST_ROW], s.values, value);
        break;
      }
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  s.generation++;
  GST_OBJECT_UNLOCK(self);
  if (live_changed) gst_base_src_set_live(GST_BASE_SRC(self), live);
}

static void gst_laser_scene_src_get_property(GObject *object, guint prop_id, GValue *value,
                                             GParamSpec *pspec) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_SCENE: g_value_set_enum(value, int(s.scene)); break;
    case PROP_IS_LIVE: g_value_set_boolean(value, s.is_live); break;
    case PROP_CACHE_FRAMES: g_value_set_uint(value, s.cache_frames); break;
    case PROP_TRUTH_MESSAGES: g_value_set_boolean(value, s.truth_messages); break;
    case PROP_CAMERA_FILE: g_value_set_string(value, s.camera_file.c_str()); break;
    case PROP_SENSOR_FILE: g_value_set_string(value, s.sensor_file.c_str()); break;
    case PROP_SCENE_FILE: g_value_set_string(value, s.scene_file.c_str()); break;
    case PROP_CONVEYOR_PRESET: g_value_set_enum(value, int(s.preset)); break;
    case PROP_CAMERA: g_value_set_enum(value, int(s.camera)); break;
    case PROP_CAMERA_POSE: g_value_set_string(value, s.camera_pose.c_str()); break;
    case PROP_PLANE_POSES: g_value_set_string(value, s.plane_poses.c_str()); break;
    case PROP_PLANE_LASER: g_value_set_enum(value, int(s.plane_laser)); break;
    default:
      if (prop_id >= PROP_FIRST_ROW && prop_id < PROP_FIRST_ROW + scene_parameter_count()) {
        set_value_from_row(scene_parameters_begin()[prop_id - PROP_FIRST_ROW], s.values, value);
        break;
      }
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_laser_scene_src_finalize(GObject *object) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

/* (Re)builds the scene for the current settings and output size; posts an element error and
 * returns false when the settings are inconsistent. Streaming thread (or start/set_caps). */
static bool rebuild_scene(GstLaserSceneSrc *self) {
  State &st = self->state;
  GST_OBJECT_LOCK(self);
  st.active = self->settings;
  GST_OBJECT_UNLOCK(self);
  st.active_generation = st.active.generation;
  st.scene.reset();
  st.cache.clear();
  st.cache_truth.clear();
  if (!st.have_info) return true;
  try {
    const SceneParams params = build_params(st.active, st);
    st.scene = std::make_unique<Scene>(params, GST_VIDEO_INFO_WIDTH(&st.info),
                                       GST_VIDEO_INFO_HEIGHT(&st.info));
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return false;
  } catch (const std::exception &e) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("laserscenesrc: %s", e.what()), (nullptr));
    return false;
  }
  /* the truth structure's parameter fields, with the camera at the output size */
  SceneParams described = st.scene->params();
  described.camera = st.scene->camera();
  st.truth_template.reset(gst_structure_new_empty("laserscene-truth"));
  scene_params_to_structure(described, st.truth_template.get());
  st.luma.assign(size_t(GST_VIDEO_INFO_WIDTH(&st.info)) * size_t(GST_VIDEO_INFO_HEIGHT(&st.info)),
                 0.0f);
  GST_INFO_OBJECT(self, "scene %s at %dx%d", to_string(described.kind),
                  GST_VIDEO_INFO_WIDTH(&st.info), GST_VIDEO_INFO_HEIGHT(&st.info));
  return true;
}

static gboolean gst_laser_scene_src_start(GstBaseSrc *src) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(src);
  State &st = self->state;
  GST_OBJECT_LOCK(self);
  const std::string camera_file = self->settings.camera_file;
  const std::string sensor_file = self->settings.sensor_file;
  const std::string scene_file = self->settings.scene_file;
  GST_OBJECT_UNLOCK(self);
  st = State{};
  try {
    if (!camera_file.empty()) st.file_camera = load_camera_model(camera_file);
    if (!sensor_file.empty()) st.file_sensor = load_cone_sensor(sensor_file);
    if (!scene_file.empty()) {
      SceneParams probe; /* reads the whole file now so a bad file stops the pipeline at once */
      probe.load_scene_file(scene_file);
    }
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return FALSE;
  }
  return TRUE;
}

static gboolean gst_laser_scene_src_stop(GstBaseSrc *src) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(src);
  self->state = State{};
  GST_OBJECT_LOCK(self);
  self->frame_duration = GST_CLOCK_TIME_NONE;
  GST_OBJECT_UNLOCK(self);
  return TRUE;
}

static GstCaps *gst_laser_scene_src_fixate(GstBaseSrc *src, GstCaps *caps) {
  return GST_BASE_SRC_CLASS(parent_class)->fixate(src, fixate_synthetic_video_caps(caps, 30));
}

static gboolean gst_laser_scene_src_negotiate(GstBaseSrc *src) {
  if (GST_BASE_SRC_CLASS(parent_class)->negotiate(src)) return TRUE;
  post_source_negotiation_error(GST_ELEMENT(src), GST_BASE_SRC_PAD(src), "laserscenesrc");
  return FALSE;
}

static gboolean gst_laser_scene_src_set_caps(GstBaseSrc *src, GstCaps *caps) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(src);
  State &st = self->state;
  GstVideoInfo info;
  if (!gst_video_info_from_caps(&info, caps) || GST_VIDEO_INFO_FPS_N(&info) <= 0) {
    CapsPtr accepted(gst_pad_get_pad_template_caps(GST_BASE_SRC_PAD(src)));
    const std::string why = describe_caps_refusal("laserscenesrc: unusable caps", caps, accepted.get());
    GST_ELEMENT_ERROR(src, CORE, NEGOTIATION, ("%s", why.c_str()), (nullptr));
    return FALSE;
  }
  switch (GST_VIDEO_INFO_FORMAT(&info)) {
    case GST_VIDEO_FORMAT_GRAY8: st.format = SceneFormat::Gray8; break;
    case GST_VIDEO_FORMAT_GRAY16_LE: st.format = SceneFormat::Gray16; break;
    case GST_VIDEO_FORMAT_YUY2: st.format = SceneFormat::Yuy2; break;
    default: return FALSE; /* excluded by the template */
  }
  /* a new frame rate keeps the frame count; a new size needs a new scene */
  st.info = info;
  st.have_info = true;
  GST_OBJECT_LOCK(self);
  self->frame_duration = frame_time(1, info);
  GST_OBJECT_UNLOCK(self);
  return rebuild_scene(self) ? TRUE : FALSE;
}

static gboolean gst_laser_scene_src_query(GstBaseSrc *src, GstQuery *query) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(src);
  if (GST_QUERY_TYPE(query) == GST_QUERY_LATENCY) {
    /* a live source delivers a frame one frame duration after its exposure began (like a
     * camera); a non-live one has no latency. The maximum is unbounded: a frame is rendered when
     * it is due and nothing is ever overwritten while downstream is late (a camera's maximum is
     * its driver queue), as videotestsrc answers. A maximum of one frame left no room for a
     * sink's processing deadline (20 ms): "Pipeline construction is invalid, please add queues"
     * from `laserscenesrc is-live=true ! fakesink sync=true`. */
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

static void gst_laser_scene_src_get_times(GstBaseSrc *src, GstBuffer *buffer, GstClockTime *start,
                                          GstClockTime *end) {
  /* live: basesrc waits until the running time of the frame's PTS (the pacing of a camera) */
  if (gst_base_src_is_live(src) && GST_BUFFER_PTS_IS_VALID(buffer)) {
    *start = GST_BUFFER_PTS(buffer);
    *end = GST_BUFFER_DURATION_IS_VALID(buffer) ? *start + GST_BUFFER_DURATION(buffer)
                                                : GST_CLOCK_TIME_NONE;
  } else {
    *start = *end = GST_CLOCK_TIME_NONE;
  }
}

static gboolean gst_laser_scene_src_is_seekable(GstBaseSrc *src) {
  return !gst_base_src_is_live(src);
}

static gboolean gst_laser_scene_src_do_seek(GstBaseSrc *src, GstSegment *segment) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(src);
  State &st = self->state;
  segment->time = segment->start;
  if (st.have_info && GST_CLOCK_TIME_IS_VALID(segment->position)) {
    /* the first frame whose PTS is at or after the position */
    const GstVideoInfo &info = st.info;
    st.frame = gst_util_uint64_scale_ceil(segment->position, guint64(GST_VIDEO_INFO_FPS_N(&info)),
                                          guint64(GST_VIDEO_INFO_FPS_D(&info)) * GST_SECOND);
  } else {
    st.frame = 0;
  }
  return TRUE;
}

/* Renders frame `content` (scene time content * duration) into a new buffer. */
static GstBuffer *render_frame(GstLaserSceneSrc *self, guint64 content, FrameTruth *truth) {
  State &st = self->state;
  const GstVideoInfo &info = st.info;
  const double time_s = double(content) * GST_VIDEO_INFO_FPS_D(&info) / GST_VIDEO_INFO_FPS_N(&info);
  const int width = GST_VIDEO_INFO_WIDTH(&info), height = GST_VIDEO_INFO_HEIGHT(&info);
  st.scene->render(content, time_s, st.luma.data(), size_t(width), truth);
  GstBuffer *buffer = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  if (!buffer) return nullptr;
  GstMapInfo map;
  if (!gst_buffer_map(buffer, &map, GST_MAP_WRITE)) {
    gst_buffer_unref(buffer);
    return nullptr;
  }
  quantize_luma(st.luma.data(), size_t(width), width, height, st.format,
                map.data + GST_VIDEO_INFO_PLANE_OFFSET(&info, 0),
                size_t(GST_VIDEO_INFO_PLANE_STRIDE(&info, 0)));
  gst_buffer_unmap(buffer, &map);
  return buffer;
}

static void fill_truth(GstStructure *s, const State &st, guint64 frame, guint64 content,
                       const FrameTruth &truth, GstBuffer *buffer) {
  gst_structure_set(s, "frame", G_TYPE_UINT64, frame, "scene-frame", G_TYPE_UINT64, content,
                    "pts", G_TYPE_UINT64, GST_BUFFER_PTS(buffer), "duration", G_TYPE_UINT64,
                    GST_BUFFER_DURATION(buffer), "time", G_TYPE_DOUBLE, truth.time_s, "width",
                    G_TYPE_INT, GST_VIDEO_INFO_WIDTH(&st.info), "height", G_TYPE_INT,
                    GST_VIDEO_INFO_HEIGHT(&st.info), "pose-index", G_TYPE_INT, truth.pose_index,
                    "curves", G_TYPE_INT, int(truth.curves.size()), "points", G_TYPE_INT,
                    int(truth.point_count()), "spot-visible", G_TYPE_BOOLEAN,
                    truth.spot_pixel.has_value(), "spot-x", G_TYPE_DOUBLE,
                    truth.spot_pixel ? truth.spot_pixel->x() : 0.0, "spot-y", G_TYPE_DOUBLE,
                    truth.spot_pixel ? truth.spot_pixel->y() : 0.0, nullptr);
  if (st.scene && st.scene->params().kind == SceneKind::Pipe) {
    /* the lit ring's truth along a run (docs/elements/laserscenesrc.md) */
    const RingTruth &r = truth.ring;
    gst_structure_set(s, "ring-lit", G_TYPE_BOOLEAN, r.lit, "ring-position", G_TYPE_DOUBLE,
                      r.position_mm, "ring-ovality", G_TYPE_DOUBLE, r.ovality,
                      "ring-ovality-angle", G_TYPE_DOUBLE, r.ovality_angle_deg,
                      "ring-deepest-dent", G_TYPE_DOUBLE, r.deepest_dent_mm,
                      "ring-deepest-dent-angle", G_TYPE_DOUBLE, r.deepest_dent_angle_deg, nullptr);
  }
}

static gboolean copy_field(GQuark field, const GValue *value, gpointer target) {
  gst_structure_id_set_value(static_cast<GstStructure *>(target), field, value);
  return TRUE;
}

static GstFlowReturn gst_laser_scene_src_create(GstPushSrc *src, GstBuffer **out) {
  GstLaserSceneSrc *self = GST_LASER_SCENE_SRC(src);
  State &st = self->state;
  if (!st.have_info) return GST_FLOW_NOT_NEGOTIATED;
  GST_OBJECT_LOCK(self);
  const bool changed = self->settings.generation != st.active_generation;
  GST_OBJECT_UNLOCK(self);
  if ((changed || !st.scene) && !rebuild_scene(self)) return GST_FLOW_ERROR;

  const GstVideoInfo &info = st.info;
  const guint64 frame = st.frame;
  const guint cache_frames = st.active.cache_frames;
  const guint64 content = cache_frames ? frame % cache_frames : frame;

  GstBuffer *buffer = nullptr;
  FrameTruth truth;
  if (cache_frames && content < st.cache.size()) {
    /* replay: the cached memory, shared read-only, in a fresh buffer */
    buffer = gst_buffer_new();
    gst_buffer_append_memory(buffer, gst_buffer_get_memory(st.cache[content].get(), 0));
    truth = st.cache_truth[content];
  } else {
    buffer = render_frame(self, content, &truth);
    if (!buffer) {
      GST_ELEMENT_ERROR(self, RESOURCE, FAILED, ("laserscenesrc: cannot allocate a frame"), (nullptr));
      return GST_FLOW_ERROR;
    }
    if (cache_frames && content == st.cache.size()) {
      /* the cache holds the memory in a buffer of its own: the pushed one stays writable */
      GstBuffer *kept = gst_buffer_new();
      gst_buffer_append_memory(kept, gst_buffer_get_memory(buffer, 0));
      st.cache.emplace_back(kept);
      st.cache_truth.push_back(truth);
    }
  }

  /* a camera's timestamps: frame n at n x duration; live: from the running time at which
   * streaming started, paced by the clock through get_times() */
  GstClockTime base = 0;
  if (gst_base_src_is_live(GST_BASE_SRC(src))) {
    if (!GST_CLOCK_TIME_IS_VALID(st.live_base)) {
      st.live_base = 0;
      GstClock *clock = gst_element_get_clock(GST_ELEMENT(src));
      if (clock) {
        const GstClockTime now = gst_clock_get_time(clock);
        const GstClockTime base_time = gst_element_get_base_time(GST_ELEMENT(src));
        if (now > base_time) st.live_base = now - base_time;
        gst_object_unref(clock);
      }
    }
    base = st.live_base;
  }
  const GstClockTime pts = frame_time(frame, info), next = frame_time(frame + 1, info);
  GST_BUFFER_PTS(buffer) = base + pts;
  GST_BUFFER_DTS(buffer) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION(buffer) = next - pts;
  GST_BUFFER_OFFSET(buffer) = frame;
  GST_BUFFER_OFFSET_END(buffer) = frame + 1;

  GstStructure *meta = add_structure_meta(buffer, kSceneTruthMeta);
  if (meta) {
    gst_structure_foreach(st.truth_template.get(), copy_field, meta);
    fill_truth(meta, st, frame, content, truth, buffer);
  }
  if (st.active.truth_messages) {
    GstStructure *s = gst_structure_copy(st.truth_template.get());
    fill_truth(s, st, frame, content, truth, buffer);
    gst_element_post_message(GST_ELEMENT(src), gst_message_new_element(GST_OBJECT(src), s));
  }
  st.frame = frame + 1;
  *out = buffer;
  return GST_FLOW_OK;
}

static void gst_laser_scene_src_class_init(GstLaserSceneSrcClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseSrcClass *base_class = GST_BASE_SRC_CLASS(klass);
  GstPushSrcClass *push_class = GST_PUSH_SRC_CLASS(klass);

  gobject_class->set_property = gst_laser_scene_src_set_property;
  gobject_class->get_property = gst_laser_scene_src_get_property;
  gobject_class->finalize = gst_laser_scene_src_finalize;

  g_object_class_install_property(
      gobject_class, PROP_SCENE,
      g_param_spec_enum("scene", "Scene",
                        "What to render: a pipe, a conveyor or a calibration target.",
                        scene_kind_type(), int(SceneKind::Pipe), kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_IS_LIVE,
      g_param_spec_boolean("is-live", "Is live",
                           "Behave like a live camera, frames paced by the clock.",
                           FALSE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_CACHE_FRAMES,
      g_param_spec_uint("cache-frames", "Cache frames",
                        "Frames rendered once and replayed cyclically, 0 = render every frame.",
                        0, 3600, 0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_TRUTH_MESSAGES,
      g_param_spec_boolean("truth-messages", "Truth messages",
                           "Post a laserscene-truth element message for every frame.",
                           TRUE, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_CAMERA_FILE,
      g_param_spec_string("camera-file", "Camera file",
                          "Camera calibration file (OpenCV YAML/XML), empty = the scene's camera.",
                          "", kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SENSOR_FILE,
      g_param_spec_string("sensor-file", "Sensor file",
                          "Cone sensor file that replaces the cone-* properties when set.",
                          "", kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SCENE_FILE,
      g_param_spec_string("scene-file", "Scene file",
                          "Scene description file (YAML) whose keys override the properties.",
                          "", kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_CONVEYOR_PRESET,
      g_param_spec_enum("conveyor-preset", "Conveyor preset",
                        "Objects on the belt, unless scene-file lists them.",
                        conveyor_preset_type(), int(ConveyorPreset::Mixed), kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_CAMERA,
      g_param_spec_enum("camera", "Camera",
                        "Conveyor camera preset, upstream or downstream of the light sheet.",
                        camera_preset_type(), int(CameraPreset::Left), kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_CAMERA_POSE,
      g_param_spec_string("camera-pose", "Camera pose",
                          "Conveyor camera pose 'x,y,z,yaw,pitch,roll' (mm, deg), empty = the "
                          "preset.",
                          "", kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_PLANE_POSES,
      g_param_spec_string("plane-poses", "Plane poses",
                          "Target poses 'distance,tilt_x,tilt_y[,offset_x,offset_y];...' (mm, "
                          "deg), one per frame in turn.",
                          "", kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_PLANE_LASER,
      g_param_spec_enum("plane-laser", "Plane laser",
                        "What lights the calibration target.",
                        plane_laser_type(), int(PlaneLaser::Cone), kParamReadWritePlaying));
  install_scene_parameter_properties(gobject_class, PROP_FIRST_ROW, kParamReadWritePlaying);

  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Synthetic laser scene camera", "Source/Video",
      "Renders laser triangulation scenes (cone laser in a pipe, line laser over a conveyor, "
      "calibration planes and checkerboards) with exact ground truth per frame",
      "gst-laser3d developers");

  base_class->start = gst_laser_scene_src_start;
  base_class->stop = gst_laser_scene_src_stop;
  base_class->fixate = gst_laser_scene_src_fixate;
  base_class->negotiate = gst_laser_scene_src_negotiate;
  base_class->set_caps = gst_laser_scene_src_set_caps;
  base_class->query = gst_laser_scene_src_query;
  base_class->get_times = gst_laser_scene_src_get_times;
  base_class->is_seekable = gst_laser_scene_src_is_seekable;
  base_class->do_seek = gst_laser_scene_src_do_seek;
  push_class->create = gst_laser_scene_src_create;

  gst_type_mark_as_plugin_api(scene_kind_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(conveyor_preset_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(camera_preset_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(plane_laser_type(), GstPluginAPIFlags(0));
  GST_DEBUG_CATEGORY_INIT(gst_laser_scene_src_debug, "laserscenesrc", 0,
                          "synthetic laser scenes");
}

static void gst_laser_scene_src_init(GstLaserSceneSrc *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  self->frame_duration = GST_CLOCK_TIME_NONE;
  gst_base_src_set_format(GST_BASE_SRC(self), GST_FORMAT_TIME);
  gst_base_src_set_live(GST_BASE_SRC(self), FALSE);
}
