// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-pipereport
 *
 * Collects the rings of a pipe-profiler run (conetriangulate's clouds with their pipe-fit meta:
 * chainage, diameter, ovality, deviation per point) and writes the inspection report at EOS:
 * a CSV per ring, a defect list, an unrolled deviation map, diameter and ovality against
 * chainage, and one self-contained HTML page.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 laserscenesrc scene=pipe speed=150 num-buffers=60 ! polarmap ! laserpeak ! \
 *     conetriangulate speed=150 ! pipereport location=report.html
 * ]|
 *
 * Figures, files and errors: docs/elements/pipereport.md.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstpipereport.h"

#include "pipe_report.h"

#include <laser3d/core/calib_error.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/pipe_fit_structure.h>

#include <cmath>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_pipe_report_debug);
#define GST_CAT_DEFAULT gst_pipe_report_debug

using namespace laser3d;

namespace {

struct Settings {
  std::string location;
  report::Settings report;
};

struct State {
  Settings active;                      /* snapshot taken at start() */
  std::vector<report::RingRecord> rings;
  uint64_t next_index = 0;
  bool written = false;
};

}  // namespace

struct _GstPipeReport {
  GstBaseSink parent;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread (and start/stop) */
  guint64 rings;     /* guarded by the object lock */
  guint defects;     /* guarded by the object lock */
};

enum {
  PROP_0,
  PROP_LOCATION,
  PROP_THRESHOLD,
  PROP_NOMINAL_DIAMETER,
  PROP_ANGLE_BINS,
  PROP_MAP_RANGE,
  PROP_TITLE,
  PROP_RINGS,
  PROP_DEFECTS,
};

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS(LASER3D_CLOUD_CAPS ", organized = (boolean) true, frame = (string) camera"));

#define gst_pipe_report_parent_class parent_class
G_DEFINE_TYPE(GstPipeReport, gst_pipe_report, GST_TYPE_BASE_SINK);
GST_ELEMENT_REGISTER_DEFINE(pipereport, "pipereport", GST_RANK_NONE, GST_TYPE_PIPE_REPORT);

static void gst_pipe_report_set_property(GObject *object, guint prop_id, const GValue *value,
                                         GParamSpec *pspec) {
  GstPipeReport *self = GST_PIPE_REPORT(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_LOCATION: s.location = string_from_value(value); break;
    case PROP_THRESHOLD: s.report.threshold_mm = g_value_get_double(value); break;
    case PROP_NOMINAL_DIAMETER: s.report.nominal_diameter_mm = g_value_get_double(value); break;
    case PROP_ANGLE_BINS: s.report.angle_bins = int(g_value_get_uint(value)); break;
    case PROP_MAP_RANGE: s.report.map_range_mm = g_value_get_double(value); break;
    case PROP_TITLE: s.report.title = string_from_value(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_pipe_report_get_property(GObject *object, guint prop_id, GValue *value,
                                         GParamSpec *pspec) {
  GstPipeReport *self = GST_PIPE_REPORT(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  switch (prop_id) {
    case PROP_LOCATION:
      g_value_set_string(value, s.location.empty() ? nullptr : s.location.c_str());
      break;
    case PROP_THRESHOLD: g_value_set_double(value, s.report.threshold_mm); break;
    case PROP_NOMINAL_DIAMETER: g_value_set_double(value, s.report.nominal_diameter_mm); break;
    case PROP_ANGLE_BINS: g_value_set_uint(value, guint(s.report.angle_bins)); break;
    case PROP_MAP_RANGE: g_value_set_double(value, s.report.map_range_mm); break;
    case PROP_TITLE: g_value_set_string(value, s.report.title.c_str()); break;
    case PROP_RINGS: g_value_set_uint64(value, self->rings); break;
    case PROP_DEFECTS: g_value_set_uint(value, self->defects); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static gboolean gst_pipe_report_start(GstBaseSink *sink) {
  GstPipeReport *self = GST_PIPE_REPORT(sink);
  destroy_member(&self->state);
  construct_member(&self->state);
  GST_OBJECT_LOCK(self);
  self->state.active = self->settings;
  self->rings = 0;
  self->defects = 0;
  GST_OBJECT_UNLOCK(self);
  if (self->state.active.location.empty()) {
    GST_ELEMENT_ERROR(self, RESOURCE, NOT_FOUND, ("pipereport: no location set"),
                      ("set location to the report's HTML file, e.g. location=report.html"));
    return FALSE;
  }
  return TRUE;
}

static gboolean gst_pipe_report_stop(GstBaseSink *sink) {
  GstPipeReport *self = GST_PIPE_REPORT(sink);
  destroy_member(&self->state);
  construct_member(&self->state);
  return TRUE;
}

static GstFlowReturn gst_pipe_report_render(GstBaseSink *sink, GstBuffer *buffer) {
  GstPipeReport *self = GST_PIPE_REPORT(sink);
  State &st = self->state;
  const GstStructure *meta = find_structure_meta(buffer, kPipeFitMeta);
  const std::optional<PipeFit> fit = meta ? pipe_fit_from_structure(meta) : std::nullopt;
  if (!fit) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("pipereport: the cloud carries no %s: connect it to conetriangulate with "
                       "fit=true (directly, or through elements that keep buffer metas)",
                       kPipeFitMeta),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  double travel = NAN, chainage = NAN;
  gst_structure_get_double(meta, pipe_fit_field::kTravel, &travel);
  gst_structure_get_double(meta, pipe_fit_field::kChainage, &chainage);
  CloudView points(buffer, GST_MAP_READ);
  if (!points.valid()) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("pipereport: a cloud buffer of %" G_GSIZE_FORMAT
                       " bytes is not a whole number of 20-byte points",
                       gst_buffer_get_size(buffer)),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  report::RingRecord ring = report::ring_from_cloud(*fit, travel, chainage, points.data(), points.size(),
                                                    st.active.report.angle_bins);
  ring.index = st.next_index++;
  ring.pts_ns = GST_BUFFER_PTS_IS_VALID(buffer) ? GST_BUFFER_PTS(buffer) : UINT64_MAX;
  st.rings.push_back(std::move(ring));
  GST_OBJECT_LOCK(self);
  self->rings = st.rings.size();
  GST_OBJECT_UNLOCK(self);
  return GST_FLOW_OK;
}

/* At EOS: the report, then the `pipe-report` element message; an error names the file. */
static bool write_run_report(GstPipeReport *self) {
  State &st = self->state;
  if (st.written) return true;
  st.written = true;
  const report::Report rep = report::build_report(st.rings, st.active.report);
  const report::ReportFiles files = report::report_files(st.active.location);
  try {
    report::write_report(rep, st.active.report, files);
  } catch (const CalibrationError &e) {
    GST_ELEMENT_ERROR(self, RESOURCE, OPEN_WRITE, ("pipereport: %s", e.what()), (nullptr));
    return false;
  }
  GST_OBJECT_LOCK(self);
  self->defects = guint(rep.defects.size());
  GST_OBJECT_UNLOCK(self);
  GST_INFO_OBJECT(self, "report of %zu rings, %zu defects: %s", rep.rings.size(), rep.defects.size(),
                  files.html.c_str());
  GstStructure *s = gst_structure_new(
      "pipe-report", "location", G_TYPE_STRING, files.html.c_str(), "rings-csv", G_TYPE_STRING,
      files.rings_csv.c_str(), "defects-csv", G_TYPE_STRING, files.defects_csv.c_str(), "map",
      G_TYPE_STRING, files.map_png.c_str(), "plot", G_TYPE_STRING, files.plot_png.c_str(), "rings",
      G_TYPE_UINT64, guint64(rep.rings.size()), "defects", G_TYPE_UINT, guint(rep.defects.size()),
      "nominal-diameter", G_TYPE_DOUBLE, rep.nominal_diameter_mm, nullptr);
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
  return true;
}

static gboolean gst_pipe_report_event(GstBaseSink *sink, GstEvent *event) {
  GstPipeReport *self = GST_PIPE_REPORT(sink);
  if (GST_EVENT_TYPE(event) == GST_EVENT_EOS && !write_run_report(self)) {
    gst_event_unref(event);
    return FALSE;
  }
  return GST_BASE_SINK_CLASS(parent_class)->event(sink, event);
}

static void gst_pipe_report_finalize(GObject *object) {
  GstPipeReport *self = GST_PIPE_REPORT(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_pipe_report_init(GstPipeReport *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  self->rings = 0;
  self->defects = 0;
  /* a report, not a display: every ring counts, none is late */
  gst_base_sink_set_sync(GST_BASE_SINK(self), FALSE);
}

static void gst_pipe_report_class_init(GstPipeReportClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseSinkClass *sink_class = GST_BASE_SINK_CLASS(klass);
  gobject_class->set_property = gst_pipe_report_set_property;
  gobject_class->get_property = gst_pipe_report_get_property;
  gobject_class->finalize = gst_pipe_report_finalize;
  const report::Settings defaults;

  g_object_class_install_property(
      gobject_class, PROP_LOCATION,
      g_param_spec_string("location", "Location",
                          "The report's HTML file; the CSV and PNG files are written beside it",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_THRESHOLD,
      g_param_spec_double("threshold", "Threshold",
                          "Deviation from the fitted wall in mm beyond which a defect is listed",
                          0.01, 1000.0, defaults.threshold_mm, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_NOMINAL_DIAMETER,
      g_param_spec_double("nominal-diameter", "Nominal diameter",
                          "Nominal inner diameter in mm of the capacity loss; 0 = the run's median diameter",
                          0.0, 100000.0, defaults.nominal_diameter_mm, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_ANGLE_BINS,
      g_param_spec_uint("angle-bins", "Angle bins",
                        "Columns of the deviation map and the defect search around the pipe",
                        36, 3600, guint(defaults.angle_bins), kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_MAP_RANGE,
      g_param_spec_double("map-range", "Map range",
                          "Colour scale of the deviation map, +- mm; 0 = auto (the data, at least 2 x threshold)",
                          0.0, 1000.0, defaults.map_range_mm, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_TITLE,
      g_param_spec_string("title", "Title", "The report's title (the HTML page's heading)",
                          defaults.title.c_str(), kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_RINGS,
      g_param_spec_uint64("rings", "Rings", "Rings collected since start", 0, G_MAXUINT64, 0,
                          kParamReadable));
  g_object_class_install_property(
      gobject_class, PROP_DEFECTS,
      g_param_spec_uint("defects", "Defects", "Defects listed in the last report written", 0,
                        G_MAXUINT, 0, kParamReadable));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_set_static_metadata(
      element_class, "Pipe inspection report", "Sink/File",
      "Writes a pipe run's inspection report at EOS: rings, defects, deviation map, diameter and ovality plot",
      "gst-laser3d developers");

  sink_class->start = GST_DEBUG_FUNCPTR(gst_pipe_report_start);
  sink_class->stop = GST_DEBUG_FUNCPTR(gst_pipe_report_stop);
  sink_class->render = GST_DEBUG_FUNCPTR(gst_pipe_report_render);
  sink_class->event = GST_DEBUG_FUNCPTR(gst_pipe_report_event);

  GST_DEBUG_CATEGORY_INIT(gst_pipe_report_debug, "pipereport", 0, "pipe inspection report");
}
