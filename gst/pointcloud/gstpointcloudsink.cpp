/**
 * SECTION:element-pointcloudsink
 *
 * Accumulates `application/x-point-cloud` buffers and writes them as one PLY file (binary
 * little-endian by default, ASCII on request), or as XYZ/CSV text. Profiles
 * (`application/x-laser-profile`) are accepted with format=csv. NaN points are skipped.
 *
 * The file is written atomically (temporary file in the same directory, fsync, rename) at EOS,
 * when the element stops, and, if asked, as a complete snapshot every N seconds of stream time
 * or every N buffers, so a crash never leaves a half-written file. `location=-` streams text
 * formats to standard output as buffers arrive.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 -e laserscenesrc scene=pipe num-buffers=30 ! polarmap ! laserpeak ! \
 *     conetriangulate ! pointcloudsink location=pipe.ply
 * gst-launch-1.0 laserscenesrc scene=pipe num-buffers=1 ! polarmap ! laserpeak ! \
 *     pointcloudsink format=csv location=-
 * ]|
 */
#include "gstpointcloudsink.h"

#include <laser3d/core/atomic_file.h>
#include <laser3d/core/ply.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_point_cloud_sink_debug);
#define GST_CAT_DEFAULT gst_point_cloud_sink_debug

using namespace laser3d;

namespace {

enum class OutputFormat { PlyBinary, PlyAscii, Xyz, Csv };

struct Settings {
  std::string location;
  OutputFormat format = OutputFormat::PlyBinary;
  bool timestamps = false;
  bool indices = false;
  double snapshot_interval_s = 0;
  guint snapshot_frames = 0;
};

struct ProfileRow {
  uint32_t frame;
  double timestamp_s;
  uint32_t index;
  ProfileSample sample;
};

/* Everything the streaming thread owns; set up in start(), released in stop(). */
struct State {
  Settings active;      /* snapshot of the settings taken at start() */
  bool input_is_profile = false;
  bool negotiated = false;
  std::vector<StampedPoint> points;
  std::vector<ProfileRow> rows;
  uint32_t frames = 0;
  uint32_t frames_at_last_write = 0;
  GstClockTime last_snapshot_pts = GST_CLOCK_TIME_NONE;
  bool dirty = false; /* data arrived since the last complete write */
  bool streaming_header_done = false;
};

}  // namespace

struct _GstPointCloudSink {
  GstBaseSink parent;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread only */
  guint64 points_written; /* guarded by the object lock */
  guint files_written;
};

enum {
  PROP_0,
  PROP_LOCATION,
  PROP_FORMAT,
  PROP_TIMESTAMPS,
  PROP_INDICES,
  PROP_SNAPSHOT_INTERVAL,
  PROP_SNAPSHOT_FRAMES,
  PROP_POINTS_WRITTEN,
  PROP_FILES_WRITTEN,
};

#define GST_TYPE_POINT_CLOUD_SINK_FORMAT (point_cloud_sink_format_get_type())
LASER3D_DEFINE_ENUM_TYPE(point_cloud_sink_format_get_type, "GstPointCloudSinkFormat",
      {int(OutputFormat::PlyBinary), "PLY, binary little-endian", "ply"},
      {int(OutputFormat::PlyAscii), "PLY, ASCII", "ply-ascii"},
      {int(OutputFormat::Xyz), "XYZ text: x y z per line (points only)", "xyz"},
      {int(OutputFormat::Csv), "CSV text with a header (points or profiles)", "csv"})

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS(LASER3D_CLOUD_CAPS "; " LASER3D_PROFILE_CAPS));

#define gst_point_cloud_sink_parent_class parent_class
G_DEFINE_TYPE(GstPointCloudSink, gst_point_cloud_sink, GST_TYPE_BASE_SINK);
GST_ELEMENT_REGISTER_DEFINE(pointcloudsink, "pointcloudsink", GST_RANK_NONE,
                            GST_TYPE_POINT_CLOUD_SINK);

static bool is_text(OutputFormat f) { return f == OutputFormat::Xyz || f == OutputFormat::Csv; }
static bool to_stdout(const Settings &s) { return s.location == "-"; }

static double pts_seconds(GstBuffer *buffer) {
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  return GST_CLOCK_TIME_IS_VALID(pts) ? double(pts) / GST_SECOND : std::nan("");
}

static bool write_everything(FILE *f, const State &st) {
  const Settings &s = st.active;
  switch (s.format) {
    case OutputFormat::PlyBinary:
    case OutputFormat::PlyAscii: {
      PlyOptions options;
      options.binary = s.format == OutputFormat::PlyBinary;
      options.timestamps = s.timestamps;
      options.indices = s.indices;
      options.comments.push_back("frames " + std::to_string(st.frames));
      return write_ply(f, st.points, options);
    }
    case OutputFormat::Xyz:
    case OutputFormat::Csv: {
      const TextFormat tf = s.format == OutputFormat::Xyz ? TextFormat::Xyz : TextFormat::Csv;
      if (st.input_is_profile) {
        if (!write_profile_csv_header(f)) return false;
        for (const ProfileRow &r : st.rows)
          if (!write_profile_csv(f, r.frame, r.timestamp_s, r.index, r.sample)) return false;
        return true;
      }
      if (!write_cloud_text_header(f, tf)) return false;
      for (const StampedPoint &p : st.points)
        if (!write_cloud_text(f, tf, p)) return false;
      return true;
    }
  }
  return false;
}

/* Writes the complete file atomically; posts an element error on failure. */
static bool write_file(GstPointCloudSink *self) {
  State &st = self->state;
  if (to_stdout(st.active)) return true; /* streamed already */
  std::string error;
  const bool ok = write_file_atomically(
      st.active.location, [&](FILE *f) { return write_everything(f, st); }, &error);
  if (!ok) {
    GST_ELEMENT_ERROR(self, RESOURCE, WRITE, ("pointcloudsink: %s", error.c_str()),
                      ("location '%s'", st.active.location.c_str()));
    return false;
  }
  GST_OBJECT_LOCK(self);
  self->points_written = st.input_is_profile ? st.rows.size() : st.points.size();
  self->files_written++;
  GST_OBJECT_UNLOCK(self);
  GST_INFO_OBJECT(self, "wrote %s (%zu points, %u frames)", st.active.location.c_str(),
                  st.input_is_profile ? st.rows.size() : st.points.size(), st.frames);
  st.dirty = false;
  st.frames_at_last_write = st.frames;
  return true;
}

static void gst_point_cloud_sink_set_property(GObject *object, guint prop_id,
                                              const GValue *value, GParamSpec *pspec) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(object);
  GST_OBJECT_LOCK(self);
  switch (prop_id) {
    case PROP_LOCATION: self->settings.location = string_from_value(value); break;
    case PROP_FORMAT: self->settings.format = OutputFormat(g_value_get_enum(value)); break;
    case PROP_TIMESTAMPS: self->settings.timestamps = g_value_get_boolean(value); break;
    case PROP_INDICES: self->settings.indices = g_value_get_boolean(value); break;
    case PROP_SNAPSHOT_INTERVAL: self->settings.snapshot_interval_s = g_value_get_double(value); break;
    case PROP_SNAPSHOT_FRAMES: self->settings.snapshot_frames = g_value_get_uint(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_point_cloud_sink_get_property(GObject *object, guint prop_id, GValue *value,
                                              GParamSpec *pspec) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(object);
  GST_OBJECT_LOCK(self);
  switch (prop_id) {
    case PROP_LOCATION:
      g_value_set_string(value, self->settings.location.empty() ? nullptr
                                                                : self->settings.location.c_str());
      break;
    case PROP_FORMAT: g_value_set_enum(value, int(self->settings.format)); break;
    case PROP_TIMESTAMPS: g_value_set_boolean(value, self->settings.timestamps); break;
    case PROP_INDICES: g_value_set_boolean(value, self->settings.indices); break;
    case PROP_SNAPSHOT_INTERVAL: g_value_set_double(value, self->settings.snapshot_interval_s); break;
    case PROP_SNAPSHOT_FRAMES: g_value_set_uint(value, self->settings.snapshot_frames); break;
    case PROP_POINTS_WRITTEN: g_value_set_uint64(value, self->points_written); break;
    case PROP_FILES_WRITTEN: g_value_set_uint(value, self->files_written); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static gboolean gst_point_cloud_sink_start(GstBaseSink *sink) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  destroy_member(&self->state);
  construct_member(&self->state);
  GST_OBJECT_LOCK(self);
  self->state.active = self->settings;
  self->points_written = 0;
  self->files_written = 0;
  GST_OBJECT_UNLOCK(self);
  const Settings &s = self->state.active;
  if (s.location.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND, ("pointcloudsink: no location set"),
                      ("set location=<file>.ply (or location=- for text on stdout)"));
    return FALSE;
  }
  if (to_stdout(s) && !is_text(s.format)) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("pointcloudsink: location=- needs format=xyz or format=csv"), (nullptr));
    return FALSE;
  }
  return TRUE;
}

static gboolean gst_point_cloud_sink_stop(GstBaseSink *sink) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  /* Stopped without EOS (e.g. Ctrl-C without -e): keep what arrived. */
  bool ok = true;
  if (self->state.dirty) ok = write_file(self);
  destroy_member(&self->state);
  construct_member(&self->state);
  return ok;
}

static gboolean gst_point_cloud_sink_set_caps(GstBaseSink *sink, GstCaps *caps) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  State &st = self->state;
  const GstStructure *s = gst_caps_get_structure(caps, 0);
  const bool profile = gst_structure_has_name(s, kProfileMediaType);
  std::string why;
  const bool parsed = profile ? bool(ProfileInfo::from_caps(caps, &why))
                              : bool(CloudInfo::from_caps(caps, &why));
  if (!parsed) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("pointcloudsink: %s", why.c_str()), (nullptr));
    return FALSE;
  }
  if (profile && st.active.format != OutputFormat::Csv) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("pointcloudsink: format=%s accepts application/x-point-cloud only; "
                       "write profiles with format=csv",
                       st.active.format == OutputFormat::Xyz ? "xyz" : "ply"),
                      (nullptr));
    return FALSE;
  }
  if (st.negotiated && profile != st.input_is_profile && (!st.points.empty() || !st.rows.empty())) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("pointcloudsink: input changed between points and profiles mid-stream"),
                      (nullptr));
    return FALSE;
  }
  st.input_is_profile = profile;
  st.negotiated = true;
  return TRUE;
}

static bool stream_text(GstPointCloudSink *self, size_t first_point, size_t first_row) {
  State &st = self->state;
  const TextFormat tf = st.active.format == OutputFormat::Xyz ? TextFormat::Xyz : TextFormat::Csv;
  bool ok = true;
  if (!st.streaming_header_done) {
    ok = st.input_is_profile ? write_profile_csv_header(stdout) : write_cloud_text_header(stdout, tf);
    st.streaming_header_done = true;
  }
  for (size_t i = first_row; ok && i < st.rows.size(); ++i) {
    const ProfileRow &r = st.rows[i];
    ok = write_profile_csv(stdout, r.frame, r.timestamp_s, r.index, r.sample);
  }
  for (size_t i = first_point; ok && i < st.points.size(); ++i)
    ok = write_cloud_text(stdout, tf, st.points[i]);
  ok = ok && std::fflush(stdout) == 0;
  /* Nothing is kept once it is on stdout: memory stays flat in long shell pipelines. */
  st.rows.clear();
  st.points.clear();
  return ok;
}

static GstFlowReturn gst_point_cloud_sink_render(GstBaseSink *sink, GstBuffer *buffer) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  State &st = self->state;
  const double t = pts_seconds(buffer);
  const uint32_t frame = st.frames++;
  const size_t first_point = st.points.size(), first_row = st.rows.size();

  if (st.input_is_profile) {
    ProfileView view(buffer, GST_MAP_READ);
    if (!view.valid()) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                        ("pointcloudsink: profile buffer of %zu bytes is not a whole number of "
                         "16-byte samples", view.bytes()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    for (size_t i = 0; i < view.size(); ++i)
      if (std::isfinite(view[i].position)) st.rows.push_back({frame, t, uint32_t(i), view[i]});
  } else {
    CloudView view(buffer, GST_MAP_READ);
    if (!view.valid()) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                        ("pointcloudsink: cloud buffer of %zu bytes is not a whole number of "
                         "20-byte points", view.bytes()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    for (size_t i = 0; i < view.size(); ++i) {
      const CloudPoint &p = view[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      st.points.push_back({p.x, p.y, p.z, p.strength, t, frame, uint32_t(i), p.flags});
    }
  }
  st.dirty = true;

  if (to_stdout(st.active)) {
    if (!stream_text(self, first_point, first_row)) {
      GST_ELEMENT_ERROR(self, RESOURCE, WRITE, ("pointcloudsink: cannot write to stdout"),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    st.dirty = false;
    return GST_FLOW_OK;
  }

  /* Periodic complete snapshots (stream time from PTS, or buffer count). */
  bool snapshot = st.active.snapshot_frames > 0 &&
                  st.frames - st.frames_at_last_write >= st.active.snapshot_frames;
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  if (st.active.snapshot_interval_s > 0 && GST_CLOCK_TIME_IS_VALID(pts)) {
    if (!GST_CLOCK_TIME_IS_VALID(st.last_snapshot_pts)) {
      st.last_snapshot_pts = pts;
    } else if (double(pts - st.last_snapshot_pts) >=
               st.active.snapshot_interval_s * double(GST_SECOND)) {
      snapshot = true;
      st.last_snapshot_pts = pts;
    }
  }
  if (snapshot && !write_file(self)) return GST_FLOW_ERROR;
  return GST_FLOW_OK;
}

static gboolean gst_point_cloud_sink_event(GstBaseSink *sink, GstEvent *event) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS) {
    if (!write_file(self)) {
      gst_event_unref(event);
      return FALSE;
    }
  }
  return GST_BASE_SINK_CLASS(parent_class)->event(sink, event);
}

static void gst_point_cloud_sink_finalize(GObject *object) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_point_cloud_sink_init(GstPointCloudSink *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  self->points_written = 0;
  self->files_written = 0;
  /* A file writer: do not wait for the clock (like filesink). */
  gst_base_sink_set_sync(GST_BASE_SINK(self), FALSE);
}

static void gst_point_cloud_sink_class_init(GstPointCloudSinkClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseSinkClass *base_sink_class = GST_BASE_SINK_CLASS(klass);

  gobject_class->set_property = gst_point_cloud_sink_set_property;
  gobject_class->get_property = gst_point_cloud_sink_get_property;
  gobject_class->finalize = gst_point_cloud_sink_finalize;

  g_object_class_install_property(
      gobject_class, PROP_LOCATION,
      g_param_spec_string("location", "Location",
                          "Output file (PLY/XYZ/CSV), written atomically; '-' streams xyz/csv "
                          "text to standard output",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_FORMAT,
      g_param_spec_enum("format", "Format",
                        "Output file format: PLY (binary or ASCII), XYZ or CSV text",
                        GST_TYPE_POINT_CLOUD_SINK_FORMAT,
                        int(OutputFormat::PlyBinary), kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_TIMESTAMPS,
      g_param_spec_boolean("timestamps", "Timestamps",
                           "PLY: add a 'double timestamp' property per point (buffer PTS, s)",
                           FALSE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_INDICES,
      g_param_spec_boolean("indices", "Indices",
                           "PLY: add 'uint frame' (buffer counter) and 'uint index' (sample index "
                           "in the buffer) properties per point",
                           FALSE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SNAPSHOT_INTERVAL,
      g_param_spec_double("snapshot-interval", "Snapshot interval",
                          "Rewrite the complete file every this many seconds of stream time "
                          "(PTS); 0 = only at EOS/stop",
                          0.0, 86400.0, 0.0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SNAPSHOT_FRAMES,
      g_param_spec_uint("snapshot-frames", "Snapshot frames",
                        "Rewrite the complete file every this many buffers; 0 = only at EOS/stop",
                        0, G_MAXUINT, 0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_POINTS_WRITTEN,
      g_param_spec_uint64("points-written", "Points written",
                          "Points (or profile samples) in the last complete file written", 0,
                          G_MAXUINT64, 0, kParamReadable));
  g_object_class_install_property(
      gobject_class, PROP_FILES_WRITTEN,
      g_param_spec_uint("files-written", "Files written",
                        "Complete files (snapshots and final) written since start", 0, G_MAXUINT,
                        0, kParamReadable));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_set_static_metadata(
      element_class, "Point cloud file sink", "Sink/File/Laser3D",
      "Writes point clouds as PLY (binary or ASCII), XYZ or CSV, and laser profiles as CSV; "
      "atomic writes at EOS and in periodic snapshots",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_POINT_CLOUD_SINK_FORMAT, GstPluginAPIFlags(0));

  base_sink_class->start = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_start);
  base_sink_class->stop = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_stop);
  base_sink_class->set_caps = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_set_caps);
  base_sink_class->render = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_render);
  base_sink_class->event = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_event);

  GST_DEBUG_CATEGORY_INIT(gst_point_cloud_sink_debug, "pointcloudsink", 0,
                          "point cloud file sink");
}
