// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-polarmap
 * @title: polarmap
 *
 * Unwraps the camera image around a centre (by default the principal point) into a polar
 * image: column j is the angle angle-start + j * 360 / angles (degrees, clockwise on screen),
 * row i is the radius of the undistorted image. One precomputed table fuses lens undistortion
 * (OpenCV pinhole 4/5/8 coefficients or fisheye, from `camera-file`, scaled to the stream),
 * an optional rectifying rotation of the viewing rays (`rectify-phi`, `rectify-omega`, 002
 * II.E) and the polar unwrap (002 eq. 18-19); it is computed in double precision and
 * quantised once to 1/256 px (002 III.B and chapter 4: the prototype's two nearest-neighbour
 * maps were its dominant error).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 v4l2src ! video/x-raw,format=YUY2,width=640,height=480 ! \
 *     polarmap camera-file=pipelines/calib/pirate-camera-640x480.yaml \
 *     sensor-file=pipelines/calib/pirate-sensor.yaml ! laserpeak ! fakesink
 * ]|
 *
 * With `sensor-file` (the cone of 002) the radial band is worked out from the geometry: from
 * just inside the cone's vanishing ring f tan(alpha) (which also leaves out the undiffracted
 * centre spot) to the ring of the smallest pipe (`pipe-diameter-min`, or the nearest wall the
 * image shows); radius properties set by the user win.
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/polarmap.md (the one
 * documentation source; gst-inspect-1.0 polarmap gives the one-line property summaries).
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstpolarmap.h"

#include "band_pool.h"
#include "polar_lut.h"

#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>

#include <gst/video/video.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

GST_DEBUG_CATEGORY_STATIC(gst_polar_map_debug);
#define GST_CAT_DEFAULT gst_polar_map_debug

using namespace laser3d;
using polarmap::Interpolation;
using polarmap::LumaLayout;

namespace {

/* Measured in tests/bench/bench_polarmap.cpp (docs/benchmarks.md): row order wins. */
constexpr int kDefaultTileAngles = 0;

struct Settings {
  std::string camera_file, sensor_file;
  double pipe_diameter_min = 0, pipe_diameter_max = 0;
  double center_x = -1, center_y = -1;
  double radius_min = -1, radius_max = -1, radius_step = 0;
  int radial_samples = 0;
  int angles = 720;
  double angle_start = 0;
  Interpolation interpolation = Interpolation::Bilinear;
  double rectify_phi = 0, rectify_omega = 0;
  guint outside_value = 0;
  guint n_threads = 1;
};

/* A published table: immutable, shared by the streaming thread and the worker. */
struct PublishedLut {
  std::shared_ptr<const polarmap::PolarLut> lut;
  GBytes *ranges = nullptr; /* ColumnRange per column, shared with every buffer */
  uint64_t generation = 0;  /* of the settings it was built from */
  PublishedLut() = default;
  PublishedLut(const PublishedLut &) = delete;
  PublishedLut &operator=(const PublishedLut &) = delete;
  ~PublishedLut() {
    if (ranges) g_bytes_unref(ranges);
  }
};
using LutPtr = std::shared_ptr<const PublishedLut>;

/* What the worker needs to know about the negotiated input. */
struct InputShape {
  int width = 0, height = 0;
  LumaLayout luma = LumaLayout::Gray8;
  size_t stride = 0;
  bool valid = false;
};

struct Worker {
  std::thread thread;
  std::mutex mutex;
  std::condition_variable wake;
  uint64_t requested = 0; /* settings generation to build */
  uint64_t built = 0;
  bool quit = false;
  bool running = false;
};

/* A model loaded from a file property (cached: loaded on start and when the path changes). */
template <class Model>
struct FileCache {
  std::mutex mutex;
  std::string path;
  std::shared_ptr<const Model> model;

  /* The model for `path` (nullptr for none), loading it if it is not the cached one. Throws
   * CalibrationError. */
  template <class Load>
  std::shared_ptr<const Model> get(const std::string &file, Load load) {
    std::lock_guard<std::mutex> lock(mutex);
    if (file.empty()) return nullptr;
    if (model && path == file) return model;
    model = std::make_shared<const Model>(load(file));
    path = file;
    return model;
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex);
    model.reset();
    path.clear();
  }
};

/* Streaming-thread state. */
struct Stream {
  LutPtr negotiated;                               /* matches the negotiated output caps */
  const polarmap::PolarLut *relayout_source = nullptr;
  std::shared_ptr<const polarmap::RemapTable> relayout; /* for a stride other than the caps' */
  polarmap::BandPool pool;
};

}  // namespace

struct _GstPolarMap {
  GstVideoFilter parent;
  Settings settings;       /* object lock */
  uint64_t generation;     /* object lock: bumped by every geometry property change */
  InputShape shape;        /* object lock */
  LutPtr published;        /* std::atomic_load / std::atomic_store */
  std::mutex publish_mutex; /* orders publish() decisions */
  FileCache<CameraModel> camera;
  FileCache<ConeSensor> sensor;
  Worker worker;
  Stream stream;
};

enum {
  PROP_0,
  PROP_CAMERA_FILE,
  PROP_SENSOR_FILE,
  PROP_PIPE_DIAMETER_MIN,
  PROP_PIPE_DIAMETER_MAX,
  PROP_CENTER_X,
  PROP_CENTER_Y,
  PROP_RADIUS_MIN,
  PROP_RADIUS_MAX,
  PROP_RADIAL_SAMPLES,
  PROP_RADIUS_STEP,
  PROP_ANGLES,
  PROP_ANGLE_START,
  PROP_INTERPOLATION,
  PROP_RECTIFY_PHI,
  PROP_RECTIFY_OMEGA,
  PROP_OUTSIDE_VALUE,
  PROP_N_THREADS,
  PROP_LUT_BYTES,
};

#define GST_TYPE_POLAR_MAP_INTERPOLATION (polar_map_interpolation_get_type())
LASER3D_DEFINE_ENUM_TYPE(polar_map_interpolation_get_type, "GstPolarMapInterpolation",
      {int(Interpolation::Nearest), "Nearest source sample (4 table bytes per sample)", "nearest"},
      {int(Interpolation::Bilinear),
       "Bilinear, 1/256 px positions and 8-bit fractions (6 table bytes per sample)", "bilinear"})

#define SINK_FORMATS "{ GRAY8, GRAY16_LE, YUY2, UYVY, I420, NV12 }"
#define SIZE_RANGE "[ 2, 32767 ]"
static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS("video/x-raw, format = (string) " SINK_FORMATS ", width = (int) " SIZE_RANGE
                    ", height = (int) " SIZE_RANGE ", framerate = (fraction) [ 0/1, MAX ]"));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS("video/x-raw, format = (string) { GRAY8, GRAY16_LE }, width = (int) [ 1, "
                    "16384 ], height = (int) [ 1, 16384 ], framerate = (fraction) [ 0/1, MAX ]"));

#define gst_polar_map_parent_class parent_class
G_DEFINE_TYPE(GstPolarMap, gst_polar_map, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE(polarmap, "polarmap", GST_RANK_NONE, GST_TYPE_POLAR_MAP);

static std::optional<LumaLayout> luma_layout(GstVideoFormat format) {
  switch (format) {
    case GST_VIDEO_FORMAT_GRAY8:
    case GST_VIDEO_FORMAT_I420:
    case GST_VIDEO_FORMAT_NV12: return LumaLayout::Gray8;
    case GST_VIDEO_FORMAT_GRAY16_LE: return LumaLayout::Gray16;
    case GST_VIDEO_FORMAT_YUY2: return LumaLayout::Yuy2;
    case GST_VIDEO_FORMAT_UYVY: return LumaLayout::Uyvy;
    default: return std::nullopt;
  }
}

/* The calibration files a table is built from. */
struct Models {
  std::shared_ptr<const CameraModel> camera;
  std::shared_ptr<const ConeSensor> sensor;
};

static polarmap::PolarSettings to_polar_settings(const Settings &s, const Models &models) {
  polarmap::PolarSettings p;
  if (models.camera) p.camera = *models.camera;
  if (models.sensor) p.sensor = *models.sensor;
  p.pipe_diameter_min_mm = s.pipe_diameter_min;
  p.pipe_diameter_max_mm = s.pipe_diameter_max;
  p.center_x = s.center_x;
  p.center_y = s.center_y;
  p.radius_min = s.radius_min;
  p.radius_max = s.radius_max;
  p.radial_samples = s.radial_samples;
  p.radius_step = s.radius_step;
  p.angles = s.angles;
  p.angle_start_deg = s.angle_start;
  p.interpolation = s.interpolation;
  p.rectify_phi_deg = s.rectify_phi;
  p.rectify_omega_deg = s.rectify_omega;
  p.tile_angles = kDefaultTileAngles;
  return p;
}

/* The camera and sensor files of `s`, loaded if they are not the cached ones. Throws
 * CalibrationError. */
static Models models_for(GstPolarMap *self, const Settings &s) {
  Models m;
  m.camera = self->camera.get(s.camera_file, load_camera_model);
  m.sensor = self->sensor.get(s.sensor_file, load_cone_sensor);
  return m;
}

static void snapshot(GstPolarMap *self, Settings *settings, uint64_t *generation,
                     InputShape *shape) {
  GST_OBJECT_LOCK(self);
  if (settings) *settings = self->settings;
  if (generation) *generation = self->generation;
  if (shape) *shape = self->shape;
  GST_OBJECT_UNLOCK(self);
}

/* Builds a table for the current settings and the given input; posts the error and returns
 * nullptr when the camera file or the geometry is unusable. */
static LutPtr build_for(GstPolarMap *self, const InputShape &shape, int threads) {
  Settings s;
  uint64_t generation = 0;
  snapshot(self, &s, &generation, nullptr);
  Models models;
  try {
    models = models_for(self, s);
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return nullptr;
  }
  const polarmap::PolarSettings ps = to_polar_settings(s, models);
  std::string why;
  const auto geometry = polarmap::resolve_geometry(ps, shape.width, shape.height, &why);
  if (!geometry) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS, ("polarmap: %s", why.c_str()),
                      ("input %dx%d", shape.width, shape.height));
    return nullptr;
  }
  const gint64 t0 = g_get_monotonic_time();
  auto published = std::make_shared<PublishedLut>();
  published->lut = polarmap::build_lut(*geometry, ps, shape.luma, shape.stride, threads);
  published->ranges = make_column_ranges(published->lut->valid);
  published->generation = generation;
  GST_INFO_OBJECT(self,
                  "table %dx%d from %dx%d built in %.1f ms: %zu bytes, %zu runs, max position "
                  "error %.5f px",
                  geometry->out_width, geometry->out_height, shape.width, shape.height,
                  (g_get_monotonic_time() - t0) / 1000.0, published->lut->table.bytes(),
                  published->lut->table.runs.size(), published->lut->max_position_error);
  return published;
}

/* Publishes `lut` unless a table of newer settings is already published. */
static bool publish(GstPolarMap *self, const LutPtr &lut) {
  std::lock_guard<std::mutex> lock(self->publish_mutex);
  const LutPtr current = std::atomic_load(&self->published);
  if (current && current->generation > lut->generation) return false;
  std::atomic_store(&self->published, lut);
  return true;
}

static void worker_loop(GstPolarMap *self) {
  Worker &w = self->worker;
  std::unique_lock<std::mutex> lock(w.mutex);
  while (true) {
    w.wake.wait(lock, [&] { return w.quit || w.requested != w.built; });
    if (w.quit) return;
    const uint64_t target = w.requested;
    lock.unlock();
    InputShape shape;
    snapshot(self, nullptr, nullptr, &shape);
    if (shape.valid) {
      const LutPtr before = std::atomic_load(&self->published);
      if (LutPtr lut = build_for(self, shape, 1)) {
        if (publish(self, lut) &&
            (!before || !before->lut->geometry.same_output(lut->lut->geometry))) {
          GST_DEBUG_OBJECT(self, "output geometry changed: renegotiating");
          gst_base_transform_reconfigure_src(GST_BASE_TRANSFORM(self));
        }
      }
    }
    lock.lock();
    w.built = target;
  }
}

static void request_rebuild(GstPolarMap *self) {
  GST_OBJECT_LOCK(self);
  const uint64_t generation = ++self->generation;
  const bool negotiated = self->shape.valid;
  GST_OBJECT_UNLOCK(self);
  if (!negotiated) return; /* picked up at negotiation */
  Worker &w = self->worker;
  {
    std::lock_guard<std::mutex> lock(w.mutex);
    if (!w.running) return;
    w.requested = generation;
  }
  w.wake.notify_one();
}

static void gst_polar_map_set_property(GObject *object, guint prop_id, const GValue *value,
                                       GParamSpec *pspec) {
  GstPolarMap *self = GST_POLAR_MAP(object);
  bool geometry = true;
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_CAMERA_FILE: s.camera_file = string_from_value(value); break;
    case PROP_SENSOR_FILE: s.sensor_file = string_from_value(value); break;
    case PROP_PIPE_DIAMETER_MIN: s.pipe_diameter_min = g_value_get_double(value); break;
    case PROP_PIPE_DIAMETER_MAX: s.pipe_diameter_max = g_value_get_double(value); break;
    case PROP_CENTER_X: s.center_x = g_value_get_double(value); break;
    case PROP_CENTER_Y: s.center_y = g_value_get_double(value); break;
    case PROP_RADIUS_MIN: s.radius_min = g_value_get_double(value); break;
    case PROP_RADIUS_MAX: s.radius_max = g_value_get_double(value); break;
    case PROP_RADIAL_SAMPLES: s.radial_samples = g_value_get_int(value); break;
    case PROP_RADIUS_STEP: s.radius_step = g_value_get_double(value); break;
    case PROP_ANGLES: s.angles = g_value_get_int(value); break;
    case PROP_ANGLE_START: s.angle_start = g_value_get_double(value); break;
    case PROP_INTERPOLATION: s.interpolation = Interpolation(g_value_get_enum(value)); break;
    case PROP_RECTIFY_PHI: s.rectify_phi = g_value_get_double(value); break;
    case PROP_RECTIFY_OMEGA: s.rectify_omega = g_value_get_double(value); break;
    case PROP_OUTSIDE_VALUE:
      s.outside_value = g_value_get_uint(value);
      geometry = false; /* read per frame */
      break;
    case PROP_N_THREADS:
      s.n_threads = g_value_get_uint(value);
      geometry = false;
      break;
    default:
      geometry = false;
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
  if (geometry) request_rebuild(self);
}

static void gst_polar_map_get_property(GObject *object, guint prop_id, GValue *value,
                                       GParamSpec *pspec) {
  GstPolarMap *self = GST_POLAR_MAP(object);
  if (prop_id == PROP_LUT_BYTES) {
    const LutPtr lut = std::atomic_load(&self->published);
    g_value_set_uint64(value, lut ? lut->lut->table.bytes() : 0);
    return;
  }
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  switch (prop_id) {
    case PROP_CAMERA_FILE:
      g_value_set_string(value, s.camera_file.empty() ? nullptr : s.camera_file.c_str());
      break;
    case PROP_SENSOR_FILE:
      g_value_set_string(value, s.sensor_file.empty() ? nullptr : s.sensor_file.c_str());
      break;
    case PROP_PIPE_DIAMETER_MIN: g_value_set_double(value, s.pipe_diameter_min); break;
    case PROP_PIPE_DIAMETER_MAX: g_value_set_double(value, s.pipe_diameter_max); break;
    case PROP_CENTER_X: g_value_set_double(value, s.center_x); break;
    case PROP_CENTER_Y: g_value_set_double(value, s.center_y); break;
    case PROP_RADIUS_MIN: g_value_set_double(value, s.radius_min); break;
    case PROP_RADIUS_MAX: g_value_set_double(value, s.radius_max); break;
    case PROP_RADIAL_SAMPLES: g_value_set_int(value, s.radial_samples); break;
    case PROP_RADIUS_STEP: g_value_set_double(value, s.radius_step); break;
    case PROP_ANGLES: g_value_set_int(value, s.angles); break;
    case PROP_ANGLE_START: g_value_set_double(value, s.angle_start); break;
    case PROP_INTERPOLATION: g_value_set_enum(value, int(s.interpolation)); break;
    case PROP_RECTIFY_PHI: g_value_set_double(value, s.rectify_phi); break;
    case PROP_RECTIFY_OMEGA: g_value_set_double(value, s.rectify_omega); break;
    case PROP_OUTSIDE_VALUE: g_value_set_uint(value, s.outside_value); break;
    case PROP_N_THREADS: g_value_set_uint(value, s.n_threads); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

/* The output geometry for an input size: the published table's if it was built from the
 * current settings for this size (so a renegotiation after a rebuild finds it), otherwise
 * resolved from the settings (cheap: no table). nullopt with *why when unusable. */
static std::optional<polarmap::PolarGeometry> geometry_for(GstPolarMap *self, int width,
                                                           int height, std::string *why) {
  Settings s;
  uint64_t generation = 0;
  snapshot(self, &s, &generation, nullptr);
  const LutPtr lut = std::atomic_load(&self->published);
  if (lut && lut->generation == generation && lut->lut->geometry.src_width == width &&
      lut->lut->geometry.src_height == height)
    return lut->lut->geometry;
  Models models;
  try {
    models = models_for(self, s);
  } catch (const CalibrationError &e) {
    if (why) *why = e.what();
    return std::nullopt;
  }
  return polarmap::resolve_geometry(to_polar_settings(s, models), width, height, why);
}

static GstCaps *gst_polar_map_transform_caps(GstBaseTransform *trans, GstPadDirection direction,
                                             GstCaps *caps, GstCaps *filter) {
  GstPolarMap *self = GST_POLAR_MAP(trans);
  GstCaps *result = gst_caps_new_empty();
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    const GstStructure *in = gst_caps_get_structure(caps, i);
    const GValue *framerate = gst_structure_get_value(in, "framerate");
    const char *format = gst_structure_get_string(in, "format");
    GstStructure *out;
    if (direction == GST_PAD_SINK) {
      out = gst_structure_new_empty("video/x-raw");
      if (format) {
        gst_structure_set(out, "format", G_TYPE_STRING,
                          std::string(format) == "GRAY16_LE" ? "GRAY16_LE" : "GRAY8", nullptr);
      } else {
        GValue list = G_VALUE_INIT, item = G_VALUE_INIT;
        gst_value_list_init(&list, 2);
        g_value_init(&item, G_TYPE_STRING);
        for (const char *f : {"GRAY8", "GRAY16_LE"}) {
          g_value_set_string(&item, f);
          gst_value_list_append_value(&list, &item);
        }
        gst_structure_take_value(out, "format", &list);
        g_value_unset(&item);
      }
      int width = 0, height = 0;
      std::string why;
      std::optional<polarmap::PolarGeometry> g;
      if (gst_structure_get_int(in, "width", &width) && gst_structure_get_int(in, "height", &height))
        g = geometry_for(self, width, height, &why);
      if (g) {
        gst_structure_set(out, "width", G_TYPE_INT, g->out_width, "height", G_TYPE_INT,
                          g->out_height, nullptr);
        set_polar_fields(out, g->info);
      } else {
        /* Unfixed input, or a geometry error that set_info() reports in one line. */
        if (!why.empty()) GST_DEBUG_OBJECT(self, "no output geometry yet: %s", why.c_str());
        gst_structure_set(out, "width", GST_TYPE_INT_RANGE, 1, 16384, "height",
                          GST_TYPE_INT_RANGE, 1, 16384, nullptr);
      }
      gst_structure_set(out, "pixel-aspect-ratio", GST_TYPE_FRACTION, 1, 1, nullptr);
    } else {
      /* Output -> input: any accepted layout of the same bit depth, any size. */
      const bool wide = format && std::string(format) == "GRAY16_LE";
      CapsPtr templ(gst_caps_from_string(
          wide ? "video/x-raw, format = (string) GRAY16_LE, width = (int) " SIZE_RANGE
                 ", height = (int) " SIZE_RANGE
               : (format ? "video/x-raw, format = (string) { GRAY8, YUY2, UYVY, I420, NV12 }, "
                           "width = (int) " SIZE_RANGE ", height = (int) " SIZE_RANGE
                         : "video/x-raw, format = (string) " SINK_FORMATS
                           ", width = (int) " SIZE_RANGE ", height = (int) " SIZE_RANGE)));
      out = gst_structure_copy(gst_caps_get_structure(templ.get(), 0));
    }
    if (framerate) gst_structure_set_value(out, "framerate", framerate);
    result = gst_caps_merge_structure(result, out);
  }
  if (filter) {
    GstCaps *filtered = gst_caps_intersect_full(filter, result, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref(result);
    result = filtered;
  }
  GST_DEBUG_OBJECT(self, "%s %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
                   direction == GST_PAD_SINK ? "sink" : "src", caps, result);
  return result;
}

/* An upstream element that can only produce a format we do not take should fail with a
 * message naming the accepted formats, not a bare "not-negotiated": the sink pad's caps query
 * therefore also offers any video/x-raw after the accepted ones (upstream picks the first it
 * can do), and set_info() refuses the unsupported one with a clear error. */
static gboolean gst_polar_map_query(GstBaseTransform *trans, GstPadDirection direction,
                                    GstQuery *query) {
  const gboolean ret = GST_BASE_TRANSFORM_CLASS(parent_class)->query(trans, direction, query);
  if (ret && direction == GST_PAD_SINK && GST_QUERY_TYPE(query) == GST_QUERY_CAPS) {
    GstCaps *filter = nullptr, *caps = nullptr;
    gst_query_parse_caps(query, &filter);
    gst_query_parse_caps_result(query, &caps);
    CapsPtr extended(caps ? gst_caps_copy(caps) : gst_caps_new_empty());
    GstCaps *anything = gst_caps_new_empty_simple("video/x-raw");
    if (filter) {
      GstCaps *f = gst_caps_intersect_full(filter, anything, GST_CAPS_INTERSECT_FIRST);
      gst_caps_unref(anything);
      anything = f;
    }
    gst_caps_append(extended.get(), anything);
    gst_query_set_caps_result(query, extended.get());
  } else if (ret && direction == GST_PAD_SRC && GST_QUERY_TYPE(query) == GST_QUERY_CAPS) {
    /* Same on the way down: when upstream offers only unsupported formats, still offer the
     * output they would give, so linking succeeds and set_info() names the problem. */
    GstCaps *caps = nullptr, *filter = nullptr;
    gst_query_parse_caps(query, &filter);
    gst_query_parse_caps_result(query, &caps);
    if (caps && gst_caps_is_empty(caps)) {
      CapsPtr peer(gst_pad_peer_query_caps(GST_BASE_TRANSFORM_SINK_PAD(trans), nullptr));
      CapsPtr raw_template(gst_caps_new_empty_simple("video/x-raw"));
      CapsPtr raw(peer ? gst_caps_intersect(peer.get(), raw_template.get()) : gst_caps_new_empty());
      if (!gst_caps_is_empty(raw.get())) {
        CapsPtr out(gst_polar_map_transform_caps(trans, GST_PAD_SINK, raw.get(), filter));
        CapsPtr templ(gst_static_pad_template_get_caps(&src_template));
        CapsPtr result(gst_caps_intersect(out.get(), templ.get()));
        gst_query_set_caps_result(query, result.get());
      }
    }
  }
  return ret;
}

/* What set_info() takes from the caps alone: fixed raw video of an accepted layout and size
 * ("" = accepted). Settings-dependent failures (the camera file, a radius beyond this image) are
 * the settings' errors, reported by set_info() naming the file or the property. */
static std::string sink_caps_refusal(GstElement *, GstCaps *caps) {
  CapsPtr accepted(gst_static_pad_template_get_caps(&sink_template));
  GstVideoInfo info;
  if (!gst_caps_is_fixed(caps) || !gst_video_info_from_caps(&info, caps) ||
      !luma_layout(GST_VIDEO_INFO_FORMAT(&info)) || !gst_caps_is_subset(caps, accepted.get()))
    return describe_caps_refusal("polarmap: unsupported input", caps, accepted.get());
  return {};
}

/* Exactly what set_info() takes (the caps query also offers any raw video, so that an upstream
 * that can only make another format sends it, and watch_caps_refusals() names the problem). */
static gboolean gst_polar_map_accept_caps(GstBaseTransform *trans, GstPadDirection direction,
                                          GstCaps *caps) {
  if (direction == GST_PAD_SINK && !sink_caps_refusal(GST_ELEMENT(trans), caps).empty())
    return FALSE;
  return GST_BASE_TRANSFORM_CLASS(parent_class)->accept_caps(trans, direction, caps);
}

static gboolean gst_polar_map_set_info(GstVideoFilter *filter, GstCaps *,
                                       GstVideoInfo *in_info, GstCaps *outcaps,
                                       GstVideoInfo *out_info) {
  GstPolarMap *self = GST_POLAR_MAP(filter);
  /* accept_caps() took incaps: sink_caps_refusal() holds */
  const auto luma = luma_layout(GST_VIDEO_INFO_FORMAT(in_info));
  if (!luma) return FALSE;
  const bool wide_in = *luma == LumaLayout::Gray16;
  const bool wide_out = GST_VIDEO_INFO_FORMAT(out_info) == GST_VIDEO_FORMAT_GRAY16_LE;
  if (wide_in != wide_out) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("polarmap: output must be %s for %s input", wide_in ? "GRAY16_LE" : "GRAY8",
                       gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(in_info))),
                      (nullptr));
    return FALSE;
  }
  InputShape shape;
  shape.width = GST_VIDEO_INFO_WIDTH(in_info);
  shape.height = GST_VIDEO_INFO_HEIGHT(in_info);
  shape.luma = *luma;
  shape.stride = size_t(GST_VIDEO_INFO_PLANE_STRIDE(in_info, 0));
  shape.valid = true;
  GST_OBJECT_LOCK(self);
  self->shape = shape;
  const uint64_t generation = self->generation;
  const guint threads = self->settings.n_threads;
  GST_OBJECT_UNLOCK(self);

  LutPtr lut = std::atomic_load(&self->published);
  if (!lut || lut->generation != generation || lut->lut->geometry.src_width != shape.width ||
      lut->lut->geometry.src_height != shape.height) {
    /* Negotiation: nothing to keep streaming with, so build here (tens of ms). */
    lut = build_for(self, shape, threads == 0 ? int(g_get_num_processors()) : int(threads));
    if (!lut) return FALSE;
    publish(self, lut);
  }
  const polarmap::PolarGeometry &g = lut->lut->geometry;
  Stream &st = self->stream;
  if (GST_VIDEO_INFO_WIDTH(out_info) != g.out_width ||
      GST_VIDEO_INFO_HEIGHT(out_info) != g.out_height) {
    /* The settings changed between transform_caps() and here: drop frames until the
     * renegotiation that this schedules. */
    GST_DEBUG_OBJECT(self, "output caps %" GST_PTR_FORMAT " are stale, renegotiating", outcaps);
    st.negotiated.reset();
    gst_base_transform_reconfigure_src(GST_BASE_TRANSFORM(self));
    return TRUE;
  }
  st.negotiated = lut;
  return TRUE;
}

static GstFlowReturn gst_polar_map_transform_frame(GstVideoFilter *filter, GstVideoFrame *in,
                                                   GstVideoFrame *out) {
  GstPolarMap *self = GST_POLAR_MAP(filter);
  Stream &st = self->stream;
  GST_OBJECT_LOCK(self);
  const guint outside = self->settings.outside_value;
  const guint wanted_threads = self->settings.n_threads;
  GST_OBJECT_UNLOCK(self);

  /* Hot swap: a table rebuilt by the worker with the same output geometry is used from the
   * next frame on; one with another geometry waits for the renegotiation it asked for. Each
   * frame uses one table from start to end. */
  const LutPtr latest = std::atomic_load(&self->published);
  if (latest && latest != st.negotiated && st.negotiated &&
      latest->lut->geometry.src_width == GST_VIDEO_FRAME_WIDTH(in) &&
      latest->lut->geometry.src_height == GST_VIDEO_FRAME_HEIGHT(in) &&
      latest->lut->geometry.same_output(st.negotiated->lut->geometry))
    st.negotiated = latest;
  if (!st.negotiated) return GST_BASE_TRANSFORM_FLOW_DROPPED;
  const LutPtr lut = st.negotiated;

  const auto luma = luma_layout(GST_VIDEO_FRAME_FORMAT(in));
  const size_t stride = size_t(GST_VIDEO_FRAME_PLANE_STRIDE(in, 0));
  const polarmap::RemapTable *table = &lut->lut->table;
  if (table->source.stride != stride || table->source.luma != *luma) {
    if (st.relayout_source != lut->lut.get() || st.relayout->source.stride != stride ||
        st.relayout->source.luma != *luma) {
      GST_DEBUG_OBJECT(self, "stride %zu differs from the caps' %zu: relayout", stride,
                       table->source.stride);
      st.relayout = std::make_shared<const polarmap::RemapTable>(table->relayout(*luma, stride));
      st.relayout_source = lut->lut.get();
    }
    table = st.relayout.get();
  }
  if (stride < size_t(table->source.width) * size_t(polarmap::luma_step(*luma))) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("polarmap: luma stride %zu is too small for width %d", stride,
                       table->source.width),
                      (nullptr));
    return GST_FLOW_ERROR;
  }

  const uint8_t *plane = static_cast<const uint8_t *>(GST_VIDEO_FRAME_PLANE_DATA(in, 0));
  uint8_t *dst = static_cast<uint8_t *>(GST_VIDEO_FRAME_PLANE_DATA(out, 0));
  const size_t out_stride = size_t(GST_VIDEO_FRAME_PLANE_STRIDE(out, 0));
  const int threads = wanted_threads == 0 ? int(g_get_num_processors()) : int(wanted_threads);
  if (st.pool.size() != threads) st.pool.resize(threads);
  if (threads == 1) {
    polarmap::remap(*table, plane, dst, out_stride, uint16_t(outside));
  } else {
    const std::vector<size_t> bounds = table->split(threads);
    st.pool.run([&](int k) {
      polarmap::remap(*table, plane, dst, out_stride, uint16_t(outside), bounds[size_t(k)],
                      bounds[size_t(k) + 1]);
    });
  }

  /* A meta copied from the input (a second polarmap) would describe another grid. */
  if (GstCustomMeta *old = gst_buffer_get_custom_meta(out->buffer, kPolarValidMeta))
    gst_buffer_remove_meta(out->buffer, reinterpret_cast<GstMeta *>(old));
  attach_polar_valid_ranges(out->buffer, lut->ranges);
  return GST_FLOW_OK;
}

static gboolean gst_polar_map_start(GstBaseTransform *trans) {
  GstPolarMap *self = GST_POLAR_MAP(trans);
  Settings s;
  snapshot(self, &s, nullptr, nullptr);
  /* A missing or malformed camera file stops the pipeline here, before any data flows. */
  try {
    self->camera.clear();
    self->sensor.clear();
    models_for(self, s);
  } catch (const CalibrationError &e) {
    LASER3D_POST_CALIBRATION_ERROR(self, e);
    return FALSE;
  }
  Worker &w = self->worker;
  {
    std::lock_guard<std::mutex> lock(w.mutex);
    w.quit = false;
    w.running = true;
    w.requested = w.built = 0;
  }
  w.thread = std::thread(worker_loop, self);
  return TRUE;
}

static gboolean gst_polar_map_stop(GstBaseTransform *trans) {
  GstPolarMap *self = GST_POLAR_MAP(trans);
  Worker &w = self->worker;
  {
    std::lock_guard<std::mutex> lock(w.mutex);
    w.quit = true;
    w.running = false;
  }
  w.wake.notify_all();
  if (w.thread.joinable()) w.thread.join();
  GST_OBJECT_LOCK(self);
  self->shape = InputShape{};
  GST_OBJECT_UNLOCK(self);
  std::atomic_store(&self->published, LutPtr());
  Stream &st = self->stream;
  st.negotiated.reset();
  st.relayout.reset();
  st.relayout_source = nullptr;
  st.pool.resize(1);
  return TRUE;
}

static void gst_polar_map_finalize(GObject *object) {
  GstPolarMap *self = GST_POLAR_MAP(object);
  destroy_member(&self->settings);
  destroy_member(&self->shape);
  destroy_member(&self->published);
  destroy_member(&self->publish_mutex);
  destroy_member(&self->camera);
  destroy_member(&self->sensor);
  destroy_member(&self->worker);
  destroy_member(&self->stream);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_polar_map_init(GstPolarMap *self) {
  construct_member(&self->settings);
  construct_member(&self->shape);
  construct_member(&self->published);
  self->generation = 0;
  construct_member(&self->publish_mutex);
  construct_member(&self->camera);
  construct_member(&self->sensor);
  construct_member(&self->worker);
  construct_member(&self->stream);
  watch_caps_refusals(GST_BASE_TRANSFORM_SINK_PAD(self), sink_caps_refusal);
}

static void install_double(GObjectClass *klass, guint id, const char *name, const char *nick,
                           const char *blurb, double min, double max, double def) {
  g_object_class_install_property(
      klass, id, g_param_spec_double(name, nick, blurb, min, max, def, kParamReadWritePlaying));
}

static void gst_polar_map_class_init(GstPolarMapClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS(klass);

  gobject_class->set_property = gst_polar_map_set_property;
  gobject_class->get_property = gst_polar_map_get_property;
  gobject_class->finalize = gst_polar_map_finalize;

  g_object_class_install_property(
      gobject_class, PROP_CAMERA_FILE,
      g_param_spec_string("camera-file", "Camera file",
                          "OpenCV camera calibration file (YAML/XML), scaled to the stream; unset = no undistortion",
                          nullptr, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_SENSOR_FILE,
      g_param_spec_string("sensor-file", "Sensor file",
                          "Cone sensor file (YAML/XML, 002): radii left on auto come from its geometry; needs camera-file",
                          nullptr, kParamReadWritePlaying));
  install_double(gobject_class, PROP_PIPE_DIAMETER_MIN, "pipe-diameter-min", "Smallest pipe",
                 "Smallest inner pipe diameter in mm the band holds (radius-max); 0 = the nearest wall the image shows",
                 0, 100000, 0);
  install_double(gobject_class, PROP_PIPE_DIAMETER_MAX, "pipe-diameter-max", "Largest pipe",
                 "Largest inner pipe diameter in mm the band holds (radius-min); 0 = no limit (the vanishing ring)",
                 0, 100000, 0);
  install_double(gobject_class, PROP_CENTER_X, "center-x", "Centre x",
                 "Polar centre x in px of the undistorted image; -1 = auto (principal point or image centre)",
                 -1, 100000, -1);
  install_double(gobject_class, PROP_CENTER_Y, "center-y", "Centre y",
                 "Polar centre y in px of the undistorted image; -1 = auto (principal point or image centre)",
                 -1, 100000, -1);
  install_double(gobject_class, PROP_RADIUS_MIN, "radius-min", "Minimum radius",
                 "Radius of output row 0, px of the undistorted image; -1 = auto (the band from sensor-file, else 0)",
                 -1, 100000, -1);
  install_double(gobject_class, PROP_RADIUS_MAX, "radius-max", "Maximum radius",
                 "Radius of the last output row in px; -1 = auto (the band from sensor-file, else from the other radii)",
                 -1, 100000, -1);
  g_object_class_install_property(
      gobject_class, PROP_RADIAL_SAMPLES,
      g_param_spec_int("radial-samples", "Radial samples",
                       "Output rows; 0 = auto (1 px rows over the sensor's band, else 256); ignored with radius-max and radius-step",
                       0, 16384, 0, kParamReadWritePlaying));
  install_double(gobject_class, PROP_RADIUS_STEP, "radius-step", "Radius step",
                 "Radial distance between output rows in px; 0 = auto",
                 0, 10000, 0);
  g_object_class_install_property(
      gobject_class, PROP_ANGLES,
      g_param_spec_int("angles", "Angles",
                       "Angular samples per turn (output width); angle step = 360 / angles deg",
                       1, 16384, 720, kParamReadWritePlaying));
  install_double(gobject_class, PROP_ANGLE_START, "angle-start", "Angle start",
                 "Angle of output column 0 in degrees (x right, y down: clockwise on screen)",
                 -360, 360, 0);
  g_object_class_install_property(
      gobject_class, PROP_INTERPOLATION,
      g_param_spec_enum("interpolation", "Interpolation", "How a source sample is read",
                        GST_TYPE_POLAR_MAP_INTERPOLATION, int(Interpolation::Bilinear),
                        kParamReadWritePlaying));
  install_double(gobject_class, PROP_RECTIFY_PHI, "rectify-phi", "Rectify phi",
                 "Rotation phi of the viewing rays about the camera x axis in degrees (002 eq. 3); needs camera-file",
                 -45, 45, 0);
  install_double(gobject_class, PROP_RECTIFY_OMEGA, "rectify-omega", "Rectify omega",
                 "Rotation omega of the viewing rays about the camera y axis in degrees; needs camera-file",
                 -45, 45, 0);
  g_object_class_install_property(
      gobject_class, PROP_OUTSIDE_VALUE,
      g_param_spec_uint("outside-value", "Outside value",
                        "Value in DN of output samples whose source lies outside the image",
                        0, 65535, 0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_N_THREADS,
      g_param_spec_uint("n-threads", "Threads",
                        "Threads that share one frame (bands of output runs); 0 = one per core",
                        0, 64, 1, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_LUT_BYTES,
      g_param_spec_uint64("lut-bytes", "Table bytes",
                          "Memory of the current table in bytes",
                          0, G_MAXUINT64, 0, kParamReadable));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Polar unwrap with lens undistortion", "Filter/Effect/Video",
      "Unwraps the luma of a camera image around the principal point into angles x radii "
      "through one double-precision, once-quantised LUT that fuses lens undistortion, "
      "rectification and the polar map (002 III.B); reads GRAY8/16, YUY2, UYVY, I420, NV12 in "
      "place",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_POLAR_MAP_INTERPOLATION, GstPluginAPIFlags(0));

  trans_class->start = GST_DEBUG_FUNCPTR(gst_polar_map_start);
  trans_class->stop = GST_DEBUG_FUNCPTR(gst_polar_map_stop);
  trans_class->transform_caps = GST_DEBUG_FUNCPTR(gst_polar_map_transform_caps);
  trans_class->query = GST_DEBUG_FUNCPTR(gst_polar_map_query);
  trans_class->accept_caps = GST_DEBUG_FUNCPTR(gst_polar_map_accept_caps);
  trans_class->passthrough_on_same_caps = FALSE;
  filter_class->set_info = GST_DEBUG_FUNCPTR(gst_polar_map_set_info);
  filter_class->transform_frame = GST_DEBUG_FUNCPTR(gst_polar_map_transform_frame);

  GST_DEBUG_CATEGORY_INIT(gst_polar_map_debug, "polarmap", 0,
                          "fused undistortion + polar unwrap");
}
