// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-profileplot
 *
 * Draws every `application/x-laser-profile` or `application/x-point-cloud` buffer as one
 * `video/x-raw` frame (RGB family: BGRx, RGB, RGBA, BGRA, ...) with the same timestamps: the
 * host's live graph of the pipe profiler (002 ch. 3, the "makegraph" element of Fig. 3.8) and of
 * the line scanner. Three views:
 *
 * ## Example launch line
 * |[
 * # Live pipe cross-section from the synthetic scene (run in the source tree):
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/profileplot.md (the one
 * documentation source; gst-inspect-1.0 profileplot gives the one-line property summaries).
 */
#include "gstprofileplot.h"

#include "plot_render.h"

#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/pipe_fit_structure.h>

#include <gst/video/video.h>

#include <optional>
#include <string>

GST_DEBUG_CATEGORY_STATIC(gst_profile_plot_debug);
#define GST_CAT_DEFAULT gst_profile_plot_debug

using namespace laser3d;
using laser3d::plot::InputKind;
using laser3d::plot::View;

namespace {

constexpr int kDefaultWidth = 640;
constexpr int kDefaultHeight = 480;
constexpr int kMinSize = 64;
constexpr int kMaxSize = 8192;

struct Settings {
  plot::Settings plot;
  int width = kDefaultWidth;
  int height = kDefaultHeight;
};

/* Streaming-thread state, set in set_caps. */
struct State {
  bool negotiated = false;
  InputKind kind = InputKind::CameraCloud;
  std::optional<ProfileInfo> profile;
  std::optional<CloudInfo> cloud;
  GstVideoInfo out_info{};
  plot::PixelLayout layout;
  bool error_posted = false;             /* set_caps explained a refusal already */
  std::optional<View> warned_view;       /* the unsupported view last warned about */
};

}  // namespace

struct _GstProfilePlot {
  GstBaseTransform parent;
  Settings settings; /* guarded by the object lock */
  State state;       /* streaming thread only */
};

enum {
  PROP_0,
  PROP_VIEW,
  PROP_WIDTH,
  PROP_HEIGHT,
  PROP_SCALE,
  PROP_RANGE,
  PROP_NOMINAL_DIAMETER,
  PROP_DEVIATION_RANGE,
  PROP_THEME,
  PROP_SHOW_TEXT,
  PROP_LEGEND,
};

#define GST_TYPE_PROFILE_PLOT_VIEW (profile_plot_view_get_type())
LASER3D_DEFINE_ENUM_TYPE(profile_plot_view_get_type, "GstProfilePlotView",
      {int(View::Auto), "From the caps: polar profiles -> polar, rows/columns profiles -> line, "
                        "camera clouds -> cross-section, scan clouds -> line",
       "auto"},
      {int(View::CrossSection), "Pipe cross-section X-Y in mm (camera-frame clouds)",
       "cross-section"},
      {int(View::Polar), "Radius against angle (polar profiles, camera-frame clouds)", "polar"},
      {int(View::Line), "Line profile: stripe position (profiles) or height z along x (clouds)",
       "line"})

#define GST_TYPE_PROFILE_PLOT_THEME (profile_plot_theme_get_type())
LASER3D_DEFINE_ENUM_TYPE(profile_plot_theme_get_type, "GstProfilePlotTheme",
      {int(plot::Theme::Light), "Dark ink on white (snapshots, reports)", "light"},
      {int(plot::Theme::Dark), "Light ink on black (live monitors)", "dark"})

/* BGRx first: what ximagesink takes on little-endian hosts; RGB and RGBA for pngenc. */
#define PROFILE_PLOT_VIDEO_FORMATS "{ BGRx, RGB, RGBA, BGRA, RGBx, xRGB, xBGR, ARGB, ABGR, BGR }"
#define PROFILE_PLOT_SRC_CAPS                                                       \
  "video/x-raw, format = (string) " PROFILE_PLOT_VIDEO_FORMATS                     \
  ", width = (int) [ 64, 8192 ], height = (int) [ 64, 8192 ], "                    \
  "framerate = (fraction) [ 0/1, 2147483647/1 ], pixel-aspect-ratio = (fraction) 1/1"

/* Deliberately wider than LASER3D_CLOUD_CAPS / LASER3D_PROFILE_CAPS: the streams often come
 * from another machine (rtppolardepay), and a version or field mismatch must stop the pipeline
 * with the reason (set_caps) rather than a bare not-negotiated from the template check. */
static GstStaticPadTemplate sink_template =
    GST_STATIC_PAD_TEMPLATE("sink", GST_PAD_SINK, GST_PAD_ALWAYS,
                            GST_STATIC_CAPS("application/x-point-cloud; application/x-laser-profile"));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS(PROFILE_PLOT_SRC_CAPS));

#define gst_profile_plot_parent_class parent_class
G_DEFINE_TYPE(GstProfilePlot, gst_profile_plot, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE(profileplot, "profileplot", GST_RANK_NONE, GST_TYPE_PROFILE_PLOT);

static void gst_profile_plot_set_property(GObject *object, guint prop_id, const GValue *value,
                                          GParamSpec *pspec) {
  GstProfilePlot *self = GST_PROFILE_PLOT(object);
  bool resize = false;
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  switch (prop_id) {
    case PROP_VIEW: s.plot.view = View(g_value_get_enum(value)); break;
    case PROP_WIDTH:
      resize = s.width != g_value_get_int(value);
      s.width = g_value_get_int(value);
      break;
    case PROP_HEIGHT:
      resize = s.height != g_value_get_int(value);
      s.height = g_value_get_int(value);
      break;
    case PROP_SCALE: s.plot.scale_mm_per_px = g_value_get_double(value); break;
    case PROP_RANGE: s.plot.range_mm = g_value_get_double(value); break;
    case PROP_NOMINAL_DIAMETER: s.plot.nominal_diameter_mm = g_value_get_double(value); break;
    case PROP_DEVIATION_RANGE: s.plot.deviation_range_mm = g_value_get_double(value); break;
    case PROP_THEME: s.plot.theme = plot::Theme(g_value_get_enum(value)); break;
    case PROP_SHOW_TEXT: s.plot.show_text = g_value_get_boolean(value); break;
    case PROP_LEGEND: s.plot.show_legend = g_value_get_boolean(value); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
  /* A new size is a new output format: renegotiate before the next frame. */
  if (resize) gst_base_transform_reconfigure_src(GST_BASE_TRANSFORM(self));
}

static void gst_profile_plot_get_property(GObject *object, guint prop_id, GValue *value,
                                          GParamSpec *pspec) {
  GstProfilePlot *self = GST_PROFILE_PLOT(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  switch (prop_id) {
    case PROP_VIEW: g_value_set_enum(value, int(s.plot.view)); break;
    case PROP_WIDTH: g_value_set_int(value, s.width); break;
    case PROP_HEIGHT: g_value_set_int(value, s.height); break;
    case PROP_SCALE: g_value_set_double(value, s.plot.scale_mm_per_px); break;
    case PROP_RANGE: g_value_set_double(value, s.plot.range_mm); break;
    case PROP_NOMINAL_DIAMETER: g_value_set_double(value, s.plot.nominal_diameter_mm); break;
    case PROP_DEVIATION_RANGE: g_value_set_double(value, s.plot.deviation_range_mm); break;
    case PROP_THEME: g_value_set_enum(value, int(s.plot.theme)); break;
    case PROP_SHOW_TEXT: g_value_set_boolean(value, s.plot.show_text); break;
    case PROP_LEGEND: g_value_set_boolean(value, s.plot.show_legend); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static Settings settings_snapshot(GstProfilePlot *self) {
  GST_OBJECT_LOCK(self);
  Settings s = self->settings;
  GST_OBJECT_UNLOCK(self);
  return s;
}

/* Sink caps -> the video we can draw them as (the frame rate is kept); src -> our sink
 * template (any profile or cloud). */
static GstCaps *gst_profile_plot_transform_caps(GstBaseTransform *trans, GstPadDirection direction,
                                                GstCaps *caps, GstCaps *filter) {
  GstCaps *result;
  if (direction == GST_PAD_SINK) {
    result = gst_caps_new_empty();
    CapsPtr video(gst_static_pad_template_get_caps(&src_template));
    for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
      const GstStructure *in = gst_caps_get_structure(caps, i);
      GstCaps *one = gst_caps_copy(video.get());
      const GValue *rate = gst_structure_get_value(in, "framerate");
      if (rate && GST_VALUE_HOLDS_FRACTION(rate))
        gst_caps_set_value(one, "framerate", rate);
      result = gst_caps_merge(result, one);
    }
  } else {
    result = gst_static_pad_template_get_caps(&sink_template);
  }
  if (filter) {
    GstCaps *filtered = gst_caps_intersect_full(filter, result, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref(result);
    result = filtered;
  }
  GST_DEBUG_OBJECT(trans, "%s %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
                   direction == GST_PAD_SINK ? "sink" : "src", caps, result);
  return result;
}

/* The output size nearest to width x height that downstream allows; the input frame rate
 * (0/1 when the input has none). */
static GstCaps *gst_profile_plot_fixate_caps(GstBaseTransform *trans, GstPadDirection direction,
                                             GstCaps *caps, GstCaps *othercaps) {
  GstProfilePlot *self = GST_PROFILE_PLOT(trans);
  if (direction != GST_PAD_SINK)
    return GST_BASE_TRANSFORM_CLASS(parent_class)->fixate_caps(trans, direction, caps, othercaps);
  const Settings s = settings_snapshot(self);
  othercaps = gst_caps_truncate(gst_caps_make_writable(othercaps));
  GstStructure *out = gst_caps_get_structure(othercaps, 0);
  gst_structure_fixate_field_nearest_int(out, "width", s.width);
  gst_structure_fixate_field_nearest_int(out, "height", s.height);
  int rate_n = 0, rate_d = 1;
  if (gst_caps_get_size(caps) > 0)
    gst_structure_get_fraction(gst_caps_get_structure(caps, 0), "framerate", &rate_n, &rate_d);
  gst_structure_fixate_field_nearest_fraction(out, "framerate", rate_n, rate_d);
  return gst_caps_fixate(othercaps);
}

static gboolean gst_profile_plot_set_caps(GstBaseTransform *trans, GstCaps *incaps,
                                          GstCaps *outcaps) {
  GstProfilePlot *self = GST_PROFILE_PLOT(trans);
  State &st = self->state;
  st.negotiated = false;
  st.profile.reset();
  st.cloud.reset();
  std::string why;
  const GstStructure *s = gst_caps_get_structure(incaps, 0);
  if (gst_structure_has_name(s, kProfileMediaType)) {
    st.profile = ProfileInfo::from_caps(incaps, &why);
    if (st.profile)
      st.kind = st.profile->geometry == ProfileGeometry::Polar ? InputKind::PolarProfile
                                                              : InputKind::PlainProfile;
  } else {
    st.cloud = CloudInfo::from_caps(incaps, &why);
    if (st.cloud)
      st.kind = st.cloud->frame == CloudFrame::Camera ? InputKind::CameraCloud
                                                      : InputKind::ScanCloud;
  }
  if (!st.profile && !st.cloud) {
    CapsPtr accepted(gst_caps_from_string(LASER3D_CLOUD_CAPS "; " LASER3D_PROFILE_CAPS));
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("profileplot: %s (it draws application/x-laser-profile and "
                       "application/x-point-cloud)",
                       why.c_str()),
                      ("%s", describe_caps_refusal("profileplot sink", incaps, accepted.get())
                                 .c_str()));
    st.error_posted = true;
    return FALSE;
  }
  const View view = settings_snapshot(self).plot.view;
  if (!plot::view_supports(view, st.kind)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("profileplot: view=%s cannot draw a %s; %s (or use view=auto)",
                       plot::to_string(view), plot::to_string(st.kind),
                       plot::describe_view_inputs(view).c_str()),
                      ("input caps %" GST_PTR_FORMAT, incaps));
    st.error_posted = true;
    return FALSE;
  }
  if (!gst_video_info_from_caps(&st.out_info, outcaps)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("profileplot: invalid output caps"),
                      ("%" GST_PTR_FORMAT, outcaps));
    st.error_posted = true;
    return FALSE;
  }
  const GstVideoFormatInfo *finfo = st.out_info.finfo;
  st.layout.channels = GST_VIDEO_FORMAT_INFO_PSTRIDE(finfo, 0);
  st.layout.red = GST_VIDEO_FORMAT_INFO_POFFSET(finfo, GST_VIDEO_COMP_R);
  st.layout.green = GST_VIDEO_FORMAT_INFO_POFFSET(finfo, GST_VIDEO_COMP_G);
  st.layout.blue = GST_VIDEO_FORMAT_INFO_POFFSET(finfo, GST_VIDEO_COMP_B);
  st.warned_view.reset();
  st.negotiated = true;
  GST_INFO_OBJECT(self, "drawing %s as %dx%d %s", plot::to_string(st.kind),
                  GST_VIDEO_INFO_WIDTH(&st.out_info), GST_VIDEO_INFO_HEIGHT(&st.out_info),
                  GST_VIDEO_INFO_NAME(&st.out_info));
  return TRUE;
}

/* A refused CAPS event gets one clear error: either set_caps said why, or downstream takes
 * none of the formats (e.g. GRAY8 only). */
static gboolean gst_profile_plot_sink_event(GstBaseTransform *trans, GstEvent *event) {
  GstProfilePlot *self = GST_PROFILE_PLOT(trans);
  if (GST_EVENT_TYPE(event) != GST_EVENT_CAPS)
    return GST_BASE_TRANSFORM_CLASS(parent_class)->sink_event(trans, event);
  GstCaps *caps = nullptr;
  gst_event_parse_caps(event, &caps);
  CapsPtr incaps(gst_caps_ref(caps));
  self->state.error_posted = false;
  const gboolean ok = GST_BASE_TRANSFORM_CLASS(parent_class)->sink_event(trans, event);
  if (!ok && !self->state.error_posted) {
    CapsPtr drawable(gst_static_pad_template_get_caps(&src_template));
    CapsPtr peer(gst_pad_peer_query_caps(GST_BASE_TRANSFORM_SRC_PAD(trans), nullptr));
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("profileplot: downstream accepts none of the frames profileplot draws "
                       "(video/x-raw, format=%s, width/height 64..8192); add videoconvert "
                       "(and videoscale) after profileplot",
                       PROFILE_PLOT_VIDEO_FORMATS),
                      ("%s; input %" GST_PTR_FORMAT,
                       describe_caps_refusal("profileplot src", peer.get(), drawable.get())
                           .c_str(),
                       incaps.get()));
  }
  return ok;
}

static gboolean gst_profile_plot_transform_size(GstBaseTransform *trans, GstPadDirection direction,
                                                GstCaps *, gsize, GstCaps *othercaps,
                                                gsize *othersize) {
  if (direction != GST_PAD_SINK) return FALSE;
  GstVideoInfo info;
  if (!gst_video_info_from_caps(&info, othercaps)) {
    GST_WARNING_OBJECT(trans, "cannot size output %" GST_PTR_FORMAT, othercaps);
    return FALSE;
  }
  *othersize = GST_VIDEO_INFO_SIZE(&info);
  return TRUE;
}

/* Use downstream's pool with GstVideoMeta when offered (frames are mapped through it); when
 * downstream offers none (fakesink, pngenc, appsink), a pool of our own: a fresh 1.2 MB frame
 * per buffer costs more in page faults than drawing it. */
static gboolean gst_profile_plot_decide_allocation(GstBaseTransform *trans, GstQuery *query) {
  if (gst_query_get_n_allocation_pools(query) == 0) {
    GstCaps *caps = nullptr;
    gst_query_parse_allocation(query, &caps, nullptr);
    GstVideoInfo info;
    if (caps && gst_video_info_from_caps(&info, caps)) {
      GstBufferPool *pool = gst_video_buffer_pool_new();
      gst_query_add_allocation_pool(query, pool, guint(GST_VIDEO_INFO_SIZE(&info)), 2, 0);
      gst_object_unref(pool);
    }
  }
  if (gst_query_get_n_allocation_pools(query) > 0) {
    GstBufferPool *pool = nullptr;
    gst_query_parse_nth_allocation_pool(query, 0, &pool, nullptr, nullptr, nullptr);
    if (pool) {
      GstStructure *config = gst_buffer_pool_get_config(pool);
      if (gst_query_find_allocation_meta(query, GST_VIDEO_META_API_TYPE, nullptr))
        gst_buffer_pool_config_add_option(config, GST_BUFFER_POOL_OPTION_VIDEO_META);
      gst_buffer_pool_set_config(pool, config);
      gst_object_unref(pool);
    }
  }
  return GST_BASE_TRANSFORM_CLASS(parent_class)->decide_allocation(trans, query);
}

static GstFlowReturn gst_profile_plot_transform(GstBaseTransform *trans, GstBuffer *inbuf,
                                                GstBuffer *outbuf) {
  GstProfilePlot *self = GST_PROFILE_PLOT(trans);
  State &st = self->state;
  if (!st.negotiated) return GST_FLOW_NOT_NEGOTIATED;
  const Settings s = settings_snapshot(self);

  View view = s.plot.view == View::Auto ? plot::auto_view(st.kind) : s.plot.view;
  if (!plot::view_supports(view, st.kind)) {
    /* Changed while playing to a view this stream cannot show: say so once, keep drawing. */
    if (st.warned_view != view) {
      GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                          ("profileplot: view=%s cannot draw a %s; drawing view=%s. %s",
                           plot::to_string(view), plot::to_string(st.kind),
                           plot::to_string(plot::auto_view(st.kind)),
                           plot::describe_view_inputs(view).c_str()),
                          (nullptr));
      st.warned_view = view;
    }
    view = plot::auto_view(st.kind);
  }

  plot::Input input;
  input.kind = st.kind;
  input.pts = GST_BUFFER_PTS(inbuf);
  std::optional<ProfileView> profile_view;
  std::optional<CloudView> cloud_view;
  std::optional<PipeFit> fit;
  if (st.profile) {
    profile_view.emplace(inbuf, GST_MAP_READ);
    if (!profile_view->valid() || profile_view->size() != size_t(st.profile->samples)) {
      GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                        ("profileplot: profile buffer of %zu bytes, caps say %d samples of 16 "
                         "bytes (%zu bytes)",
                         profile_view->bytes(), st.profile->samples, st.profile->buffer_size()),
                        (nullptr));
      return GST_FLOW_ERROR;
    }
    input.samples = profile_view->data();
    input.count = profile_view->size();
    input.profile = &*st.profile;
  } else {
    cloud_view.emplace(inbuf, GST_MAP_READ);
    std::string why;
    if (!st.cloud->accepts_size(cloud_view->bytes(), &why) || !cloud_view->valid()) {
      if (why.empty()) why = "cannot map the cloud buffer";
      GST_ELEMENT_ERROR(self, STREAM, FORMAT, ("profileplot: %s", why.c_str()), (nullptr));
      return GST_FLOW_ERROR;
    }
    input.points = cloud_view->data();
    input.count = cloud_view->size();
    input.organized = st.cloud->organized;
    /* conetriangulate's fit of this ring (pipe_fit.h); absent on clouds from the network. */
    fit = pipe_fit_from_structure(find_structure_meta(inbuf, kPipeFitMeta));
    if (fit && plot::drawable(*fit))
      input.fit = &*fit;
    else if (fit)
      input.fit_reason = fit->reason.empty() ? "not drawable" : fit->reason;
  }

  GstVideoFrame frame;
  if (!gst_video_frame_map(&frame, &st.out_info, outbuf, GST_MAP_WRITE)) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("profileplot: cannot map the output frame"),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  cv::Mat image(GST_VIDEO_FRAME_HEIGHT(&frame), GST_VIDEO_FRAME_WIDTH(&frame),
                CV_8UC(st.layout.channels), GST_VIDEO_FRAME_PLANE_DATA(&frame, 0),
                size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0)));
  std::string error;
  const bool drawn = catch_all(
      [&] { plot::render(image, st.layout, view, s.plot, input); }, &error);
  gst_video_frame_unmap(&frame);
  if (!drawn) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("profileplot: drawing failed: %s", error.c_str()),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  return GST_FLOW_OK;
}

static gboolean gst_profile_plot_stop(GstBaseTransform *trans) {
  GstProfilePlot *self = GST_PROFILE_PLOT(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  return TRUE;
}

static void gst_profile_plot_finalize(GObject *object) {
  GstProfilePlot *self = GST_PROFILE_PLOT(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_profile_plot_init(GstProfilePlot *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
}

static void gst_profile_plot_class_init(GstProfilePlotClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass *transform_class = GST_BASE_TRANSFORM_CLASS(klass);

  gobject_class->set_property = gst_profile_plot_set_property;
  gobject_class->get_property = gst_profile_plot_get_property;
  gobject_class->finalize = gst_profile_plot_finalize;

  g_object_class_install_property(
      gobject_class, PROP_VIEW,
      g_param_spec_enum("view", "View",
                        "What to draw: auto (from the caps), cross-section, polar or line",
                        GST_TYPE_PROFILE_PLOT_VIEW, int(View::Auto), kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_WIDTH,
      g_param_spec_int("width", "Width",
                       "Output frame width in px (downstream caps that fix it win)",
                       kMinSize, kMaxSize, kDefaultWidth, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_HEIGHT,
      g_param_spec_int("height", "Height",
                       "Output frame height in px (downstream caps that fix it win)",
                       kMinSize, kMaxSize, kDefaultHeight, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_SCALE,
      g_param_spec_double("scale", "Scale",
                          "Scale in mm per output px of the cross-section and line views; 0 = auto from range",
                          0.0, 1e6, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_RANGE,
      g_param_spec_double("range", "Range",
                          "Shown extent in mm when scale=0 (cross-section radius, line-view width); 0 = auto",
                          0.0, 1e6, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_NOMINAL_DIAMETER,
      g_param_spec_double("nominal-diameter", "Nominal diameter",
                          "Nominal inner pipe diameter in mm, drawn dashed around the fitted centre; 0 = none",
                          0.0, 1e5, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_DEVIATION_RANGE,
      g_param_spec_double("deviation-range", "Deviation range",
                          "Deviation from the fitted wall in mm that gets the full colour; 0 = auto",
                          0.0, 1e4, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_THEME,
      g_param_spec_enum("theme", "Theme", "Colours: light (white background) or dark",
                        GST_TYPE_PROFILE_PLOT_THEME, int(plot::Theme::Light),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_SHOW_TEXT,
      g_param_spec_boolean("show-text", "Show text",
                           "Draw the text block (timestamp, valid samples, diameter, ovality, sigma)",
                           TRUE, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_LEGEND,
      g_param_spec_boolean("legend", "Legend",
                           "Cross-section: a legend of the marks drawn, bottom right (none when "
                           "the frame has no room)",
                           TRUE, kParamReadWritePlaying));

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Laser profile and point cloud plotter", "Filter/Converter/Video",
      "Draws laser profiles and point clouds as video frames: pipe cross-section in mm with the "
      "fitted wall and coloured deviations, polar profile, line profile; one frame per buffer "
      "with the same timestamps",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_PROFILE_PLOT_VIEW, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_PROFILE_PLOT_THEME, GstPluginAPIFlags(0));

  transform_class->transform_caps = GST_DEBUG_FUNCPTR(gst_profile_plot_transform_caps);
  transform_class->fixate_caps = GST_DEBUG_FUNCPTR(gst_profile_plot_fixate_caps);
  transform_class->set_caps = GST_DEBUG_FUNCPTR(gst_profile_plot_set_caps);
  transform_class->sink_event = GST_DEBUG_FUNCPTR(gst_profile_plot_sink_event);
  transform_class->transform_size = GST_DEBUG_FUNCPTR(gst_profile_plot_transform_size);
  transform_class->decide_allocation = GST_DEBUG_FUNCPTR(gst_profile_plot_decide_allocation);
  transform_class->transform = GST_DEBUG_FUNCPTR(gst_profile_plot_transform);
  transform_class->stop = GST_DEBUG_FUNCPTR(gst_profile_plot_stop);

  GST_DEBUG_CATEGORY_INIT(gst_profile_plot_debug, "profileplot", 0,
                          "laser profile and point cloud plotter");
}
