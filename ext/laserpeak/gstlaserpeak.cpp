// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-laserpeak
 *
 * Finds the laser stripe in every line of a greyscale image with sub-pixel precision and
 * outputs one `application/x-laser-profile` buffer per frame: one sample per image column
 * (`axis=columns`), per image row (`axis=rows`), or per polar angle when the input comes from
 * polarmap (its polar-* caps fields are copied into the profile caps; the search then runs along
 * each polar column, i.e. along the radius). Each sample holds the position along the search
 * axis (px, NaN = no stripe), the strength (peak height above the local background, DN), the
 * stripe width (FWHM, px) and flags (interpolated, saturated, outside, ambiguous, border).
 *
 * Methods: `weighted-average` (threshold, then the weighted mean of the whole line: 002
 * III.B.4-5), `window-centroid` (brightest sample +- `half-window`, threshold-weighted centre:
 * 000 eq. 4, 002's recommended "weighted average around the peak"), `gaussian` (3-point
 * log-parabola), `parabolic` (3-point parabola) and `blais-rioux` (4th-order FIR derivative zero
 * crossing). docs/peak-methods.md compares their accuracy; docs/elements/laserpeak.md gives the
 * formulas.
 *
 * The threshold is absolute (`threshold` in DN) or automatic (`threshold=-1`: median + k x
 * 1.4826 x MAD of a subsample of the frame, `threshold-k`). `background=reference` subtracts a
 * laser-off frame (from `background-file`, the `capture-background` action signal, or else the
 * first frame); `background=alternate` serves cameras that strobe the laser on alternate frames:
 * laser-off frames (rule: `laser-off-frames`) are not output and are subtracted from the next
 * laser-on frame, so there is one profile per laser-on frame. `max-gap` fills short runs of
 * missing samples by linear interpolation (wrapping around in a 360-degree polar profile),
 * 002's recommendation instead of dilation.
 *
 * Timestamps, duration and buffer flags of each frame are copied to its profile.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 -e v4l2src ! video/x-raw,format=YUY2,width=640,height=480 ! polarmap \
 *     camera-file=camera.yaml ! laserpeak max-gap=8 ! conetriangulate ! fakesink
 * gst-launch-1.0 v4l2src ! videoconvert ! video/x-raw,format=GRAY8 ! laserpeak axis=rows \
 *     blur-sigma=1 max-gap=10 ! linetriangulate ! pointcloudsink location=scan.ply
 * gst-launch-1.0 videotestsrc pattern=ball num-buffers=2 ! videoconvert ! video/x-raw,format=GRAY8 ! \
 *     laserpeak axis=rows method=gaussian ! pointcloudsink format=csv location=-
 * ]|
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstlaserpeak.h"

#include <gst/video/video.h>
#include <laser3d/calibration/calib_file.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "peak_detect.h"

GST_DEBUG_CATEGORY_STATIC(gst_laser_peak_debug);
#define GST_CAT_DEFAULT gst_laser_peak_debug

using namespace laser3d;
using laserpeak::Axis;
using laserpeak::DetectorSettings;
using laserpeak::Method;
using laserpeak::PeakPolicy;

namespace {

enum class BackgroundMode : int { None = 0, Reference, Alternate };
enum class LaserOffRule : int { Auto = 0, Even, Odd };

/* Everything a property sets; guarded by the object lock. The streaming thread copies it once
 * per frame (settings marked MUTABLE_PLAYING take effect on the next frame). */
/* The element's stripe-end rules (docs/elements/laserpeak.md): on by default, where the raw
 * detector's DetectorSettings has them off. */
constexpr double kDefaultMinRelativeStrength = 0.5, kDefaultStrengthFloor = 0.15;
DetectorSettings element_detector_defaults() {
  DetectorSettings d;
  d.min_relative_strength = kDefaultMinRelativeStrength;
  d.strength_floor = kDefaultStrengthFloor;
  return d;
}

struct Settings {
  DetectorSettings detector = element_detector_defaults();
  double blur_sigma = 0;
  BackgroundMode background = BackgroundMode::None;
  LaserOffRule laser_off = LaserOffRule::Auto;
  std::string background_file;
};

/* Streaming-thread state, set up in start()/set_caps(), released in stop(). */
struct State {
  bool configured = false;
  GstVideoInfo video{};
  bool sixteen_bit = false;
  bool polar = false;
  bool full_circle = false;
  ProfileInfo profile;
  laserpeak::PeakDetector detector;

  cv::Mat background_image;           /* loaded from background-file at start() */
  std::string background_image_path;
  std::vector<uint8_t> reference;     /* packed laser-off reference (background=reference) */
  bool have_reference = false;
  std::vector<uint8_t> last_off;      /* packed last laser-off frame (background=alternate) */
  bool have_last_off = false;
  uint64_t last_sum = 0;
  bool have_last_sum = false;
  uint64_t frame_count = 0;
  BackgroundMode last_mode = BackgroundMode::None;

  std::vector<uint8_t> subtracted, blurred; /* packed work frames */
  std::vector<uint8_t> blur_scratch8;    /* padded row of the horizontal blur */
  std::vector<uint16_t> blur_scratch16;
  std::optional<laserpeak::GaussianKernel> kernel;
  double kernel_sigma = 0;
  /* band-edge warnings already posted this stream (one each) */
  bool warned_low = false, warned_high = false, warned_empty = false;
};

}  // namespace

struct _GstLaserPeak {
  GstBaseTransform parent;
  Settings settings; /* object lock */
  bool capture_requested; /* object lock */
  guint last_threshold;   /* object lock */
  State state;            /* streaming thread */
};

enum {
  PROP_0,
  PROP_AXIS,
  PROP_METHOD,
  PROP_HALF_WINDOW,
  PROP_BLUR_SIGMA,
  PROP_THRESHOLD,
  PROP_THRESHOLD_K,
  PROP_MIN_WIDTH,
  PROP_MAX_WIDTH,
  PROP_PEAK,
  PROP_MAX_GAP,
  PROP_SATURATION,
  PROP_BACKGROUND,
  PROP_BACKGROUND_FILE,
  PROP_LASER_OFF_FRAMES,
  PROP_LAST_THRESHOLD,
  PROP_MIN_RELATIVE_STRENGTH,
  PROP_PLATEAU_WINDOW,
  PROP_STRENGTH_FLOOR,
  PROP_PART_EDGES,
};

enum { SIGNAL_CAPTURE_BACKGROUND, LAST_SIGNAL };
static guint laser_peak_signals[LAST_SIGNAL] = {0};

LASER3D_DEFINE_ENUM_TYPE(laser_peak_axis_get_type, "GstLaserPeakAxis",
                 {int(Axis::Rows), "One sample per image row; position = column x", "rows"},
                 {int(Axis::Columns),
                  "One sample per image column (or polar angle); position = row y", "columns"})
LASER3D_DEFINE_ENUM_TYPE(
    laser_peak_method_get_type, "GstLaserPeakMethod",
    {int(Method::WeightedAverage),
     "Threshold, weighted mean of the whole line (002 III.B.4-5)", "weighted-average"},
    {int(Method::WindowCentroid),
     "Brightest sample +- half-window, threshold-weighted centre (000 eq. 4)", "window-centroid"},
    {int(Method::Gaussian), "3-point log-parabola (Gaussian) fit around the brightest sample",
     "gaussian"},
    {int(Method::Parabolic), "3-point parabola fit around the brightest sample", "parabolic"},
    {int(Method::BlaisRioux), "Zero crossing of the 4th-order FIR derivative (Blais-Rioux)",
     "blais-rioux"})
LASER3D_DEFINE_ENUM_TYPE(laser_peak_policy_get_type, "GstLaserPeakPolicy",
                 {int(PeakPolicy::Strongest), "The stripe with the brightest sample", "strongest"},
                 {int(PeakPolicy::First), "The first stripe along the line (lowest index)",
                  "first"},
                 {int(PeakPolicy::Last), "The last stripe along the line (highest index)", "last"},
                 {int(PeakPolicy::Nearest),
                  "The stripe that continues the neighbouring samples (follows the line)", "nearest"})
LASER3D_DEFINE_ENUM_TYPE(laser_peak_background_get_type, "GstLaserPeakBackground",
                 {int(BackgroundMode::None), "No background subtraction", "none"},
                 {int(BackgroundMode::Reference),
                  "Subtract a laser-off reference frame (background-file, capture-background, "
                  "or the first frame)",
                  "reference"},
                 {int(BackgroundMode::Alternate),
                  "Laser strobed on alternate frames: subtract the previous laser-off frame, "
                  "output laser-on frames only",
                  "alternate"})
LASER3D_DEFINE_ENUM_TYPE(laser_peak_laser_off_get_type, "GstLaserPeakLaserOff",
                 {int(LaserOffRule::Auto),
                  "A frame not brighter (pixel sum) than the frame before it is laser-off",
                  "auto"},
                 {int(LaserOffRule::Even), "Frames 0, 2, 4, ... (counted from start) are laser-off",
                  "even"},
                 {int(LaserOffRule::Odd), "Frames 1, 3, 5, ... (counted from start) are laser-off",
                  "odd"})

#define SINK_CAPS                                                                           \
  "video/x-raw, format = (string) { GRAY8, GRAY16_LE }, width = (int) [ 1, 65535 ], "       \
  "height = (int) [ 1, 65535 ], framerate = (fraction) [ 0/1, MAX ]"

static GstStaticPadTemplate sink_template =
    GST_STATIC_PAD_TEMPLATE("sink", GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS(SINK_CAPS));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS(LASER3D_PROFILE_CAPS));

#define gst_laser_peak_parent_class parent_class
G_DEFINE_TYPE(GstLaserPeak, gst_laser_peak, GST_TYPE_BASE_TRANSFORM);
GST_ELEMENT_REGISTER_DEFINE(laserpeak, "laserpeak", GST_RANK_NONE, GST_TYPE_LASER_PEAK);

/* ------------------------------------------------------------------------------------------ */

static bool is_full_circle(const PolarGrid &grid, int angles) {
  const double step = std::fabs(grid.angle_step_deg);
  return std::fabs(step * angles - 360.0) <= 0.5 * step;
}

/* The profile caps for one fixed video structure; nullopt when the structure is not fixed. */
static std::optional<ProfileInfo> profile_for(const GstStructure *video, Axis axis) {
  int width = 0, height = 0;
  if (!gst_structure_get_int(video, "width", &width) ||
      !gst_structure_get_int(video, "height", &height))
    return std::nullopt;
  ProfileInfo info;
  info.image_width = width;
  info.image_height = height;
  gst_structure_get_fraction(video, "framerate", &info.fps_n, &info.fps_d);
  if (auto polar = get_polar_fields(video)) {
    info.geometry = ProfileGeometry::Polar;
    info.samples = width;
    info.polar = polar->grid;
    info.undistorted = polar->undistorted;
    info.intrinsics = polar->intrinsics;
    info.rectify_phi_deg = polar->rectify_phi_deg;
    info.rectify_omega_deg = polar->rectify_omega_deg;
  } else {
    info.geometry = axis == Axis::Rows ? ProfileGeometry::Rows : ProfileGeometry::Columns;
    info.samples = axis == Axis::Rows ? height : width;
  }
  return info;
}

static GstCaps *gst_laser_peak_transform_caps(GstBaseTransform *trans, GstPadDirection direction,
                                              GstCaps *caps, GstCaps *filter) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  GstCaps *result = gst_caps_new_empty();
  if (direction == GST_PAD_SINK) {
    GST_OBJECT_LOCK(self);
    const Axis axis = self->settings.detector.axis;
    GST_OBJECT_UNLOCK(self);
    for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
      const GstStructure *s = gst_caps_get_structure(caps, i);
      if (auto info = profile_for(s, axis)) {
        gst_caps_append(result, info->to_caps());
      } else {
        const bool polar = gst_structure_has_field(s, "polar-center-x");
        const char *geometry = polar ? "polar" : (axis == Axis::Rows ? "rows" : "columns");
        gst_caps_append_structure(
            result, gst_structure_new(kProfileMediaType, "version", G_TYPE_INT, kFormatVersion,
                                      "samples", GST_TYPE_INT_RANGE, 1, laserpeak::kMaxLineLength,
                                      "geometry", G_TYPE_STRING, geometry, nullptr));
      }
    }
  } else {
    gst_caps_append(result, gst_static_pad_template_get_caps(&sink_template));
  }
  if (filter) {
    GstCaps *intersection = gst_caps_intersect_full(filter, result, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref(result);
    result = intersection;
  }
  GST_DEBUG_OBJECT(self, "%s caps %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
                   direction == GST_PAD_SINK ? "sink" : "src", caps, result);
  return result;
}

/* The reason sink caps are refused ("" when they are GRAY8/GRAY16_LE video). No side effect:
 * it answers ACCEPT_CAPS queries (autoplugging and renegotiation ask them of candidates that are
 * then not used); watch_caps_refusals() posts it as the element's error when such caps really
 * arrive. Caps that pass here but cannot be used (malformed polar fields, polar input with
 * axis=rows) are refused in set_caps with an element error. */
static std::string sink_caps_refusal(GstElement *, GstCaps *caps) {
  CapsPtr accepted(gst_static_pad_template_get_caps(&sink_template));
  if (gst_caps_is_subset(caps, accepted.get())) return "";
  return describe_caps_refusal("laserpeak accepts GRAY8 or GRAY16_LE video only "
                               "(convert with videoconvert, or use polarmap)",
                               caps, accepted.get());
}

static gboolean gst_laser_peak_accept_caps(GstBaseTransform *trans, GstPadDirection direction,
                                           GstCaps *caps) {
  if (direction == GST_PAD_SINK && gst_caps_is_fixed(caps) &&
      !sink_caps_refusal(GST_ELEMENT(trans), caps).empty())
    return FALSE;
  return GST_BASE_TRANSFORM_CLASS(parent_class)->accept_caps(trans, direction, caps);
}

static bool check_background_image(GstLaserPeak *self) {
  State &st = self->state;
  if (st.background_image.empty()) return true;
  const int depth = st.sixteen_bit ? CV_16U : CV_8U;
  const int width = GST_VIDEO_INFO_WIDTH(&st.video), height = GST_VIDEO_INFO_HEIGHT(&st.video);
  if (st.background_image.cols != width || st.background_image.rows != height ||
      st.background_image.depth() != depth) {
    const std::string what =
        "the background image is " + std::to_string(st.background_image.cols) + "x" +
        std::to_string(st.background_image.rows) +
        (st.background_image.depth() == CV_16U ? " 16-bit" : " 8-bit") + ", the stream is " +
        std::to_string(width) + "x" + std::to_string(height) +
        (st.sixteen_bit ? " 16-bit" : " 8-bit");
    LASER3D_POST_CALIBRATION_ERROR(
        self, CalibrationError(CalibrationError::Kind::BadValue, st.background_image_path,
                               "", what));
    return false;
  }
  const size_t row_bytes = size_t(width) * (st.sixteen_bit ? 2 : 1);
  st.reference.resize(row_bytes * size_t(height));
  for (int y = 0; y < height; ++y)
    std::memcpy(st.reference.data() + size_t(y) * row_bytes, st.background_image.ptr(y),
                row_bytes);
  st.have_reference = true;
  return true;
}

static gboolean gst_laser_peak_set_caps(GstBaseTransform *trans, GstCaps *incaps,
                                        GstCaps *outcaps) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  State &st = self->state;
  GstVideoInfo info;
  if (!gst_video_info_from_caps(&info, incaps) ||
      (GST_VIDEO_INFO_FORMAT(&info) != GST_VIDEO_FORMAT_GRAY8 &&
       GST_VIDEO_INFO_FORMAT(&info) != GST_VIDEO_FORMAT_GRAY16_LE)) {
    CapsPtr accepted(gst_static_pad_template_get_caps(&sink_template));
    const std::string text = describe_caps_refusal("laserpeak", incaps, accepted.get());
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("%s", text.c_str()), (nullptr));
    return FALSE;
  }
  GST_OBJECT_LOCK(self);
  const Axis axis = self->settings.detector.axis;
  GST_OBJECT_UNLOCK(self);
  const GstStructure *s = gst_caps_get_structure(incaps, 0);
  std::string why;
  const bool polar = gst_structure_has_field(s, "polar-center-x");
  if (polar && !get_polar_fields(s, &why)) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("laserpeak: %s", why.c_str()),
                      ("caps %" GST_PTR_FORMAT, incaps));
    return FALSE;
  }
  if (polar && axis == Axis::Rows) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("laserpeak: polar input (from polarmap) is searched along each polar "
                       "column (one sample per angle): use axis=columns"),
                      (nullptr));
    return FALSE;
  }
  auto profile = ProfileInfo::from_caps(outcaps, &why);
  if (!profile) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("laserpeak: output caps: %s", why.c_str()),
                      (nullptr));
    return FALSE;
  }
  const bool size_changed = !st.configured ||
                            GST_VIDEO_INFO_WIDTH(&info) != GST_VIDEO_INFO_WIDTH(&st.video) ||
                            GST_VIDEO_INFO_HEIGHT(&info) != GST_VIDEO_INFO_HEIGHT(&st.video) ||
                            GST_VIDEO_INFO_FORMAT(&info) != GST_VIDEO_INFO_FORMAT(&st.video);
  st.video = info;
  st.sixteen_bit = GST_VIDEO_INFO_FORMAT(&info) == GST_VIDEO_FORMAT_GRAY16_LE;
  st.polar = polar;
  st.profile = *profile;
  st.full_circle = polar && profile->polar && is_full_circle(*profile->polar, info.width);
  if (size_changed) {
    /* A reference of another size or depth would be meaningless. */
    st.have_reference = false;
    st.have_last_off = false;
    st.have_last_sum = false;
    if (!check_background_image(self)) return FALSE;
  }
  st.configured = true;
  GST_INFO_OBJECT(self, "%dx%d %s, %d samples (%s)%s", info.width, info.height,
                  st.sixteen_bit ? "GRAY16_LE" : "GRAY8", profile->samples,
                  to_string(profile->geometry), st.full_circle ? ", 360 deg" : "");
  return TRUE;
}

static gboolean gst_laser_peak_start(GstBaseTransform *trans) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  GST_OBJECT_LOCK(self);
  const std::string file = self->settings.background_file;
  GST_OBJECT_UNLOCK(self);
  if (!file.empty()) {
    State &st = self->state;
    if (!g_file_test(file.c_str(), G_FILE_TEST_EXISTS)) {
      LASER3D_POST_CALIBRATION_ERROR(
          self, CalibrationError(CalibrationError::Kind::FileNotFound, file, "",
                                 "background image not found"));
      return FALSE;
    }
    cv::Mat image;
    std::string error;
    if (!catch_all([&] { image = cv::imread(file, cv::IMREAD_UNCHANGED); }, &error) ||
        image.empty() || image.channels() != 1 ||
        (image.depth() != CV_8U && image.depth() != CV_16U)) {
      LASER3D_POST_CALIBRATION_ERROR(
          self, CalibrationError(CalibrationError::Kind::BadValue, file, "",
                                 "not a single-channel 8- or 16-bit image (PNG)" +
                                     (error.empty() ? std::string() : ": " + error)));
      return FALSE;
    }
    st.background_image = image;
    st.background_image_path = file;
  }
  return TRUE;
}

static gboolean gst_laser_peak_stop(GstBaseTransform *trans) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  destroy_member(&self->state);
  construct_member(&self->state);
  return TRUE;
}

static gboolean gst_laser_peak_sink_event(GstBaseTransform *trans, GstEvent *event) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  if (GST_EVENT_TYPE(event) == GST_EVENT_FLUSH_STOP) {
    /* A seek or flush breaks the on/off alternation: start pairing again. */
    self->state.have_last_off = false;
    self->state.have_last_sum = false;
    self->state.frame_count = 0;
  }
  return GST_BASE_TRANSFORM_CLASS(parent_class)->sink_event(trans, event);
}

static gboolean gst_laser_peak_transform_meta(GstBaseTransform *trans, GstBuffer *outbuf,
                                              GstMeta *meta, GstBuffer *inbuf) {
  /* The polar valid-row ranges describe the image, not the profile: do not copy them. */
  if (gst_meta_info_is_custom(meta->info) &&
      gst_custom_meta_has_name(reinterpret_cast<GstCustomMeta *>(meta), kPolarValidMeta))
    return FALSE;
  return GST_BASE_TRANSFORM_CLASS(parent_class)->transform_meta(trans, outbuf, meta, inbuf);
}

static GstFlowReturn gst_laser_peak_prepare_output_buffer(GstBaseTransform *trans,
                                                          GstBuffer *input, GstBuffer **output) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  const size_t bytes = self->state.profile.buffer_size();
  if (!self->state.configured || bytes == 0) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("laserpeak: data before caps"), (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  *output = gst_buffer_new_allocate(nullptr, bytes, nullptr);
  if (!*output) return GST_FLOW_ERROR;
  /* PTS, DTS, duration, offsets, flags and copyable metas of the frame. */
  if (!GST_BASE_TRANSFORM_GET_CLASS(trans)->copy_metadata(trans, input, *output)) {
    gst_buffer_unref(*output);
    *output = nullptr;
    return GST_FLOW_ERROR;
  }
  return GST_FLOW_OK;
}

template <class Pixel>
static laserpeak::ImageView<Pixel> packed_view(const std::vector<uint8_t> &bytes, int width,
                                               int height) {
  return {reinterpret_cast<const Pixel *>(bytes.data()), width, height, size_t(width)};
}

template <class Pixel>
static void copy_packed(const laserpeak::ImageView<Pixel> &from, std::vector<uint8_t> *to) {
  const size_t row_bytes = size_t(from.width) * sizeof(Pixel);
  to->resize(row_bytes * size_t(from.height));
  for (int y = 0; y < from.height; ++y)
    std::memcpy(to->data() + size_t(y) * row_bytes, from.row(y), row_bytes);
}

static void post_background_message(GstLaserPeak *self, GstBuffer *buffer, const char *reason) {
  GstStructure *s = gst_structure_new("laserpeak-background", "reason", G_TYPE_STRING, reason,
                                      "pts", G_TYPE_UINT64, guint64(GST_BUFFER_PTS(buffer)),
                                      nullptr);
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

/* Background subtraction and blur; returns the image to search, or sets *drop. */
template <class Pixel>
static laserpeak::ImageView<Pixel> prepare_image(GstLaserPeak *self,
                                                 const laserpeak::ImageView<Pixel> &frame,
                                                 const Settings &settings, bool capture,
                                                 GstBuffer *buffer, bool *drop) {
  State &st = self->state;
  const int w = frame.width, h = frame.height;
  laserpeak::ImageView<Pixel> view = frame;
  *drop = false;
  if (settings.background != st.last_mode) {
    st.have_last_off = false;
    st.have_last_sum = false;
    st.frame_count = 0;
    st.last_mode = settings.background;
  }
  auto subtract = [&](const std::vector<uint8_t> &reference) {
    st.subtracted.resize(size_t(w) * size_t(h) * sizeof(Pixel));
    Pixel *out = reinterpret_cast<Pixel *>(st.subtracted.data());
    laserpeak::subtract_background(frame, packed_view<Pixel>(reference, w, h), out);
    view = packed_view<Pixel>(st.subtracted, w, h);
  };
  if (settings.background == BackgroundMode::Reference) {
    if (capture || !st.have_reference) {
      copy_packed(frame, &st.reference);
      st.have_reference = true;
      post_background_message(self, buffer, capture ? "capture-background" : "first-frame");
      GST_INFO_OBJECT(self, "background reference captured (%s)",
                      capture ? "capture-background" : "first frame");
    }
    subtract(st.reference);
  } else if (settings.background == BackgroundMode::Alternate) {
    const uint64_t sum = laserpeak::frame_sum(frame);
    bool off;
    switch (settings.laser_off) {
      case LaserOffRule::Even: off = st.frame_count % 2 == 0; break;
      case LaserOffRule::Odd: off = st.frame_count % 2 == 1; break;
      case LaserOffRule::Auto:
      default: off = !st.have_last_sum || sum <= st.last_sum; break;
    }
    st.last_sum = sum;
    st.have_last_sum = true;
    st.frame_count++;
    if (off) {
      copy_packed(frame, &st.last_off);
      st.have_last_off = true;
      *drop = true;
      return view;
    }
    if (!st.have_last_off) { /* laser-on before any laser-off frame: nothing to subtract */
      *drop = true;
      return view;
    }
    subtract(st.last_off);
  }
  if (settings.blur_sigma > 0) {
    if (!st.kernel || st.kernel_sigma != settings.blur_sigma) {
      st.kernel.emplace(settings.blur_sigma);
      st.kernel_sigma = settings.blur_sigma;
    }
    st.blurred.resize(size_t(w) * size_t(h) * sizeof(Pixel));
    Pixel *out = reinterpret_cast<Pixel *>(st.blurred.data());
    if constexpr (sizeof(Pixel) == 1)
      laserpeak::blur_along_axis(view, settings.detector.axis, *st.kernel, out, &st.blur_scratch8);
    else
      laserpeak::blur_along_axis(view, settings.detector.axis, *st.kernel, out, &st.blur_scratch16);
    view = packed_view<Pixel>(st.blurred, w, h);
  }
  return view;
}

/* polarmap's band (rows 0 .. rows - 1) cuts a stripe that reaches its edge: those samples are
 * NaN (cut_at_band_edges()); the user is told once per stream which property moves the edge,
 * and once when a frame holds no stripe at all (the ring lies wholly outside the band). */
static void check_band_edges(GstLaserPeak *self, ProfileSample *samples, int count, int rows,
                             const ColumnRange *ranges) {
  State &st = self->state;
  const laserpeak::BandEdgeCuts cuts = laserpeak::cut_at_band_edges(samples, count, rows, ranges);
  const PolarGrid &g = *st.profile.polar;
  const int enough = std::max(3, count / 200); /* a ring, not a stray sample */
  if (cuts.high >= enough && !st.warned_high) {
    st.warned_high = true;
    GST_ELEMENT_WARNING(self, STREAM, FAILED,
                        ("laserpeak: the laser ring reaches the outer edge of the polar band "
                         "(row %d, radius %.1f px) in %d of %d angles: those samples are NaN; "
                         "widen the band outward with polarmap's pipe-diameter-min (smaller) or "
                         "radius-max (larger)",
                         rows - 1, g.radius_at(rows - 1), cuts.high, count),
                        (nullptr));
  }
  if (cuts.low >= enough && !st.warned_low) {
    st.warned_low = true;
    GST_ELEMENT_WARNING(self, STREAM, FAILED,
                        ("laserpeak: the laser ring reaches the inner edge of the polar band "
                         "(row 0, radius %.1f px) in %d of %d angles: those samples are NaN; "
                         "widen the band inward with polarmap's pipe-diameter-max (larger) or "
                         "radius-min (smaller)",
                         g.radius_at(0), cuts.low, count),
                        (nullptr));
  }
  if (cuts.measured == 0 && !st.warned_empty) {
    st.warned_empty = true;
    GST_ELEMENT_WARNING(self, STREAM, FAILED,
                        ("laserpeak: no laser stripe in the polar band (radius %.1f .. %.1f px): if "
                         "the pipe is outside polarmap's pipe-diameter-min .. pipe-diameter-max "
                         "(radius-min .. radius-max), widen them",
                         g.radius_at(0), g.radius_at(rows - 1)),
                        (nullptr));
  }
}

template <class Pixel>
static GstFlowReturn process(GstLaserPeak *self, GstVideoFrame *frame, const Settings &settings,
                             bool capture, GstBuffer *inbuf, GstBuffer *outbuf) {
  State &st = self->state;
  const int stride_bytes = GST_VIDEO_FRAME_PLANE_STRIDE(frame, 0);
  if (stride_bytes <= 0 || stride_bytes % int(sizeof(Pixel)) != 0) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("laserpeak: row stride of %d bytes is not a whole number of pixels",
                       stride_bytes),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  laserpeak::ImageView<Pixel> image{
      static_cast<const Pixel *>(GST_VIDEO_FRAME_PLANE_DATA(frame, 0)),
      GST_VIDEO_FRAME_WIDTH(frame), GST_VIDEO_FRAME_HEIGHT(frame),
      size_t(stride_bytes) / sizeof(Pixel)};
  bool drop = false;
  const laserpeak::ImageView<Pixel> view =
      prepare_image(self, image, settings, capture, inbuf, &drop);
  if (drop) return GST_BASE_TRANSFORM_FLOW_DROPPED;

  const ColumnRange *ranges = nullptr;
  if (settings.detector.axis == Axis::Columns) {
    if (GBytes *bytes = find_polar_valid_ranges(inbuf)) {
      gsize size = 0;
      const void *data = g_bytes_get_data(bytes, &size);
      if (size == size_t(image.width) * sizeof(ColumnRange))
        ranges = static_cast<const ColumnRange *>(data);
      else
        GST_WARNING_OBJECT(self, "ignoring a polar valid-range meta of %zu bytes for %d columns",
                           size_t(size), image.width);
    }
  }

  ProfileView out(outbuf, GST_MAP_WRITE);
  if (!out.valid() || out.size() != size_t(st.profile.samples)) {
    GST_ELEMENT_ERROR(self, CORE, FAILED, ("laserpeak: cannot map the output profile"),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  DetectorSettings detector = settings.detector;
  detector.wrap = st.full_circle;
  const uint32_t threshold = st.detector.detect(view, detector, ranges, out.data());
  if (st.polar && st.profile.polar) check_band_edges(self, out.data(), int(out.size()), image.height, ranges);
  GST_OBJECT_LOCK(self);
  self->last_threshold = threshold;
  GST_OBJECT_UNLOCK(self);
  GST_LOG_OBJECT(self, "frame %" GST_TIME_FORMAT ": threshold %u DN",
                 GST_TIME_ARGS(GST_BUFFER_PTS(inbuf)), threshold);
  return GST_FLOW_OK;
}

static GstFlowReturn gst_laser_peak_transform(GstBaseTransform *trans, GstBuffer *inbuf,
                                              GstBuffer *outbuf) {
  GstLaserPeak *self = GST_LASER_PEAK(trans);
  State &st = self->state;
  GST_OBJECT_LOCK(self);
  Settings settings;
  settings.detector = self->settings.detector;
  settings.blur_sigma = self->settings.blur_sigma;
  settings.background = self->settings.background;
  settings.laser_off = self->settings.laser_off;
  const bool capture = self->capture_requested;
  self->capture_requested = false;
  GST_OBJECT_UNLOCK(self);
  /* The axis is fixed at negotiation (it decides the caps). */
  settings.detector.axis = st.profile.geometry == ProfileGeometry::Rows ? Axis::Rows : Axis::Columns;

  GstVideoFrame frame;
  if (!gst_video_frame_map(&frame, &st.video, inbuf, GST_MAP_READ)) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("laserpeak: input buffer of %zu bytes is smaller than the %dx%d %s "
                       "frame its caps describe (%zu bytes)",
                       gst_buffer_get_size(inbuf), GST_VIDEO_INFO_WIDTH(&st.video),
                       GST_VIDEO_INFO_HEIGHT(&st.video), st.sixteen_bit ? "GRAY16_LE" : "GRAY8",
                       size_t(GST_VIDEO_INFO_SIZE(&st.video))),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  const GstFlowReturn ret =
      st.sixteen_bit ? process<uint16_t>(self, &frame, settings, capture, inbuf, outbuf)
                     : process<uint8_t>(self, &frame, settings, capture, inbuf, outbuf);
  gst_video_frame_unmap(&frame);
  return ret;
}

static void gst_laser_peak_capture_background(GstLaserPeak *self) {
  GST_OBJECT_LOCK(self);
  self->capture_requested = true;
  GST_OBJECT_UNLOCK(self);
}

/* ------------------------------------------------------------------------------------------ */

static void gst_laser_peak_set_property(GObject *object, guint prop_id, const GValue *value,
                                        GParamSpec *pspec) {
  GstLaserPeak *self = GST_LASER_PEAK(object);
  GST_OBJECT_LOCK(self);
  Settings &s = self->settings;
  DetectorSettings &d = s.detector;
  switch (prop_id) {
    case PROP_AXIS: d.axis = Axis(g_value_get_enum(value)); break;
    case PROP_METHOD: d.method = Method(g_value_get_enum(value)); break;
    case PROP_HALF_WINDOW: d.half_window = g_value_get_int(value); break;
    case PROP_BLUR_SIGMA: s.blur_sigma = g_value_get_double(value); break;
    case PROP_THRESHOLD: d.threshold = g_value_get_double(value); break;
    case PROP_THRESHOLD_K: d.threshold_k = g_value_get_double(value); break;
    case PROP_MIN_WIDTH: d.min_width = g_value_get_double(value); break;
    case PROP_MAX_WIDTH: d.max_width = g_value_get_double(value); break;
    case PROP_PEAK: d.policy = PeakPolicy(g_value_get_enum(value)); break;
    case PROP_MAX_GAP: d.max_gap = g_value_get_int(value); break;
    case PROP_MIN_RELATIVE_STRENGTH: d.min_relative_strength = g_value_get_double(value); break;
    case PROP_PLATEAU_WINDOW: d.plateau_window = g_value_get_int(value); break;
    case PROP_STRENGTH_FLOOR: d.strength_floor = g_value_get_double(value); break;
    case PROP_PART_EDGES: d.part_edges = g_value_get_boolean(value); break;
    case PROP_SATURATION: d.saturation = g_value_get_int(value); break;
    case PROP_BACKGROUND: s.background = BackgroundMode(g_value_get_enum(value)); break;
    case PROP_BACKGROUND_FILE: s.background_file = string_from_value(value); break;
    case PROP_LASER_OFF_FRAMES: s.laser_off = LaserOffRule(g_value_get_enum(value)); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
  if (prop_id == PROP_AXIS) gst_base_transform_reconfigure_src(GST_BASE_TRANSFORM(self));
}

static void gst_laser_peak_get_property(GObject *object, guint prop_id, GValue *value,
                                        GParamSpec *pspec) {
  GstLaserPeak *self = GST_LASER_PEAK(object);
  GST_OBJECT_LOCK(self);
  const Settings &s = self->settings;
  const DetectorSettings &d = s.detector;
  switch (prop_id) {
    case PROP_AXIS: g_value_set_enum(value, int(d.axis)); break;
    case PROP_METHOD: g_value_set_enum(value, int(d.method)); break;
    case PROP_HALF_WINDOW: g_value_set_int(value, d.half_window); break;
    case PROP_BLUR_SIGMA: g_value_set_double(value, s.blur_sigma); break;
    case PROP_THRESHOLD: g_value_set_double(value, d.threshold); break;
    case PROP_THRESHOLD_K: g_value_set_double(value, d.threshold_k); break;
    case PROP_MIN_WIDTH: g_value_set_double(value, d.min_width); break;
    case PROP_MAX_WIDTH: g_value_set_double(value, d.max_width); break;
    case PROP_PEAK: g_value_set_enum(value, int(d.policy)); break;
    case PROP_MAX_GAP: g_value_set_int(value, d.max_gap); break;
    case PROP_MIN_RELATIVE_STRENGTH: g_value_set_double(value, d.min_relative_strength); break;
    case PROP_PLATEAU_WINDOW: g_value_set_int(value, d.plateau_window); break;
    case PROP_STRENGTH_FLOOR: g_value_set_double(value, d.strength_floor); break;
    case PROP_PART_EDGES: g_value_set_boolean(value, d.part_edges); break;
    case PROP_SATURATION: g_value_set_int(value, d.saturation); break;
    case PROP_BACKGROUND: g_value_set_enum(value, int(s.background)); break;
    case PROP_BACKGROUND_FILE:
      g_value_set_string(value, s.background_file.empty() ? nullptr : s.background_file.c_str());
      break;
    case PROP_LASER_OFF_FRAMES: g_value_set_enum(value, int(s.laser_off)); break;
    case PROP_LAST_THRESHOLD: g_value_set_uint(value, self->last_threshold); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_laser_peak_finalize(GObject *object) {
  GstLaserPeak *self = GST_LASER_PEAK(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_laser_peak_init(GstLaserPeak *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  self->capture_requested = false;
  self->last_threshold = 0;
  watch_caps_refusals(GST_BASE_TRANSFORM_SINK_PAD(self), sink_caps_refusal);
}

static void gst_laser_peak_class_init(GstLaserPeakClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass *transform_class = GST_BASE_TRANSFORM_CLASS(klass);

  gobject_class->set_property = gst_laser_peak_set_property;
  gobject_class->get_property = gst_laser_peak_get_property;
  gobject_class->finalize = gst_laser_peak_finalize;

  const DetectorSettings defaults = element_detector_defaults();
  g_object_class_install_property(
      gobject_class, PROP_AXIS,
      g_param_spec_enum("axis", "Search axis",
                        "Search along each column (one sample per column or polar angle) or "
                        "along each row (one sample per row).",
                        laser_peak_axis_get_type(), int(defaults.axis), kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_METHOD,
      g_param_spec_enum("method", "Method", "Sub-pixel estimator of the stripe centre.",
                        laser_peak_method_get_type(), int(defaults.method),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_HALF_WINDOW,
      g_param_spec_int("half-window", "Half window",
                       "Samples (px) each side of the maximum for window-centroid and the "
                       "local background.",
                       1, 1000, defaults.half_window, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_BLUR_SIGMA,
      g_param_spec_double("blur-sigma", "Blur sigma",
                          "Standard deviation (px) of a Gaussian prefilter along the search "
                          "axis, 0 = off.",
                          0.0, 20.0, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_THRESHOLD,
      g_param_spec_double("threshold", "Threshold",
                          "Detection level (DN) after background subtraction, -1 = automatic "
                          "from the frame's noise.",
                          -1.0, 65535.0, defaults.threshold, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_THRESHOLD_K,
      g_param_spec_double("threshold-k", "Threshold k",
                          "Multiple of the frame's noise sigma that the automatic threshold "
                          "adds to its median.",
                          0.0, 1000.0, defaults.threshold_k, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MIN_WIDTH,
      g_param_spec_double("min-width", "Minimum width",
                          "Stripes narrower than this FWHM (px) are rejected, 0 = no limit.",
                          0.0, 65535.0, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MAX_WIDTH,
      g_param_spec_double("max-width", "Maximum width",
                          "Stripes wider than this FWHM (px) are rejected, 0 = no limit.",
                          0.0, 65535.0, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_PEAK,
      g_param_spec_enum("peak", "Peak policy",
                        "Which stripe to take when several compete in one line.",
                        laser_peak_policy_get_type(), int(defaults.policy),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MAX_GAP,
      g_param_spec_int("max-gap", "Maximum gap",
                       "Longest run of missing samples filled by linear interpolation, 0 = "
                       "never.",
                       0, laserpeak::kMaxLineLength, 0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MIN_RELATIVE_STRENGTH,
      g_param_spec_double("min-relative-strength", "Minimum relative strength",
                          "A lit segment ends where its light falls below this fraction of its "
                          "plateau, 0 = off.",
                          0.0, 1.0, defaults.min_relative_strength, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_PLATEAU_WINDOW,
      g_param_spec_int("plateau-window", "Plateau window",
                       "Samples nearest a segment's end whose median strength is its plateau.",
                       1, laserpeak::kMaxLineLength, defaults.plateau_window, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_STRENGTH_FLOOR,
      g_param_spec_double("strength-floor", "Strength floor",
                          "Samples below this fraction of the profile's 75th-percentile strength "
                          "are no stripe, 0 = off.",
                          0.0, 1.0, defaults.strength_floor, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_PART_EDGES,
      g_param_spec_boolean("part-edges", "Part edges",
                           "Split segments at light dips; runs wider than 1.5x the FWHM are merged "
                           "(NaN), surfaces end at corners.",
                           defaults.part_edges, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_SATURATION,
      g_param_spec_int("saturation", "Saturation level",
                       "Level (DN) at and above which a sample is saturated, 0 = the "
                       "format's full scale.",
                       0, 65535, 0, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_BACKGROUND,
      g_param_spec_enum("background", "Background",
                        "Laser-off frame subtracted before the search, against ambient light.",
                        laser_peak_background_get_type(), int(BackgroundMode::None),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_BACKGROUND_FILE,
      g_param_spec_string("background-file", "Background file",
                          "Single-channel PNG of the stream's size and depth used as the "
                          "laser-off reference.",
                          nullptr, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_LASER_OFF_FRAMES,
      g_param_spec_enum("laser-off-frames", "Laser-off frames",
                        "How background=alternate tells a laser-off frame.",
                        laser_peak_laser_off_get_type(), int(LaserOffRule::Auto),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_LAST_THRESHOLD,
      g_param_spec_uint("last-threshold", "Last threshold",
                        "Threshold (DN) applied to the last frame.",
                        0, 65535, 0, kParamReadable));

  /**
   * GstLaserPeak::capture-background:
   *
   * Action signal: the next frame becomes the laser-off reference of background=reference.
   */
  laser_peak_signals[SIGNAL_CAPTURE_BACKGROUND] = g_signal_new_class_handler(
      "capture-background", G_TYPE_FROM_CLASS(klass),
      GSignalFlags(G_SIGNAL_RUN_LAST | G_SIGNAL_ACTION),
      G_CALLBACK(gst_laser_peak_capture_background), nullptr, nullptr, nullptr, G_TYPE_NONE, 0);

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "Laser stripe peak detector", "Filter/Analyzer/Video",
      "Sub-pixel laser stripe detection per image column, row or polar angle (weighted "
      "average, window centroid, Gaussian, parabolic, Blais-Rioux) with background "
      "subtraction, gap interpolation, strength and width per sample",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(laser_peak_axis_get_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(laser_peak_method_get_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(laser_peak_policy_get_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(laser_peak_background_get_type(), GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(laser_peak_laser_off_get_type(), GstPluginAPIFlags(0));

  transform_class->passthrough_on_same_caps = FALSE;
  transform_class->transform_caps = GST_DEBUG_FUNCPTR(gst_laser_peak_transform_caps);
  transform_class->accept_caps = GST_DEBUG_FUNCPTR(gst_laser_peak_accept_caps);
  transform_class->set_caps = GST_DEBUG_FUNCPTR(gst_laser_peak_set_caps);
  transform_class->start = GST_DEBUG_FUNCPTR(gst_laser_peak_start);
  transform_class->stop = GST_DEBUG_FUNCPTR(gst_laser_peak_stop);
  transform_class->sink_event = GST_DEBUG_FUNCPTR(gst_laser_peak_sink_event);
  transform_class->transform_meta = GST_DEBUG_FUNCPTR(gst_laser_peak_transform_meta);
  transform_class->prepare_output_buffer =
      GST_DEBUG_FUNCPTR(gst_laser_peak_prepare_output_buffer);
  transform_class->transform = GST_DEBUG_FUNCPTR(gst_laser_peak_transform);

  GST_DEBUG_CATEGORY_INIT(gst_laser_peak_debug, "laserpeak", 0, "laser stripe peak detector");
}
