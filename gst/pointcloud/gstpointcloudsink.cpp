// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-pointcloudsink
 *
 * Records `application/x-point-cloud` buffers as one PLY file (binary little-endian by default,
 * ASCII on request), or as XYZ/CSV text. Profiles (`application/x-laser-profile`) are accepted
 * with format=csv. NaN points are skipped.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -e laserscenesrc scene=pipe num-buffers=30 ! polarmap ! laserpeak ! \
 *     conetriangulate ! pointcloudsink location=pipe.ply
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/pointcloudsink.md (the one
 * documentation source; gst-inspect-1.0 pointcloudsink gives the one-line property summaries).
 */
#include "gstpointcloudsink.h"

#include <laser3d/core/atomic_file.h>
#include <laser3d/core/ply.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_point_cloud_sink_debug);
#define GST_CAT_DEFAULT gst_point_cloud_sink_debug

using namespace laser3d;

namespace {

enum class OutputFormat { PlyBinary, PlyAscii, Xyz, Csv };

/* A snapshot a second: at 30 fps of 720-point rings about 0.6 MB appended per snapshot (binary,
 * no timestamps), whatever the recording's length (docs/elements/pointcloudsink.md). */
constexpr double kDefaultSnapshotInterval = 1.0;

struct Settings {
  std::string location;
  OutputFormat format = OutputFormat::PlyBinary;
  bool timestamps = false;
  bool indices = false;
  double snapshot_interval_s = kDefaultSnapshotInterval;
  guint snapshot_frames = 0;
};

/* Everything the streaming thread owns; set up in start(), released in stop(). */
struct State {
  Settings active;      /* snapshot of the settings taken at start() */
  bool input_is_profile = false;
  bool negotiated = false;
  std::unique_ptr<RecordingFile> file; /* null for location=- */
  std::string bytes;                   /* one buffer's records, reused */
  std::vector<StampedPoint> points;    /* one buffer's points, reused */
  uint32_t frames = 0;
  uint32_t frames_at_last_snapshot = 0;
  GstClockTime last_snapshot_pts = GST_CLOCK_TIME_NONE;
  gint64 last_snapshot_us = 0;         /* monotonic clock, for buffers without PTS */
  bool streaming_header_done = false;
};

}  // namespace

struct _GstPointCloudSink {
  GstBaseSink parent;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread only; state.file is replaced under the object lock */
  guint64 points_written; /* of the last recording, once it ended (object lock) */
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
static TextFormat text_format(const Settings &s) {
  return s.format == OutputFormat::Xyz ? TextFormat::Xyz : TextFormat::Csv;
}

static double pts_seconds(GstBuffer *buffer) {
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  return GST_CLOCK_TIME_IS_VALID(pts) ? double(pts) / GST_SECOND : std::nan("");
}

/* The header of the file being recorded, for its format and input. */
static RecordingFile::Header header_for(const State &st) {
  const Settings &s = st.active;
  if (s.format == OutputFormat::PlyBinary || s.format == OutputFormat::PlyAscii) {
    PlyOptions options;
    options.binary = s.format == OutputFormat::PlyBinary;
    options.timestamps = s.timestamps;
    options.indices = s.indices;
    return [options](uint64_t vertices, uint64_t frames) {
      return ply_header(options, vertices, frames);
    };
  }
  const std::string text = st.input_is_profile ? profile_csv_header() : cloud_text_header(text_format(s));
  return [text](uint64_t, uint64_t) { return text; };
}

static void post_write_error(GstPointCloudSink *self, const std::string &error) {
  GST_ELEMENT_ERROR(self, RESOURCE, WRITE, ("pointcloudsink: %s", error.c_str()),
                    ("location '%s'", self->state.active.location.c_str()));
}

/* Finishes the file (EOS, or a stop without EOS): complete at `location` when this returns. */
static bool finish_file(GstPointCloudSink *self) {
  State &st = self->state;
  if (!st.file || st.file->finished()) return true;
  if (!st.file->has_header()) st.file->set_header(header_for(st));
  std::string error;
  if (!st.file->finish(&error)) {
    post_write_error(self, error);
    return false;
  }
  GST_INFO_OBJECT(self, "finished %s (%" G_GUINT64_FORMAT " points, %u frames)",
                  st.active.location.c_str(), st.file->appended_records(), st.frames);
  g_object_notify(G_OBJECT(self), "points-written");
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
  const RecordingFile *file = self->state.file.get();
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
    case PROP_POINTS_WRITTEN:
      g_value_set_uint64(value, file ? file->published_records() : self->points_written);
      break;
    case PROP_FILES_WRITTEN:
      g_value_set_uint(value, file ? file->commits() : self->files_written);
      break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

/* Replaces the recording (under the object lock: the counters read it), keeping the counts of
 * the one that ends. */
static void replace_file(GstPointCloudSink *self, std::unique_ptr<RecordingFile> file) {
  std::unique_ptr<RecordingFile> old;
  GST_OBJECT_LOCK(self);
  if (self->state.file) {
    self->points_written = self->state.file->published_records();
    self->files_written = self->state.file->commits();
  } else if (file) {
    self->points_written = 0;
    self->files_written = 0;
  }
  old = std::move(self->state.file);
  self->state.file = std::move(file);
  GST_OBJECT_UNLOCK(self);
  /* destroyed outside the lock: an unfinished, never committed recording removes its file */
}

static gboolean gst_point_cloud_sink_start(GstBaseSink *sink) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  replace_file(self, nullptr);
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
  if (to_stdout(s)) {
    if (!is_text(s.format)) {
      GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                        ("pointcloudsink: location=- needs format=xyz or format=csv"), (nullptr));
      return FALSE;
    }
    return TRUE;
  }
  /* The file is created now, so an unwritable location fails before any data arrives. */
  auto file = std::make_unique<RecordingFile>(s.location);
  std::string error;
  if (!file->open(&error)) {
    GST_ELEMENT_ERROR(self, RESOURCE, OPEN_WRITE, ("pointcloudsink: %s", error.c_str()),
                      ("location '%s'", s.location.c_str()));
    return FALSE;
  }
  replace_file(self, std::move(file));
  return TRUE;
}

static gboolean gst_point_cloud_sink_stop(GstBaseSink *sink) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  /* Stopped without EOS (Ctrl-C without -e, a forced stop): finish what arrived. A recording
   * that received nothing leaves no file (and whatever was at location untouched). */
  bool ok = true;
  State &st = self->state;
  if (st.file && !st.file->finished() && st.frames > 0) ok = finish_file(self);
  replace_file(self, nullptr);
  destroy_member(&self->state);
  construct_member(&self->state);
  return ok;
}

/* Exactly what set_caps() takes, "" when it does; no side effect: it also answers ACCEPT_CAPS.
 * A refused CAPS event is posted once by watch_caps_refusals() (set_caps() would run, and post,
 * again for every buffer behind the sticky caps). */
static std::string sink_caps_refusal(GstElement *element, GstCaps *caps) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(element);
  CapsPtr accepted(gst_static_pad_template_get_caps(&sink_template));
  if (!gst_caps_is_fixed(caps) || !gst_caps_can_intersect(caps, accepted.get()))
    return describe_caps_refusal("pointcloudsink: unsupported input", caps, accepted.get());
  const bool profile = gst_structure_has_name(gst_caps_get_structure(caps, 0), kProfileMediaType);
  std::string why;
  const bool parsed = profile ? bool(ProfileInfo::from_caps(caps, &why))
                              : bool(CloudInfo::from_caps(caps, &why));
  if (!parsed) return "pointcloudsink: " + why;
  GST_OBJECT_LOCK(self);
  const OutputFormat format = self->settings.format;
  GST_OBJECT_UNLOCK(self);
  if (profile && format != OutputFormat::Csv)
    return std::string("pointcloudsink: format=") + (format == OutputFormat::Xyz ? "xyz" : "ply") +
           " accepts application/x-point-cloud only; write profiles with format=csv";
  return "";
}

static gboolean gst_point_cloud_sink_query(GstBaseSink *sink, GstQuery *query) {
  if (GST_QUERY_TYPE(query) == GST_QUERY_ACCEPT_CAPS) {
    GstCaps *caps = nullptr;
    gst_query_parse_accept_caps(query, &caps);
    gst_query_set_accept_caps_result(query, sink_caps_refusal(GST_ELEMENT(sink), caps).empty());
    return TRUE;
  }
  return GST_BASE_SINK_CLASS(parent_class)->query(sink, query);
}

static gboolean gst_point_cloud_sink_set_caps(GstBaseSink *sink, GstCaps *caps) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  State &st = self->state;
  if (!sink_caps_refusal(GST_ELEMENT(sink), caps).empty()) return FALSE; /* posted already */
  const bool profile = gst_structure_has_name(gst_caps_get_structure(caps, 0), kProfileMediaType);
  if (st.negotiated && profile != st.input_is_profile && st.frames > 0) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("pointcloudsink: input changed between points and profiles mid-stream"),
                      (nullptr));
    return FALSE;
  }
  st.input_is_profile = profile;
  st.negotiated = true;
  return TRUE;
}

/* The records of one buffer (NaN samples skipped) into st.bytes; their count. */
static GstFlowReturn format_buffer(GstPointCloudSink *self, GstBuffer *buffer, uint32_t frame,
                                   uint64_t *records) {
  State &st = self->state;
  const double t = pts_seconds(buffer);
  st.bytes.clear();
  *records = 0;
  if (st.input_is_profile) {
    ProfileView view(buffer, GST_MAP_READ);
    if (!view.valid()) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                        ("pointcloudsink: profile buffer of %zu bytes is not a whole number of "
                         "16-byte samples", view.bytes()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    for (size_t i = 0; i < view.size(); ++i) {
      if (!std::isfinite(view[i].position)) continue;
      append_profile_csv(frame, t, uint32_t(i), view[i], &st.bytes);
      ++*records;
    }
    return GST_FLOW_OK;
  }
  CloudView view(buffer, GST_MAP_READ);
  if (!view.valid()) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("pointcloudsink: cloud buffer of %zu bytes is not a whole number of "
                       "20-byte points", view.bytes()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  st.points.clear();
  for (size_t i = 0; i < view.size(); ++i) {
    const CloudPoint &p = view[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    st.points.push_back({p.x, p.y, p.z, p.strength, t, frame, uint32_t(i), p.flags});
  }
  const Settings &s = st.active;
  if (is_text(s.format)) {
    for (const StampedPoint &p : st.points) append_cloud_text(text_format(s), p, &st.bytes);
  } else {
    PlyOptions options;
    options.binary = s.format == OutputFormat::PlyBinary;
    options.timestamps = s.timestamps;
    options.indices = s.indices;
    append_ply_records(st.points.data(), st.points.size(), options, &st.bytes);
  }
  *records = st.points.size();
  return GST_FLOW_OK;
}

/* Periodic snapshot: by buffer count, or by stream time (PTS; the monotonic clock for buffers
 * without one). */
static bool snapshot_due(State &st, GstBuffer *buffer) {
  const Settings &s = st.active;
  if (s.snapshot_frames > 0 && st.frames - st.frames_at_last_snapshot >= s.snapshot_frames)
    return true;
  if (!(s.snapshot_interval_s > 0)) return false;
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  if (GST_CLOCK_TIME_IS_VALID(pts)) {
    if (!GST_CLOCK_TIME_IS_VALID(st.last_snapshot_pts)) {
      st.last_snapshot_pts = pts;
      return false;
    }
    if (pts < st.last_snapshot_pts) { /* PTS went back (a new segment, a sender restart) */
      st.last_snapshot_pts = pts;
      return false;
    }
    if (double(pts - st.last_snapshot_pts) < s.snapshot_interval_s * double(GST_SECOND))
      return false;
    st.last_snapshot_pts = pts;
    return true;
  }
  const gint64 now = g_get_monotonic_time();
  if (st.last_snapshot_us == 0) {
    st.last_snapshot_us = now;
    return false;
  }
  if (double(now - st.last_snapshot_us) < s.snapshot_interval_s * 1e6) return false;
  st.last_snapshot_us = now;
  return true;
}

static GstFlowReturn gst_point_cloud_sink_render(GstBaseSink *sink, GstBuffer *buffer) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  State &st = self->state;
  const uint32_t frame = st.frames;
  uint64_t records = 0;
  const GstFlowReturn ret = format_buffer(self, buffer, frame, &records);
  if (ret != GST_FLOW_OK) return ret;
  st.frames++;

  if (to_stdout(st.active)) {
    /* Nothing is kept once it is on stdout: memory stays flat in long shell pipelines. */
    bool ok = true;
    if (!st.streaming_header_done) {
      const std::string header =
          st.input_is_profile ? profile_csv_header() : cloud_text_header(text_format(st.active));
      ok = std::fwrite(header.data(), 1, header.size(), stdout) == header.size();
      st.streaming_header_done = true;
    }
    ok = ok && std::fwrite(st.bytes.data(), 1, st.bytes.size(), stdout) == st.bytes.size() &&
         std::fflush(stdout) == 0;
    if (!ok) {
      GST_ELEMENT_ERROR(self, RESOURCE, WRITE, ("pointcloudsink: cannot write to stdout"),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    return GST_FLOW_OK;
  }

  RecordingFile &file = *st.file;
  if (!file.has_header()) file.set_header(header_for(st));
  file.append(st.bytes, records);
  file.end_frame();
  /* snapshot_due() first: it keeps the interval's clock running */
  if (snapshot_due(st, buffer) || file.commit_needed()) {
    st.frames_at_last_snapshot = st.frames;
    std::string error;
    if (!file.commit(&error)) {
      post_write_error(self, error);
      return GST_FLOW_ERROR;
    }
  }
  return GST_FLOW_OK;
}

static gboolean gst_point_cloud_sink_event(GstBaseSink *sink, GstEvent *event) {
  GstPointCloudSink *self = GST_POINT_CLOUD_SINK(sink);
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS) {
    if (!finish_file(self)) {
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
  watch_caps_refusals(GST_BASE_SINK_PAD(self), sink_caps_refusal);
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
                          "Output file (PLY/XYZ/CSV), written atomically; '-' = standard output (xyz/csv)",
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
                           "PLY: add the frame counter and the sample index of every point",
                           FALSE, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SNAPSHOT_INTERVAL,
      g_param_spec_double("snapshot-interval", "Snapshot interval",
                          "Seconds of stream time between complete files on disk; 0 = only at EOS/stop",
                          0.0, 86400.0, kDefaultSnapshotInterval, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_SNAPSHOT_FRAMES,
      g_param_spec_uint("snapshot-frames", "Snapshot frames",
                        "Also make the file on disk complete every this many buffers; 0 = off",
                        0, G_MAXUINT, 0, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_POINTS_WRITTEN,
      g_param_spec_uint64("points-written", "Points written",
                          "Points (or profile samples) the file on disk holds (last snapshot)", 0,
                          G_MAXUINT64, 0, kParamReadable));
  g_object_class_install_property(
      gobject_class, PROP_FILES_WRITTEN,
      g_param_spec_uint("files-written", "Files written",
                        "Snapshots made durable since start, the final file included", 0, G_MAXUINT,
                        0, kParamReadable));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_set_static_metadata(
      element_class, "Point cloud file sink", "Sink/File",
      "Records point clouds as PLY (binary or ASCII), XYZ or CSV, and laser profiles as CSV; "
      "the file on disk is complete up to the last snapshot at every moment",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_POINT_CLOUD_SINK_FORMAT, GstPluginAPIFlags(0));

  base_sink_class->start = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_start);
  base_sink_class->stop = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_stop);
  base_sink_class->set_caps = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_set_caps);
  base_sink_class->query = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_query);
  base_sink_class->render = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_render);
  base_sink_class->event = GST_DEBUG_FUNCPTR(gst_point_cloud_sink_event);

  GST_DEBUG_CATEGORY_INIT(gst_point_cloud_sink_debug, "pointcloudsink", 0,
                          "point cloud file sink");
}
