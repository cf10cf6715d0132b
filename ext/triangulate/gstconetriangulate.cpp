// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-conetriangulate
 *
 * Turns polar laser profiles of the cone-laser pipe sensor (002, PIRATE) into metric points in
 * the camera frame and fits the pipe wall to every ring.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -m laserscenesrc scene=pipe num-buffers=10 ! polarmap ! laserpeak ! \
 *     conetriangulate ! fakesink
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/conetriangulate.md (the one
 * documentation source; gst-inspect-1.0 conetriangulate gives the one-line property summaries).
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstconetriangulate.h"

#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/pipe_fit_structure.h>
#include <laser3d/gst/scan_travel.h>

#include "cone_kernels.h"

#include <cmath>
#include <deque>
#include <optional>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_cone_triangulate_debug);
#define GST_CAT_DEFAULT gst_cone_triangulate_debug

using namespace laser3d;

namespace {

enum class ModelChoice { Auto, Aligned, Exact };

struct Settings {
  std::string sensor_file;
  std::string camera_file;
  int image_width = 0, image_height = 0;
  ModelChoice model = ModelChoice::Auto;
  bool fit = true;
  guint fit_window = 1;
  TravelSettings travel; /* position-source, speed, mm-per-offset, start-time */
  PipeFitOptions fit_options;
  bool post_messages = true;
  bool mark_outliers = true;
};

constexpr guint kMaxFitWindow = 256;

struct StoredRing {
  GstClockTime pts = GST_CLOCK_TIME_NONE;
  std::vector<Eigen::Vector3d> points;
};

/* Everything the streaming thread owns. */
struct State {
  ConeSensor sensor = ConeSensor::pirate_aligned();
  std::optional<CameraModel> camera;
  std::optional<ProfileInfo> profile;
  bool distorted_input = false;   /* positions are pixels of a distorted image */
  std::optional<PolarRays> rays;  /* undistorted input */
  triangulate::ConeTables tables;
  triangulate::Scratch scratch;
  std::vector<double> sample_angle_deg;
  bool full_circle = false;
  std::deque<StoredRing> history; /* older rings for fit-window, newest last */
  std::vector<RingPoint> ring_points;
  std::optional<PipeFit> last_fit; /* warm start of the next ring's fit */
  ScanTravel travel;               /* the sensor's travel along the pipe */
};

}  // namespace

struct _GstConeTriangulate {
  GstBaseTransform parent;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread (and start/stop) only */
};

enum {
  PROP_0,
  PROP_SENSOR_FILE,
  PROP_CAMERA_FILE,
  PROP_IMAGE_WIDTH,
  PROP_IMAGE_HEIGHT,
  PROP_MODEL,
  PROP_FIT,
  PROP_FIT_WINDOW,
  PROP_SPEED,
  PROP_PIPE_SHAPE,
  PROP_TILT_X,
  PROP_TILT_Y,
  PROP_TILT_SIGMA,
  PROP_NOMINAL_DIAMETER,
  PROP_OUTLIER_THRESHOLD,
  PROP_MIN_POINTS,
  PROP_POST_MESSAGES,
  PROP_MARK_OUTLIERS,
  PROP_POSITION_SOURCE,
  PROP_MM_PER_OFFSET,
  PROP_START_TIME,
};

#define GST_TYPE_CONE_TRIANGULATE_MODEL (cone_triangulate_model_get_type())
LASER3D_DEFINE_ENUM_TYPE(cone_triangulate_model_get_type, "GstConeTriangulateModel",
      {int(ModelChoice::Auto),
       "Eq. 10 when the cone apex is on the optical axis (t_x = t_y = 0, where it is exact), "
       "else the exact intersection",
       "auto"},
      {int(ModelChoice::Aligned),
       "002 eq. 10 in the projector-oriented frame (ignores t_x, t_y)", "aligned"},
      {int(ModelChoice::Exact), "Exact ray-cone intersection (002 eq. 3-5)", "exact"})

#define GST_TYPE_CONE_TRIANGULATE_SHAPE (cone_triangulate_shape_get_type())
LASER3D_DEFINE_ENUM_TYPE(cone_triangulate_shape_get_type, "GstConeTriangulatePipeShape",
      {int(PipeShape::Round),
       "Round cylinder; ellipticity of the ring is attributed to the sensor tilt", "round"},
      {int(PipeShape::Oval),
       "Cylinder with an elliptic (2nd harmonic) cross-section; tilt from the prior or the "
       "window",
       "oval"},
      {int(PipeShape::Auto),
       "Both, per ring: the oval model kept when the data support it (BIC with the tilt prior)",
       "auto"})

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS(LASER3D_PROFILE_CAPS));
static GstStaticPadTemplate src_template =
    GST_STATIC_PAD_TEMPLATE("src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            GST_STATIC_CAPS(LASER3D_CLOUD_CAPS
                                            ", organized = (boolean) true, frame = (string) "
                                            "camera, points = (int) [ 1, 4194304 ]"));

#define gst_cone_triangulate_parent_class parent_class
G_DEFINE_TYPE(GstConeTriangulate, gst_cone_triangulate, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE(conetriangulate, "conetriangulate", GST_RANK_NONE,
                            GST_TYPE_CONE_TRIANGULATE);

/* ---- properties ------------------------------------------------------------------------------ */

static void gst_cone_triangulate_set_property(GObject *object, guint prop_id, const GValue *value,
                                              GParamSpec *pspec) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_SENSOR_FILE: s.sensor_file = string_from_value(value); break;
    case PROP_CAMERA_FILE: s.camera_file = string_from_value(value); break;
    case PROP_IMAGE_WIDTH: s.image_width = g_value_get_int(value); break;
    case PROP_IMAGE_HEIGHT: s.image_height = g_value_get_int(value); break;
    case PROP_MODEL: s.model = ModelChoice(g_value_get_enum(value)); break;
    case PROP_FIT: s.fit = g_value_get_boolean(value); break;
    case PROP_FIT_WINDOW: s.fit_window = g_value_get_uint(value); break;
    case PROP_PIPE_SHAPE: s.fit_options.shape = PipeShape(g_value_get_enum(value)); break;
    case PROP_TILT_X: s.fit_options.tilt_x_deg = g_value_get_double(value); break;
    case PROP_TILT_Y: s.fit_options.tilt_y_deg = g_value_get_double(value); break;
    case PROP_TILT_SIGMA: s.fit_options.tilt_sigma_deg = g_value_get_double(value); break;
    case PROP_NOMINAL_DIAMETER: s.fit_options.nominal_diameter_mm = g_value_get_double(value); break;
    case PROP_OUTLIER_THRESHOLD: s.fit_options.tukey_k = g_value_get_double(value); break;
    case PROP_MIN_POINTS: s.fit_options.min_points = int(g_value_get_uint(value)); break;
    case PROP_POST_MESSAGES: s.post_messages = g_value_get_boolean(value); break;
    case PROP_MARK_OUTLIERS: s.mark_outliers = g_value_get_boolean(value); break;
    default: /* position-source, speed, mm-per-offset, start-time (scan_travel.h) */
      if (!travel_set_property(&s.travel, prop_id, value, PROP_POSITION_SOURCE, PROP_SPEED,
                               PROP_MM_PER_OFFSET, PROP_START_TIME))
        G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_cone_triangulate_get_property(GObject *object, guint prop_id, GValue *value,
                                              GParamSpec *pspec) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  auto set_path = [&](const std::string &p) { g_value_set_string(value, p.empty() ? nullptr : p.c_str()); };
  switch (prop_id) {
    case PROP_SENSOR_FILE: set_path(s.sensor_file); break;
    case PROP_CAMERA_FILE: set_path(s.camera_file); break;
    case PROP_IMAGE_WIDTH: g_value_set_int(value, s.image_width); break;
    case PROP_IMAGE_HEIGHT: g_value_set_int(value, s.image_height); break;
    case PROP_MODEL: g_value_set_enum(value, int(s.model)); break;
    case PROP_FIT: g_value_set_boolean(value, s.fit); break;
    case PROP_FIT_WINDOW: g_value_set_uint(value, s.fit_window); break;
    case PROP_PIPE_SHAPE: g_value_set_enum(value, int(s.fit_options.shape)); break;
    case PROP_TILT_X: g_value_set_double(value, s.fit_options.tilt_x_deg); break;
    case PROP_TILT_Y: g_value_set_double(value, s.fit_options.tilt_y_deg); break;
    case PROP_TILT_SIGMA: g_value_set_double(value, s.fit_options.tilt_sigma_deg); break;
    case PROP_NOMINAL_DIAMETER: g_value_set_double(value, s.fit_options.nominal_diameter_mm); break;
    case PROP_OUTLIER_THRESHOLD: g_value_set_double(value, s.fit_options.tukey_k); break;
    case PROP_MIN_POINTS: g_value_set_uint(value, guint(s.fit_options.min_points)); break;
    case PROP_POST_MESSAGES: g_value_set_boolean(value, s.post_messages); break;
    case PROP_MARK_OUTLIERS: g_value_set_boolean(value, s.mark_outliers); break;
    default:
      if (!travel_get_property(s.travel, prop_id, value, PROP_POSITION_SOURCE, PROP_SPEED,
                               PROP_MM_PER_OFFSET, PROP_START_TIME))
        G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
}

static Settings snapshot(GstConeTriangulate *self) {
  GST_OBJECT_LOCK(self);
  Settings s = self->settings;
  GST_OBJECT_UNLOCK(self);
  return s;
}

/* ---- start / stop ---------------------------------------------------------------------------- */

static gboolean gst_cone_triangulate_start(GstBaseTransform *trans) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  const Settings s = snapshot(self);
  State &st = self->state;
  try {
    if (!s.sensor_file.empty()) {
      st.sensor = load_cone_sensor(s.sensor_file);
    } else {
      GST_INFO_OBJECT(self, "no sensor-file: 002 Table I aligned sensor (alpha %.1f deg, t_z %.1f mm)",
                      st.sensor.half_angle_deg, st.sensor.tz_mm);
    }
    if (!s.camera_file.empty()) {
      CameraModel camera = load_camera_model(s.camera_file);
      if (s.image_width > 0 && s.image_height > 0)
        camera = camera.scaled_to(s.image_width, s.image_height);
      st.camera = camera;
    }
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return FALSE;
  }
  return TRUE;
}

static gboolean gst_cone_triangulate_stop(GstBaseTransform *trans) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  return TRUE;
}

/* ---- caps ------------------------------------------------------------------------------------ */

static GstCaps *gst_cone_triangulate_transform_caps(GstBaseTransform *trans,
                                                    GstPadDirection direction, GstCaps *caps,
                                                    GstCaps *filter) {
  /* any geometry upstream, so that linking works and a refused geometry is named
   * (sink_caps_refusal) */
  GstCaps *result =
      laser3d::profile_to_cloud_transform_caps(direction, caps, filter, "camera", nullptr);
  GST_DEBUG_OBJECT(trans, "%s caps %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
                   direction == GST_PAD_SINK ? "sink" : "src", caps, result);
  return result;
}

/* The input set_caps() takes: polar profiles ("" = accepted; no side effect). */
static std::string sink_caps_refusal(GstElement *, GstCaps *caps) {
  std::string why;
  const auto info = ProfileInfo::from_caps(caps, &why);
  if (!info) return "conetriangulate: " + why;
  if (info->geometry != ProfileGeometry::Polar || !info->polar) {
    CapsPtr accepted(gst_caps_from_string(LASER3D_PROFILE_POLAR_CAPS));
    return describe_caps_refusal("conetriangulate needs polar profiles (polarmap ! laserpeak)",
                                 caps, accepted.get());
  }
  return {};
}

/* Exactly what set_caps() takes; a refused CAPS event is named by watch_caps_refusals(). */
static gboolean gst_cone_triangulate_accept_caps(GstBaseTransform *trans,
                                                 GstPadDirection direction, GstCaps *caps) {
  if (direction == GST_PAD_SINK && !sink_caps_refusal(GST_ELEMENT(trans), caps).empty())
    return FALSE;
  return GST_BASE_TRANSFORM_CLASS(parent_class)->accept_caps(trans, direction, caps);
}

static gboolean gst_cone_triangulate_set_caps(GstBaseTransform *trans, GstCaps *incaps,
                                              GstCaps *outcaps) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(trans);
  State &st = self->state;
  std::string why = sink_caps_refusal(GST_ELEMENT(trans), incaps);
  if (!why.empty()) { /* accept_caps() refused it already: not reached from a pad */
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s", why.c_str()), (nullptr));
    return FALSE;
  }
  const auto info = ProfileInfo::from_caps(incaps, &why);
  const auto cloud = CloudInfo::from_caps(outcaps, &why);
  if (!cloud || !cloud->organized || cloud->points != info->samples) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("conetriangulate: output must be an organized cloud of %d points (%s)",
                       info->samples, why.c_str()),
                      (nullptr));
    return FALSE;
  }
  if (info->image_width != info->samples) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("conetriangulate: polar profile has %d samples but the polar image has %d "
                       "columns (one sample per angle is required)",
                       info->samples, info->image_width),
                      (nullptr));
    return FALSE;
  }

  st.distorted_input = !info->undistorted;
  st.rays.reset();
  if (info->undistorted) {
    Intrinsics k;
    if (info->intrinsics) {
      k = *info->intrinsics;
    } else if (st.camera) {
      k = Intrinsics{st.camera->fx, st.camera->fy, st.camera->cx, st.camera->cy};
    } else {
      GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                        ("conetriangulate: the profile caps carry no camera intrinsics (fx, fy, "
                         "cx, cy) and camera-file is not set"),
                        ("give polarmap a camera-file, or set conetriangulate camera-file"));
      return FALSE;
    }
    st.rays = PolarRays::build(*info->polar, info->samples, k, info->rectify_phi_deg,
                               info->rectify_omega_deg);
    st.tables = triangulate::ConeTables::build(*st.rays, st.sensor);
  } else if (!st.camera) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("conetriangulate: profile positions are pixels of a distorted image "
                       "(undistorted=false) and camera-file is not set"),
                      ("set camera-file to the camera's calibration, or undistort in polarmap"));
    return FALSE;
  }
  st.sample_angle_deg.resize(size_t(info->samples));
  for (int j = 0; j < info->samples; ++j) st.sample_angle_deg[size_t(j)] = info->polar->angle_deg_at(j);
  st.full_circle = std::abs(std::abs(info->polar->angle_step_deg) * info->samples - 360.0) < 1e-6;
  st.profile = info;
  st.history.clear();
  st.last_fit.reset();
  GST_INFO_OBJECT(self, "polar profile of %d samples, %s input, full circle %d", info->samples,
                  info->undistorted ? "undistorted" : "distorted", st.full_circle);
  return TRUE;
}

static gboolean gst_cone_triangulate_transform_size(GstBaseTransform *trans,
                                                    GstPadDirection direction, GstCaps *,
                                                    gsize size, GstCaps *, gsize *othersize) {
  const gsize in_record = direction == GST_PAD_SINK ? sizeof(ProfileSample) : sizeof(CloudPoint);
  const gsize out_record = direction == GST_PAD_SINK ? sizeof(CloudPoint) : sizeof(ProfileSample);
  if (size % in_record != 0) {
    GST_DEBUG_OBJECT(trans, "size %" G_GSIZE_FORMAT " is not a whole number of records", size);
    return FALSE;
  }
  *othersize = size / in_record * out_record;
  return TRUE;
}

/* ---- events ---------------------------------------------------------------------------------- */

static gboolean gst_cone_triangulate_sink_event(GstBaseTransform *trans, GstEvent *event) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(trans);
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_FLUSH_STOP:
    case GST_EVENT_STREAM_START:
    case GST_EVENT_SEGMENT:
      /* a new stretch of pipe: no stale rings in the window, no warm start */
      self->state.history.clear();
      self->state.last_fit.reset();
      break;
    default: break;
  }
  return GST_BASE_TRANSFORM_CLASS(parent_class)->sink_event(trans, event);
}

/* ---- processing ------------------------------------------------------------------------------ */

static ModelChoice resolve_model(ModelChoice choice, const ConeSensor &sensor) {
  if (choice != ModelChoice::Auto) return choice;
  /* eq. 10 in the projector-oriented frame is exact when the apex is on the optical axis */
  return sensor.tx_mm == 0 && sensor.ty_mm == 0 ? ModelChoice::Aligned : ModelChoice::Exact;
}

static void run_fit(GstConeTriangulate *self, const Settings &s, GstBuffer *outbuf,
                    const ProfileSample *in, CloudPoint *points, double travel_mm) {
  State &st = self->state;
  const int n = st.profile->samples;
  const GstClockTime pts = GST_BUFFER_PTS(outbuf);

  if (GST_BUFFER_FLAG_IS_SET(outbuf, GST_BUFFER_FLAG_DISCONT)) {
    st.history.clear();
    st.last_fit.reset();
  }
  const guint window = std::min(std::max(s.fit_window, 1u), kMaxFitWindow);
  while (st.history.size() + 1 > window) st.history.pop_front();

  st.ring_points.clear();
  StoredRing current;
  current.pts = pts;
  for (int j = 0; j < n; ++j) {
    const CloudPoint &p = points[j];
    if (!std::isfinite(p.x)) continue;
    RingPoint rp;
    rp.position = Eigen::Vector3d(p.x, p.y, p.z);
    rp.polar_angle_deg = st.sample_angle_deg[size_t(j)];
    rp.image_radius_px = st.profile->polar->radius_at(in[j].position);
    rp.index = j;
    st.ring_points.push_back(rp);
    if (window > 1) current.points.push_back(rp.position);
  }
  /* older rings, moved into the current camera frame: the sensor travelled speed * dt along +z */
  for (const StoredRing &ring : st.history) {
    double shift = 0;
    if (s.travel.speed_mm_s != 0 && GST_CLOCK_TIME_IS_VALID(pts) && GST_CLOCK_TIME_IS_VALID(ring.pts))
      shift = s.travel.speed_mm_s * (double(GST_CLOCK_DIFF(ring.pts, pts)) / GST_SECOND);
    for (const Eigen::Vector3d &p : ring.points) {
      RingPoint rp;
      rp.position = p - Eigen::Vector3d(0, 0, shift);
      rp.image_radius_px = std::nan("");
      st.ring_points.push_back(rp);
    }
  }

  PipeFitOptions options = s.fit_options;
  options.previous = st.last_fit ? &*st.last_fit : nullptr;
  PipeFit fit = fit_pipe(st.ring_points, n, st.sample_angle_deg, st.full_circle, options);
  fit.rings = int(st.history.size()) + 1;
  if (fit.valid) {
    st.last_fit = fit;
  } else {
    st.last_fit.reset();
  }
  if (window > 1) st.history.push_back(std::move(current));

  if (s.mark_outliers && fit.valid) {
    for (int j = 0; j < n; ++j)
      if (fit.outlier[size_t(j)]) points[j].flags |= kFlagOutlier;
  }

  GstSegment *segment = &GST_BASE_TRANSFORM(self)->segment;
  GstClockTime stream_time = GST_CLOCK_TIME_NONE, running_time = GST_CLOCK_TIME_NONE;
  if (GST_CLOCK_TIME_IS_VALID(pts) && segment->format == GST_FORMAT_TIME) {
    stream_time = gst_segment_to_stream_time(segment, GST_FORMAT_TIME, pts);
    running_time = gst_segment_to_running_time(segment, GST_FORMAT_TIME, pts);
  }
  GstStructure *meta = add_structure_meta(outbuf, kPipeFitMeta);
  if (meta) {
    pipe_fit_to_structure(fit, meta);
    pipe_fit_set_times(meta, pts, stream_time, running_time, GST_BUFFER_DURATION(outbuf));
    pipe_fit_set_position(meta, travel_mm);
  }
  if (s.post_messages) {
    GstStructure *message;
    if (meta) {
      message = gst_structure_copy(meta);
      gst_structure_set_name(message, pipe_fit_field::kMessageName);
    } else {
      message = gst_structure_new_empty(pipe_fit_field::kMessageName);
      pipe_fit_to_structure(fit, message);
      pipe_fit_set_times(message, pts, stream_time, running_time, GST_BUFFER_DURATION(outbuf));
      pipe_fit_set_position(message, travel_mm);
    }
    gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), message));
  }
  if (fit.valid) {
    GST_LOG_OBJECT(self, "pipe fit: D %.3f +- %.3f mm, rms %.3f mm, %d/%d inliers, %d passes%s",
                   fit.diameter_mm(), 2 * fit.radius_error_mm, fit.rms_mm, fit.inliers, fit.points,
                   fit.iterations, fit.warm_start ? " (warm start)" : "");
  } else {
    GST_DEBUG_OBJECT(self, "no pipe fit: %s", fit.reason.c_str());
  }
}

static GstFlowReturn gst_cone_triangulate_transform(GstBaseTransform *trans, GstBuffer *inbuf,
                                                    GstBuffer *outbuf) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(trans);
  State &st = self->state;
  if (!st.profile) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("conetriangulate: no caps before the first buffer"),
                      (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const Settings s = snapshot(self);
  const int n = st.profile->samples;

  ProfileView in(inbuf, GST_MAP_READ);
  if (!in.valid() || in.size() != size_t(n)) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("conetriangulate: profile buffer of %zu bytes, caps say %d samples of 16 "
                       "bytes (%d bytes)",
                       in.bytes(), n, n * 16),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  CloudView out(outbuf, GST_MAP_WRITE);
  if (!out.valid() || out.size() != size_t(n)) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED,
                      ("conetriangulate: output buffer of %zu bytes for %d points", out.bytes(), n),
                      (nullptr));
    return GST_FLOW_ERROR;
  }

  if (st.distorted_input) {
    /* positions are pixels of the distorted image: undistort each (Newton in CameraModel) */
    std::vector<Eigen::Vector3d> rays(size_t(n), Eigen::Vector3d::Constant(NAN));
    const PolarGrid &g = *st.profile->polar;
    const Eigen::Matrix3d undo =
        rectification_rotation(st.profile->rectify_phi_deg, st.profile->rectify_omega_deg).transpose();
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(in[size_t(j)].position)) continue;
      const double a = g.angle_deg_at(j) * M_PI / 180, r = g.radius_at(in[size_t(j)].position);
      if (const auto ray = st.camera->ray({g.center_x + r * std::cos(a), g.center_y + r * std::sin(a)}))
        rays[size_t(j)] = undo * *ray;
    }
    triangulate::triangulate_rays(st.sensor, rays, in.data(), out.data());
  } else {
    const ModelChoice model = resolve_model(s.model, st.sensor);
    triangulate::triangulate_profile(st.tables,
                                     model == ModelChoice::Aligned ? triangulate::ConeModelKind::Aligned
                                                                   : triangulate::ConeModelKind::Exact,
                                     in.data(), out.data(), st.scratch);
  }

  /* the travel along the pipe: an explicit encoder/offset source must deliver; without a PTS
   * the timestamp source has none (NaN), since the points do not depend on it */
  std::string why;
  const std::optional<double> travel = st.travel.travel(inbuf, s.travel, s.travel.speed_mm_s, &why);
  if (!travel && s.travel.source != PositionSource::Timestamp) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("conetriangulate: %s", why.c_str()), (nullptr));
    return GST_FLOW_ERROR;
  }
  const double travel_mm = travel ? *travel : std::nan("");
  if (travel) attach_scan_position(outbuf, travel_mm); /* the cloud's own position */
  if (s.fit) run_fit(self, s, outbuf, in.data(), out.data(), travel_mm);
  return GST_FLOW_OK;
}

/* ---- GObject --------------------------------------------------------------------------------- */

static void gst_cone_triangulate_finalize(GObject *object) {
  GstConeTriangulate *self = GST_CONE_TRIANGULATE(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_cone_triangulate_init(GstConeTriangulate *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  watch_caps_refusals(GST_BASE_TRANSFORM_SINK_PAD(self), sink_caps_refusal);
}

static void gst_cone_triangulate_class_init(GstConeTriangulateClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS(klass);

  gobject_class->set_property = gst_cone_triangulate_set_property;
  gobject_class->get_property = gst_cone_triangulate_get_property;
  gobject_class->finalize = gst_cone_triangulate_finalize;

  const Settings defaults;
  g_object_class_install_property(
      gobject_class, PROP_SENSOR_FILE,
      g_param_spec_string(
          "sensor-file", "Sensor file",
          "Cone sensor geometry file (YAML/XML, 002 eq. 3-7); unset = 002 Table I, aligned",
          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_CAMERA_FILE,
      g_param_spec_string(
          "camera-file", "Camera file",
          "Camera calibration file (OpenCV YAML/XML) for profiles without intrinsics or of distorted images",
          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_IMAGE_WIDTH,
      g_param_spec_int("image-width", "Image width",
                       "Width in px of the camera image the polar grid refers to; 0 = the camera file's own",
                       0, 65535, 0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_IMAGE_HEIGHT,
      g_param_spec_int("image-height", "Image height",
                       "Height in px of the camera image the polar grid refers to; 0 = the camera file's own",
                       0, 65535, 0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_MODEL,
      g_param_spec_enum("model", "Model",
                        "Triangulation: eq. 10 closed form (aligned), exact ray-cone intersection, or auto",
                        GST_TYPE_CONE_TRIANGULATE_MODEL, int(defaults.model),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_FIT,
      g_param_spec_boolean("fit", "Fit", "Fit the pipe wall to every ring (pipe-fit message and meta)",
                           defaults.fit, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_FIT_WINDOW,
      g_param_spec_uint("fit-window", "Fit window",
                        "Rings fitted together (the current and previous ones); 1 = each ring alone",
                        1, kMaxFitWindow, defaults.fit_window, kParamReadWritePlaying));
  /* the fit window shifts older rings by speed x dt; the chainage of every ring */
  install_travel_properties(gobject_class, PROP_POSITION_SOURCE, PROP_SPEED, PROP_MM_PER_OFFSET,
                            PROP_START_TIME, "Sensor", "along the pipe (its optical axis)");
  g_object_class_install_property(
      gobject_class, PROP_PIPE_SHAPE,
      g_param_spec_enum("pipe-shape", "Pipe shape",
                        "Wall model: auto (per ring, from the data), round (ellipticity = tilt) or oval (tilt from the prior)",
                        GST_TYPE_CONE_TRIANGULATE_SHAPE, int(defaults.fit_options.shape),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_TILT_X,
      g_param_spec_double("tilt-x", "Tilt x prior",
                          "Expected rotation of the pipe axis about the camera x axis in degrees (e.g. from an IMU)",
                          -45.0, 45.0, defaults.fit_options.tilt_x_deg, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_TILT_Y,
      g_param_spec_double("tilt-y", "Tilt y prior",
                          "Expected rotation of the pipe axis about the camera y axis, deg",
                          -45.0, 45.0, defaults.fit_options.tilt_y_deg, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_TILT_SIGMA,
      g_param_spec_double("tilt-sigma", "Tilt prior sigma",
                          "Standard deviation of the tilt prior in degrees; 0 = hold the tilt at tilt-x/tilt-y",
                          0.0, 45.0, defaults.fit_options.tilt_sigma_deg, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_NOMINAL_DIAMETER,
      g_param_spec_double("nominal-diameter", "Nominal diameter",
                          "Nominal inner diameter in mm for the ovality; 0 = the fitted mean diameter",
                          0.0, 10000.0, defaults.fit_options.nominal_diameter_mm,
                          kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_OUTLIER_THRESHOLD,
      g_param_spec_double("outlier-threshold", "Outlier threshold",
                          "Robust-fit rejection threshold in robust sigmas (Tukey biweight cut-off)",
                          1.0, 50.0, defaults.fit_options.tukey_k, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MIN_POINTS,
      g_param_spec_uint("min-points", "Minimum points",
                        "Fewer finite points than this: no fit (valid=false)", 8, 4194304,
                        guint(defaults.fit_options.min_points), kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_POST_MESSAGES,
      g_param_spec_boolean("post-messages", "Post messages",
                           "Post a pipe-fit element message per ring (the meta is always attached)",
                           defaults.post_messages, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MARK_OUTLIERS,
      g_param_spec_boolean("mark-outliers", "Mark outliers",
                           "Set the outlier flag on cloud points the fit rejected",
                           defaults.mark_outliers, kParamReadWritePlaying));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Cone-laser triangulation and pipe fit", "Filter/Converter/Analyzer",
      "Triangulates polar laser profiles of a cone-laser pipe sensor (002 eq. 1-17, exact or "
      "aligned) into metric camera-frame points and fits the pipe wall per ring: diameter with "
      "uncertainty, axis offset and tilt, Fourier terms, ovality, deviations, outlier sectors",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_CONE_TRIANGULATE_MODEL, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_CONE_TRIANGULATE_SHAPE, GstPluginAPIFlags(0));

  trans_class->start = GST_DEBUG_FUNCPTR(gst_cone_triangulate_start);
  trans_class->stop = GST_DEBUG_FUNCPTR(gst_cone_triangulate_stop);
  trans_class->transform_caps = GST_DEBUG_FUNCPTR(gst_cone_triangulate_transform_caps);
  trans_class->accept_caps = GST_DEBUG_FUNCPTR(gst_cone_triangulate_accept_caps);
  trans_class->set_caps = GST_DEBUG_FUNCPTR(gst_cone_triangulate_set_caps);
  trans_class->transform_size = GST_DEBUG_FUNCPTR(gst_cone_triangulate_transform_size);
  trans_class->sink_event = GST_DEBUG_FUNCPTR(gst_cone_triangulate_sink_event);
  trans_class->transform = GST_DEBUG_FUNCPTR(gst_cone_triangulate_transform);
  trans_class->passthrough_on_same_caps = FALSE;

  GST_DEBUG_CATEGORY_INIT(gst_cone_triangulate_debug, "conetriangulate", 0,
                          "cone-laser triangulation and pipe fit");
}
