// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-linetriangulate
 *
 * Turns the laser profiles of a line-laser scanner (laserpeak `axis=rows` or `axis=columns`)
 * into metric point clouds in the scan frame (x across the belt along the laser line, y along
 * the motion, z up from the belt, mm), one organized cloud per profile with one point per
 * sample (NaN where the sample has no stripe), stamped like the camera frame.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -e laserscenesrc scene=conveyor conveyor-preset=blocks num-buffers=150 ! \
 *     laserpeak axis=columns ! linetriangulate calibration-file=calib/line-poly-left.yaml \
 *     camera-file=pipelines/calib/conveyor-camera-640x480.yaml speed=50 ! \
 *     pointcloudsink location=blocks.ply
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/linetriangulate.md (the one
 * documentation source; gst-inspect-1.0 linetriangulate gives the one-line property summaries).
 */
#include "gstlinetriangulate.h"

#include "line_lut.h"

#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/line_scan.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/scan_travel.h>

#include <cmath>
#include <memory>
#include <new>
#include <string>

GST_DEBUG_CATEGORY_STATIC(gst_line_triangulate_debug);
#define GST_CAT_DEFAULT gst_line_triangulate_debug

using namespace laser3d;

namespace {

enum class ModelChoice { Auto, Polynomial, Plane };

/* LUT node spacing along the search axis, px of the calibrated image; see line_lut.h for the
 * error bound (< 1e-4 mm). */
constexpr double kLutStepCalibratedPx = 8.0;

struct Settings {
  ModelChoice model = ModelChoice::Auto;
  std::string calibration_file;
  std::string camera_file;
  TravelSettings travel; /* position-source, speed, mm-per-offset, start-time */
  Eigen::Vector3d direction{0, 1, 0};
  Eigen::Vector3d origin{0, 0, 0};
  bool drop_interpolated = false;
};

/* Streaming state: set up in start()/set_caps(), used by transform(). */
struct State {
  Settings active;                   /* snapshot taken at start() */
  std::shared_ptr<const LineModel> model;
  ProfileInfo profile;
  CloudInfo cloud;
  linescan::SampleLut lut;
  ScanTravel travel;                 /* the belt travel of successive profiles */
};

}  // namespace

struct _GstLineTriangulate {
  GstBaseTransform parent;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread */
  guint64 profiles;  /* guarded by the object lock */
  double travel_mm;  /* guarded by the object lock */
};

enum {
  PROP_0,
  PROP_MODEL,
  PROP_CALIBRATION_FILE,
  PROP_CAMERA_FILE,
  PROP_POSITION_SOURCE,
  PROP_SPEED,
  PROP_MM_PER_OFFSET,
  PROP_START_TIME,
  PROP_DIRECTION,
  PROP_ORIGIN,
  PROP_DROP_INTERPOLATED,
  PROP_PROFILES,
  PROP_TRAVEL,
};

#define GST_TYPE_LINE_TRIANGULATE_MODEL (line_triangulate_model_get_type())
LASER3D_DEFINE_ENUM_TYPE(line_triangulate_model_get_type, "GstLineTriangulateModel",
      {int(ModelChoice::Auto), "The model named by the calibration file's 'model' key", "auto"},
      {int(ModelChoice::Polynomial), "000 eq. 1-3: height and ratio polynomials of the offsets",
       "polynomial"},
      {int(ModelChoice::Plane), "Camera rays intersected with the calibrated laser plane",
       "plane"})


static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS(LASER3D_PROFILE_CAPS));
static GstStaticPadTemplate src_template =
    GST_STATIC_PAD_TEMPLATE("src", GST_PAD_SRC, GST_PAD_ALWAYS,
                            GST_STATIC_CAPS(LASER3D_CLOUD_CAPS ", organized = (boolean) true, "
                                                               "frame = (string) scan"));
/* What the element can really use (named in refusals). */
static GstStaticCaps accepted_caps = GST_STATIC_CAPS(LASER3D_PROFILE_PLAIN_CAPS);

#define gst_line_triangulate_parent_class parent_class
G_DEFINE_TYPE(GstLineTriangulate, gst_line_triangulate, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE(linetriangulate, "linetriangulate", GST_RANK_NONE,
                            GST_TYPE_LINE_TRIANGULATE);

/* ---- vector properties (GstValueArray of 3 doubles) ------------------------------------ */

static void vector_to_value(const Eigen::Vector3d &v, GValue *value) {
  for (int i = 0; i < 3; ++i) {
    GValue component = G_VALUE_INIT;
    g_value_init(&component, G_TYPE_DOUBLE);
    g_value_set_double(&component, v[i]);
    gst_value_array_append_and_take_value(value, &component);
  }
}

static bool vector_from_value(const GValue *value, Eigen::Vector3d *out) {
  if (gst_value_array_get_size(value) != 3) return false;
  Eigen::Vector3d v;
  for (guint i = 0; i < 3; ++i) {
    const GValue *c = gst_value_array_get_value(value, i);
    if (G_VALUE_HOLDS_DOUBLE(c))
      v[i] = g_value_get_double(c);
    else if (G_VALUE_HOLDS_INT(c))
      v[i] = g_value_get_int(c);
    else
      return false;
  }
  if (!v.allFinite()) return false;
  *out = v;
  return true;
}

static void gst_line_triangulate_set_property(GObject *object, guint prop_id, const GValue *value,
                                              GParamSpec *pspec) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_MODEL: s.model = ModelChoice(g_value_get_enum(value)); break;
    case PROP_CALIBRATION_FILE: s.calibration_file = string_from_value(value); break;
    case PROP_CAMERA_FILE: s.camera_file = string_from_value(value); break;
    case PROP_DIRECTION: {
      Eigen::Vector3d v;
      if (!vector_from_value(value, &v) || v.norm() < 1e-9) {
        GST_OBJECT_UNLOCK(self);
        g_warning("linetriangulate: direction must be three numbers, not all zero, e.g. "
                  "\"<0.0, 1.0, 0.0>\"; keeping the previous value");
        return;
      }
      s.direction = v.normalized();
      break;
    }
    case PROP_ORIGIN: {
      Eigen::Vector3d v;
      if (!vector_from_value(value, &v)) {
        GST_OBJECT_UNLOCK(self);
        g_warning("linetriangulate: origin must be three numbers (mm), e.g. \"<0.0, 0.0, 0.0>\"; "
                  "keeping the previous value");
        return;
      }
      s.origin = v;
      break;
    }
    case PROP_DROP_INTERPOLATED: s.drop_interpolated = g_value_get_boolean(value); break;
    default: /* position-source, speed, mm-per-offset, start-time (scan_travel.h) */
      if (!travel_set_property(&s.travel, prop_id, value, PROP_POSITION_SOURCE, PROP_SPEED,
                               PROP_MM_PER_OFFSET, PROP_START_TIME))
        G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_line_triangulate_get_property(GObject *object, guint prop_id, GValue *value,
                                              GParamSpec *pspec) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  switch (prop_id) {
    case PROP_MODEL: g_value_set_enum(value, int(s.model)); break;
    case PROP_CALIBRATION_FILE:
      g_value_set_string(value, s.calibration_file.empty() ? nullptr : s.calibration_file.c_str());
      break;
    case PROP_CAMERA_FILE:
      g_value_set_string(value, s.camera_file.empty() ? nullptr : s.camera_file.c_str());
      break;
    case PROP_DIRECTION: vector_to_value(s.direction, value); break;
    case PROP_ORIGIN: vector_to_value(s.origin, value); break;
    case PROP_DROP_INTERPOLATED: g_value_set_boolean(value, s.drop_interpolated); break;
    case PROP_PROFILES: g_value_set_uint64(value, self->profiles); break;
    case PROP_TRAVEL: g_value_set_double(value, self->travel_mm); break;
    default:
      if (!travel_get_property(s.travel, prop_id, value, PROP_POSITION_SOURCE, PROP_SPEED,
                               PROP_MM_PER_OFFSET, PROP_START_TIME))
        G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
}

/* ---- caps ------------------------------------------------------------------------------ */

static GstCaps *gst_line_triangulate_transform_caps(GstBaseTransform *trans,
                                                    GstPadDirection direction, GstCaps *caps,
                                                    GstCaps *filter) {
  static const char *const kGeometries[] = {"rows", "columns", "polar", nullptr};
  GstCaps *result =
      laser3d::profile_to_cloud_transform_caps(direction, caps, filter, "scan", kGeometries);
  GST_DEBUG_OBJECT(trans, "%s caps %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
                   direction == GST_PAD_SINK ? "sink" : "src", caps, result);
  return result;
}

static gboolean gst_line_triangulate_transform_size(GstBaseTransform *trans,
                                                    GstPadDirection direction, GstCaps *,
                                                    gsize size, GstCaps *, gsize *othersize) {
  if (direction == GST_PAD_SINK) {
    if (size % sizeof(ProfileSample) != 0) {
      GST_ELEMENT_ERROR(trans, STREAM, FORMAT,
                        ("linetriangulate: profile buffer of %" G_GSIZE_FORMAT
                         " bytes is not a whole number of 16-byte samples", size),
                        (nullptr));
      return FALSE;
    }
    *othersize = size / sizeof(ProfileSample) * sizeof(CloudPoint);
  } else {
    *othersize = size / sizeof(CloudPoint) * sizeof(ProfileSample);
  }
  return TRUE;
}

/* The exact map of one sample for the stream described by `profile`. */
static linescan::SampleLut::ExactMap make_exact_map(std::shared_ptr<const LineModel> model,
                                                    const ProfileInfo &profile) {
  const int cal_w = model->calibrated_width(), cal_h = model->calibrated_height();
  const ProfileGeometry geometry = profile.geometry;
  const int w = profile.image_width, h = profile.image_height;
  const bool undistorted = profile.undistorted;
  const std::optional<Intrinsics> ideal = profile.intrinsics;
  return [model, cal_w, cal_h, geometry, w, h, undistorted,
          ideal](int index, double position) -> std::optional<Eigen::Vector3d> {
    const Eigen::Vector2d stream_pixel = profile_sample_pixel(geometry, index, position);
    Eigen::Vector2d pixel;
    if (undistorted && ideal && model->camera) {
      /* ideal pixel of the caps' pinhole -> the same ray in the model camera's ideal image */
      const Eigen::Vector2d n((stream_pixel.x() - ideal->cx) / ideal->fx,
                              (stream_pixel.y() - ideal->cy) / ideal->fy);
      pixel = model->camera->normalized_to_pixel(n);
    } else {
      pixel = rescale_pixel(stream_pixel, w, h, cal_w, cal_h);
    }
    return model->world_point(pixel, geometry, undistorted);
  };
}

/* The input set_caps() takes: plain (rows/columns) profiles ("" = accepted; no side effect). */
static std::string sink_caps_refusal(GstElement *, GstCaps *caps) {
  std::string why;
  const auto profile = ProfileInfo::from_caps(caps, &why);
  if (profile && profile->geometry != ProfileGeometry::Polar) return {};
  CapsPtr accepted(gst_static_caps_get(&accepted_caps));
  return describe_caps_refusal(
      profile ? "linetriangulate needs a plain (rows/columns) profile, not polar"
              : ("linetriangulate: " + why).c_str(),
      caps, accepted.get());
}

/* Exactly what set_caps() takes; a refused CAPS event is named by watch_caps_refusals(). */
static gboolean gst_line_triangulate_accept_caps(GstBaseTransform *trans,
                                                 GstPadDirection direction, GstCaps *caps) {
  if (direction == GST_PAD_SINK && !sink_caps_refusal(GST_ELEMENT(trans), caps).empty())
    return FALSE;
  return GST_BASE_TRANSFORM_CLASS(parent_class)->accept_caps(trans, direction, caps);
}

static gboolean gst_line_triangulate_set_caps(GstBaseTransform *trans, GstCaps *incaps,
                                              GstCaps *outcaps) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(trans);
  State &st = self->state;
  std::string why = sink_caps_refusal(GST_ELEMENT(trans), incaps);
  if (!why.empty()) { /* accept_caps() refused it already: not reached from a pad */
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s", why.c_str()), (nullptr));
    return FALSE;
  }
  auto profile = ProfileInfo::from_caps(incaps, &why);
  auto cloud = CloudInfo::from_caps(outcaps, &why);
  if (!cloud) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("linetriangulate: %s", why.c_str()), (nullptr));
    return FALSE;
  }
  if (!st.model) {
    GST_ELEMENT_ERROR(self, CORE, STATE_CHANGE, ("linetriangulate: no calibration loaded"),
                      (nullptr));
    return FALSE;
  }
  const LineModel &model = *st.model;
  const int cal_w = model.calibrated_width(), cal_h = model.calibrated_height();
  if (model.kind == LineModelKind::Polynomial && model.polynomial.geometry != profile->geometry) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("linetriangulate: %s was calibrated for geometry=%s profiles, the stream "
                       "has geometry=%s (laserpeak axis=%s)",
                       st.active.calibration_file.c_str(), to_string(model.polynomial.geometry),
                       to_string(profile->geometry), to_string(model.polynomial.geometry)),
                      (nullptr));
    return FALSE;
  }
  const double stream_aspect = double(profile->image_width) / profile->image_height;
  const double calibrated_aspect = double(cal_w) / cal_h;
  if (std::abs(stream_aspect / calibrated_aspect - 1.0) > 0.01) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("linetriangulate: the stream is %dx%d, the calibration %dx%d: a different "
                       "aspect ratio means a cropped image, which the calibration does not "
                       "describe",
                       profile->image_width, profile->image_height, cal_w, cal_h),
                      (nullptr));
    return FALSE;
  }
  if (profile->undistorted && !model.camera) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("linetriangulate: the profile positions are undistorted but %s was "
                       "calibrated on raw positions: set camera-file",
                       st.active.calibration_file.c_str()),
                      (nullptr));
    return FALSE;
  }
  const int samples = profile->samples;
  const int expected = profile->geometry == ProfileGeometry::Rows ? profile->image_height
                                                                  : profile->image_width;
  if (samples != expected) {
    /* one sample per image row (rows) or column (columns): anything else is not laserpeak's
     * output, and would size the lookup table by a number upstream chose (issue 18) */
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("linetriangulate: the profile has %d samples for a %dx%d image; "
                       "geometry=%s needs one per image %s (%d)",
                       samples, profile->image_width, profile->image_height,
                       to_string(profile->geometry),
                       profile->geometry == ProfileGeometry::Rows ? "row" : "column", expected),
                      (nullptr));
    return FALSE;
  }
  const int extent = profile->geometry == ProfileGeometry::Rows ? profile->image_width
                                                                : profile->image_height;
  const int calibrated_extent = profile->geometry == ProfileGeometry::Rows ? cal_w : cal_h;
  const double step = kLutStepCalibratedPx * double(extent) / calibrated_extent;
  try {
    st.lut.build(samples, extent, step, make_exact_map(st.model, *profile));
  } catch (const std::bad_alloc &) {
    /* never let an exception cross GStreamer's C code (std::terminate) */
    GST_ELEMENT_ERROR(self, RESOURCE, FAILED,
                      ("linetriangulate: out of memory for the lookup table of %d samples",
                       samples),
                      (nullptr));
    return FALSE;
  }
  GST_INFO_OBJECT(self, "%s model, %d samples, lookup table %zu bytes",
                  model.kind == LineModelKind::Plane ? "plane" : "polynomial", samples,
                  st.lut.table_bytes());
  st.profile = *profile;
  st.cloud = *cloud;
  return TRUE;
}

/* ---- streaming ------------------------------------------------------------------------- */

static gboolean gst_line_triangulate_start(GstBaseTransform *trans) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  GST_OBJECT_LOCK(self);
  self->state.active = self->settings;
  self->profiles = 0;
  self->travel_mm = 0;
  GST_OBJECT_UNLOCK(self);
  State &st = self->state;
  if (st.active.calibration_file.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND, ("linetriangulate: no calibration-file set"),
                      ("make one with laser3d-calibrate-line-poly or "
                       "laser3d-calibrate-laser-plane (docs/calibration.md)"));
    return FALSE;
  }
  try {
    auto model = std::make_shared<LineModel>(
        load_line_model(st.active.calibration_file, st.active.camera_file));
    const bool is_plane = model->kind == LineModelKind::Plane;
    if ((st.active.model == ModelChoice::Polynomial && is_plane) ||
        (st.active.model == ModelChoice::Plane && !is_plane))
      throw CalibrationError(CalibrationError::Kind::BadValue, st.active.calibration_file, "model",
                             std::string("the element has model=") +
                                 (is_plane ? "polynomial" : "plane") + ", the file holds a " +
                                 (is_plane ? "plane" : "polynomial") + " model");
    st.model = std::move(model);
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return FALSE;
  }
  return TRUE;
}

static gboolean gst_line_triangulate_stop(GstBaseTransform *trans) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  return TRUE;
}

static GstFlowReturn gst_line_triangulate_transform(GstBaseTransform *trans, GstBuffer *inbuf,
                                                    GstBuffer *outbuf) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(trans);
  State &st = self->state;
  if (st.lut.empty()) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("linetriangulate: data before caps"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  GST_OBJECT_LOCK(self);
  const double speed = self->settings.travel.speed_mm_s; /* the one setting mutable while playing */
  GST_OBJECT_UNLOCK(self);

  ProfileView in(inbuf, GST_MAP_READ);
  if (!in.valid() || in.size() != size_t(st.profile.samples)) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("linetriangulate: profile buffer of %zu bytes, the caps say %d samples "
                       "(%zu bytes)",
                       in.bytes(), st.profile.samples, st.profile.buffer_size()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  std::string why;
  const std::optional<double> travelled = st.travel.travel(inbuf, st.active.travel, speed, &why);
  if (!travelled) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("linetriangulate: %s", why.c_str()), (nullptr));
    return GST_FLOW_ERROR;
  }
  const double travel = *travelled;
  CloudView out(outbuf, GST_MAP_WRITE);
  if (!out.valid() || out.size() != in.size()) {
    GST_ELEMENT_ERROR(self, CORE, FAILED, ("linetriangulate: output buffer of wrong size"),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  ScanMotion motion;
  motion.direction = st.active.direction;
  motion.origin = st.active.origin;
  const Eigen::Vector3f offset = motion.offset(travel).cast<float>();
  st.lut.map_profile(in.data(), out.data(), int(in.size()), offset,
                     st.active.drop_interpolated ? kFlagInterpolated : 0u);
  GST_OBJECT_LOCK(self);
  self->profiles++;
  self->travel_mm = travel;
  GST_OBJECT_UNLOCK(self);
  return GST_FLOW_OK;
}

/* ---- GObject --------------------------------------------------------------------------- */

static void gst_line_triangulate_finalize(GObject *object) {
  GstLineTriangulate *self = GST_LINE_TRIANGULATE(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_line_triangulate_init(GstLineTriangulate *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  self->profiles = 0;
  self->travel_mm = 0;
  watch_caps_refusals(GST_BASE_TRANSFORM_SINK_PAD(self), sink_caps_refusal);
}

static void gst_line_triangulate_class_init(GstLineTriangulateClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS(klass);

  gobject_class->set_property = gst_line_triangulate_set_property;
  gobject_class->get_property = gst_line_triangulate_get_property;
  gobject_class->finalize = gst_line_triangulate_finalize;

  g_object_class_install_property(
      gobject_class, PROP_MODEL,
      g_param_spec_enum("model", "Model",
                        "Triangulation model; auto = the calibration file's 'model' key",
                        GST_TYPE_LINE_TRIANGULATE_MODEL, int(ModelChoice::Auto),
                        kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_CALIBRATION_FILE,
      g_param_spec_string("calibration-file", "Calibration file",
                          "Line-laser model file (YAML/XML): a polynomial or a laser-plane calibration",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_CAMERA_FILE,
      g_param_spec_string("camera-file", "Camera file",
                          "Camera calibration file (OpenCV YAML/XML), scaled to the stream; needed by the plane model",
                          nullptr, kParamReadWriteReady));
  install_travel_properties(gobject_class, PROP_POSITION_SOURCE, PROP_SPEED, PROP_MM_PER_OFFSET,
                            PROP_START_TIME, "Belt", "along 'direction'");
  g_object_class_install_property(
      gobject_class, PROP_DIRECTION,
      gst_param_spec_array("direction", "Direction",
                           "Direction of the belt's motion in the world frame, e.g. \"<0.0, 1.0, 0.0>\" (normalised)",
                           g_param_spec_double("component", "Component", "Vector component",
                                               -G_MAXDOUBLE, G_MAXDOUBLE, 0.0,
                                               kParamReadWrite),
                           kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_ORIGIN,
      gst_param_spec_array("origin", "Origin",
                           "Offset added to every scan point, mm, e.g. \"<0.0, 0.0, 0.0>\"",
                           g_param_spec_double("component", "Component", "Vector component, mm",
                                               -G_MAXDOUBLE, G_MAXDOUBLE, 0.0,
                                               kParamReadWrite),
                           kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_DROP_INTERPOLATED,
      g_param_spec_boolean("drop-interpolated", "Drop interpolated",
                           "Turn samples laserpeak filled by gap interpolation into NaN points",
                           FALSE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_PROFILES,
      g_param_spec_uint64("profiles", "Profiles", "Profiles triangulated since start", 0,
                          G_MAXUINT64, 0, kParamReadable));
  g_object_class_install_property(
      gobject_class, PROP_TRAVEL,
      g_param_spec_double("travel", "Travel",
                          "Belt travel of the last profile since the start of the scan, mm",
                          -1.0e9, 1.0e9, 0.0, kParamReadable));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Line-laser triangulation", "Filter/Converter",
      "Turns line-laser profiles (rows or columns) into metric point clouds in the scan frame: "
      "the polynomial model of 000 (eq. 1-3) or camera rays on a calibrated laser plane, shifted "
      "by the belt travel (speed x time, encoder meta or buffer offset; 000 section 3.1)",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_LINE_TRIANGULATE_MODEL, GstPluginAPIFlags(0));

  trans_class->passthrough_on_same_caps = FALSE;
  trans_class->transform_caps = GST_DEBUG_FUNCPTR(gst_line_triangulate_transform_caps);
  trans_class->transform_size = GST_DEBUG_FUNCPTR(gst_line_triangulate_transform_size);
  trans_class->accept_caps = GST_DEBUG_FUNCPTR(gst_line_triangulate_accept_caps);
  trans_class->set_caps = GST_DEBUG_FUNCPTR(gst_line_triangulate_set_caps);
  trans_class->start = GST_DEBUG_FUNCPTR(gst_line_triangulate_start);
  trans_class->stop = GST_DEBUG_FUNCPTR(gst_line_triangulate_stop);
  trans_class->transform = GST_DEBUG_FUNCPTR(gst_line_triangulate_transform);

  GST_DEBUG_CATEGORY_INIT(gst_line_triangulate_debug, "linetriangulate", 0,
                          "line-laser triangulation");
}
