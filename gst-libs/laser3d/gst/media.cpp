// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "media.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace laser3d {

namespace {

void set_why(std::string *why, std::string text) {
  if (why) *why = std::move(text);
}

/* Caps written by hand in a launch line often say 320 where a double is meant: accept ints. */
bool get_number(const GstStructure *s, const char *field, double *out) {
  const GValue *v = gst_structure_get_value(s, field);
  if (!v) return false;
  if (G_VALUE_HOLDS_DOUBLE(v)) {
    *out = g_value_get_double(v);
  } else if (G_VALUE_HOLDS_INT(v)) {
    *out = g_value_get_int(v);
  } else {
    return false;
  }
  return std::isfinite(*out);
}

bool check_version(const GstStructure *s, const char *media, std::string *why) {
  int version = 0;
  if (!gst_structure_get_int(s, "version", &version)) {
    set_why(why, std::string(media) + ": missing version field");
    return false;
  }
  if (version != kFormatVersion) {
    set_why(why, std::string(media) + ": version " + std::to_string(version) +
                     " is not supported (this build reads version " +
                     std::to_string(kFormatVersion) + ")");
    return false;
  }
  return true;
}

void read_framerate(const GstStructure *s, int *n, int *d) {
  if (!gst_structure_get_fraction(s, "framerate", n, d)) {
    *n = 0;
    *d = 1;
  }
}

GstBuffer *new_nan_buffer(size_t count, size_t record_bytes, size_t floats_per_nan) {
  GstBuffer *buffer = gst_buffer_new_allocate(nullptr, count * record_bytes, nullptr);
  GstMapInfo map;
  if (!gst_buffer_map(buffer, &map, GST_MAP_WRITE)) {
    gst_buffer_unref(buffer);
    return nullptr;
  }
  std::memset(map.data, 0, map.size);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < count; ++i)
    for (size_t f = 0; f < floats_per_nan; ++f)
      std::memcpy(map.data + i * record_bytes + f * sizeof(float), &nan, sizeof(float));
  gst_buffer_unmap(buffer, &map);
  return buffer;
}

}  // namespace

const char *to_string(CloudFrame f) { return f == CloudFrame::Scan ? "scan" : "camera"; }

bool is_caps_field(const char *media_type, const std::string &field) {
  /* every name ProfileInfo::to_caps() / CloudInfo::to_caps() below can set (tests/unit/
   * test_media.cpp checks the lists against them) */
  static const char *const kProfileFields[] = {
      "version", "samples", "geometry", "width", "height", "undistorted", "framerate",
      "center-x", "center-y", "radius-start", "radius-step", "angle-start", "angle-step",
      "fx", "fy", "cx", "cy", "rectify-phi", "rectify-omega"};
  static const char *const kCloudFields[] = {"version", "organized", "frame", "points",
                                             "framerate"};
  auto in = [&field](const auto &names) {
    for (const char *name : names)
      if (field == name) return true;
    return false;
  };
  if (std::strcmp(media_type, kProfileMediaType) == 0) return in(kProfileFields);
  if (std::strcmp(media_type, kCloudMediaType) == 0) return in(kCloudFields);
  return false;
}

void set_polar_fields(GstStructure *s, const PolarImageInfo &info) {
  const PolarGrid &g = info.grid;
  gst_structure_set(s, "polar-center-x", G_TYPE_DOUBLE, g.center_x, "polar-center-y",
                    G_TYPE_DOUBLE, g.center_y, "polar-radius-start", G_TYPE_DOUBLE,
                    g.radius_start, "polar-radius-step", G_TYPE_DOUBLE, g.radius_step,
                    "polar-angle-start", G_TYPE_DOUBLE, g.angle_start_deg, "polar-angle-step",
                    G_TYPE_DOUBLE, g.angle_step_deg, "polar-undistorted", G_TYPE_BOOLEAN,
                    gboolean(info.undistorted), "polar-rectify-phi", G_TYPE_DOUBLE,
                    info.rectify_phi_deg, "polar-rectify-omega", G_TYPE_DOUBLE,
                    info.rectify_omega_deg, nullptr);
  if (info.intrinsics) {
    gst_structure_set(s, "polar-fx", G_TYPE_DOUBLE, info.intrinsics->fx, "polar-fy",
                      G_TYPE_DOUBLE, info.intrinsics->fy, "polar-cx", G_TYPE_DOUBLE,
                      info.intrinsics->cx, "polar-cy", G_TYPE_DOUBLE, info.intrinsics->cy,
                      nullptr);
  }
}

std::optional<PolarImageInfo> get_polar_fields(const GstStructure *s, std::string *why) {
  if (!gst_structure_has_field(s, "polar-center-x")) {
    set_why(why, "no polar-* fields (not the output of polarmap)");
    return std::nullopt;
  }
  PolarImageInfo info;
  PolarGrid &g = info.grid;
  if (!get_number(s, "polar-center-x", &g.center_x) ||
      !get_number(s, "polar-center-y", &g.center_y) ||
      !get_number(s, "polar-radius-start", &g.radius_start) ||
      !get_number(s, "polar-radius-step", &g.radius_step) ||
      !get_number(s, "polar-angle-start", &g.angle_start_deg) ||
      !get_number(s, "polar-angle-step", &g.angle_step_deg) || !(g.radius_step > 0) ||
      g.angle_step_deg == 0) {
    set_why(why, "malformed polar-* caps fields");
    return std::nullopt;
  }
  gboolean undistorted = FALSE;
  gst_structure_get_boolean(s, "polar-undistorted", &undistorted);
  info.undistorted = undistorted;
  Intrinsics k;
  if (get_number(s, "polar-fx", &k.fx) && get_number(s, "polar-fy", &k.fy) &&
      get_number(s, "polar-cx", &k.cx) && get_number(s, "polar-cy", &k.cy))
    info.intrinsics = k;
  get_number(s, "polar-rectify-phi", &info.rectify_phi_deg);
  get_number(s, "polar-rectify-omega", &info.rectify_omega_deg);
  return info;
}

GstCaps *ProfileInfo::to_caps() const {
  GstStructure *s = gst_structure_new(kProfileMediaType, "version", G_TYPE_INT, kFormatVersion,
                                      "samples", G_TYPE_INT, samples, "geometry", G_TYPE_STRING,
                                      to_string(geometry), "width", G_TYPE_INT, image_width,
                                      "height", G_TYPE_INT, image_height, "undistorted",
                                      G_TYPE_BOOLEAN, gboolean(undistorted), nullptr);
  if (fps_n > 0) gst_structure_set(s, "framerate", GST_TYPE_FRACTION, fps_n, fps_d, nullptr);
  if (polar) {
    gst_structure_set(s, "center-x", G_TYPE_DOUBLE, polar->center_x, "center-y", G_TYPE_DOUBLE,
                      polar->center_y, "radius-start", G_TYPE_DOUBLE, polar->radius_start,
                      "radius-step", G_TYPE_DOUBLE, polar->radius_step, "angle-start",
                      G_TYPE_DOUBLE, polar->angle_start_deg, "angle-step", G_TYPE_DOUBLE,
                      polar->angle_step_deg, nullptr);
  }
  if (intrinsics) {
    gst_structure_set(s, "fx", G_TYPE_DOUBLE, intrinsics->fx, "fy", G_TYPE_DOUBLE, intrinsics->fy,
                      "cx", G_TYPE_DOUBLE, intrinsics->cx, "cy", G_TYPE_DOUBLE, intrinsics->cy,
                      nullptr);
  }
  if (rectify_phi_deg != 0.0 || rectify_omega_deg != 0.0) {
    gst_structure_set(s, "rectify-phi", G_TYPE_DOUBLE, rectify_phi_deg, "rectify-omega",
                      G_TYPE_DOUBLE, rectify_omega_deg, nullptr);
  }
  return gst_caps_new_full(s, nullptr);
}

std::optional<ProfileInfo> ProfileInfo::from_caps(const GstCaps *caps, std::string *why) {
  if (!caps || gst_caps_get_size(caps) != 1 || !gst_caps_is_fixed(caps)) {
    set_why(why, "profile caps must be fixed");
    return std::nullopt;
  }
  const GstStructure *s = gst_caps_get_structure(caps, 0);
  if (!gst_structure_has_name(s, kProfileMediaType)) {
    set_why(why, std::string("expected ") + kProfileMediaType + ", got " +
                     gst_structure_get_name(s));
    return std::nullopt;
  }
  if (!check_version(s, kProfileMediaType, why)) return std::nullopt;
  ProfileInfo info;
  if (!gst_structure_get_int(s, "samples", &info.samples) || info.samples < 1 ||
      info.samples > kMaxRecords) {
    set_why(why, "profile caps: samples must be an int in [1, 4194304]");
    return std::nullopt;
  }
  auto geometry = profile_geometry_from_string(gst_structure_get_string(s, "geometry"));
  if (!geometry) {
    set_why(why, "profile caps: geometry must be polar, rows or columns");
    return std::nullopt;
  }
  info.geometry = *geometry;
  if (!gst_structure_get_int(s, "width", &info.image_width) ||
      !gst_structure_get_int(s, "height", &info.image_height) || info.image_width < 1 ||
      info.image_height < 1 || info.image_width > kMaxImageSide ||
      info.image_height > kMaxImageSide) {
    set_why(why, "profile caps: width and height (of the analysed image) must be ints in [1, " +
                     std::to_string(kMaxImageSide) + "]");
    return std::nullopt;
  }
  read_framerate(s, &info.fps_n, &info.fps_d);
  gboolean undistorted = FALSE;
  gst_structure_get_boolean(s, "undistorted", &undistorted);
  info.undistorted = undistorted;
  if (info.geometry == ProfileGeometry::Polar) {
    PolarGrid g;
    if (!get_number(s, "center-x", &g.center_x) || !get_number(s, "center-y", &g.center_y) ||
        !get_number(s, "radius-start", &g.radius_start) ||
        !get_number(s, "radius-step", &g.radius_step) ||
        !get_number(s, "angle-start", &g.angle_start_deg) ||
        !get_number(s, "angle-step", &g.angle_step_deg)) {
      set_why(why,
              "polar profile caps need center-x, center-y, radius-start, radius-step, "
              "angle-start and angle-step");
      return std::nullopt;
    }
    if (!(g.radius_step > 0) || g.angle_step_deg == 0) {
      set_why(why, "polar profile caps: radius-step must be > 0 and angle-step != 0");
      return std::nullopt;
    }
    info.polar = g;
  }
  Intrinsics k;
  const int found = get_number(s, "fx", &k.fx) + get_number(s, "fy", &k.fy) +
                    get_number(s, "cx", &k.cx) + get_number(s, "cy", &k.cy);
  if (found == 4) {
    if (!(k.fx > 0) || !(k.fy > 0)) {
      set_why(why, "profile caps: fx and fy must be positive");
      return std::nullopt;
    }
    info.intrinsics = k;
  } else if (found != 0) {
    set_why(why, "profile caps: fx, fy, cx, cy must be given together");
    return std::nullopt;
  }
  get_number(s, "rectify-phi", &info.rectify_phi_deg);
  get_number(s, "rectify-omega", &info.rectify_omega_deg);
  return info;
}

GstCaps *CloudInfo::to_caps() const {
  GstStructure *s = gst_structure_new(kCloudMediaType, "version", G_TYPE_INT, kFormatVersion,
                                      "organized", G_TYPE_BOOLEAN, gboolean(organized), "frame",
                                      G_TYPE_STRING, to_string(frame), nullptr);
  if (organized) gst_structure_set(s, "points", G_TYPE_INT, points, nullptr);
  if (fps_n > 0) gst_structure_set(s, "framerate", GST_TYPE_FRACTION, fps_n, fps_d, nullptr);
  return gst_caps_new_full(s, nullptr);
}

std::optional<CloudInfo> CloudInfo::from_caps(const GstCaps *caps, std::string *why) {
  if (!caps || gst_caps_get_size(caps) != 1 || !gst_caps_is_fixed(caps)) {
    set_why(why, "point-cloud caps must be fixed");
    return std::nullopt;
  }
  const GstStructure *s = gst_caps_get_structure(caps, 0);
  if (!gst_structure_has_name(s, kCloudMediaType)) {
    set_why(why, std::string("expected ") + kCloudMediaType + ", got " +
                     gst_structure_get_name(s));
    return std::nullopt;
  }
  if (!check_version(s, kCloudMediaType, why)) return std::nullopt;
  CloudInfo info;
  gboolean organized = FALSE;
  gst_structure_get_boolean(s, "organized", &organized);
  info.organized = organized;
  if (info.organized) {
    if (!gst_structure_get_int(s, "points", &info.points) || info.points < 0 ||
        info.points > kMaxRecords) {
      set_why(why, "organized point-cloud caps need points = (int) [0, 4194304]");
      return std::nullopt;
    }
  }
  const char *frame = gst_structure_get_string(s, "frame");
  if (frame && !std::strcmp(frame, "scan")) {
    info.frame = CloudFrame::Scan;
  } else if (frame && std::strcmp(frame, "camera")) {
    set_why(why, std::string("point-cloud caps: frame must be camera or scan, got ") + frame);
    return std::nullopt;
  }
  read_framerate(s, &info.fps_n, &info.fps_d);
  return info;
}

bool CloudInfo::accepts_size(size_t bytes, std::string *why) const {
  if (bytes % sizeof(CloudPoint) != 0) {
    set_why(why, "buffer of " + std::to_string(bytes) + " bytes is not a whole number of " +
                     std::to_string(sizeof(CloudPoint)) + "-byte points");
    return false;
  }
  const size_t n = bytes / sizeof(CloudPoint);
  if (organized && n != size_t(points)) {
    set_why(why, "organized cloud buffer has " + std::to_string(n) + " points, caps say " +
                     std::to_string(points));
    return false;
  }
  if (n > size_t(kMaxRecords)) {
    set_why(why, "cloud buffer of " + std::to_string(n) + " points exceeds the limit");
    return false;
  }
  return true;
}

GstBuffer *new_profile_buffer(int samples) {
  /* position NaN; strength, width, flags 0 */
  GstBuffer *b = new_nan_buffer(size_t(samples), sizeof(ProfileSample), 1);
  return b;
}

GstBuffer *new_cloud_buffer(int points) {
  return new_nan_buffer(size_t(points), sizeof(CloudPoint), 3);
}

GstCaps *profile_to_cloud_transform_caps(GstPadDirection direction, GstCaps *caps, GstCaps *filter,
                                         const char *cloud_frame, const char *const *geometries) {
  GstCaps *result = gst_caps_new_empty();
  for (guint i = 0; i < gst_caps_get_size(caps); ++i) {
    const GstStructure *in = gst_caps_get_structure(caps, i);
    GstStructure *out;
    if (direction == GST_PAD_SINK) {
      out = gst_structure_new(kCloudMediaType, "version", G_TYPE_INT, kFormatVersion, "organized",
                              G_TYPE_BOOLEAN, TRUE, "frame", G_TYPE_STRING, cloud_frame, nullptr);
      if (const GValue *samples = gst_structure_get_value(in, "samples"))
        gst_structure_set_value(out, "points", samples);
    } else {
      out = gst_structure_new(kProfileMediaType, "version", G_TYPE_INT, kFormatVersion, nullptr);
      if (geometries && geometries[0]) {
        GValue list = G_VALUE_INIT, item = G_VALUE_INIT;
        gst_value_list_init(&list, 3);
        g_value_init(&item, G_TYPE_STRING);
        for (const char *const *g = geometries; *g; ++g) {
          g_value_set_string(&item, *g);
          gst_value_list_append_value(&list, &item);
        }
        g_value_unset(&item);
        gst_structure_take_value(out, "geometry", &list);
      }
      if (const GValue *points = gst_structure_get_value(in, "points"))
        gst_structure_set_value(out, "samples", points);
      else
        gst_structure_set(out, "samples", GST_TYPE_INT_RANGE, 1, kMaxRecords, nullptr);
    }
    if (const GValue *rate = gst_structure_get_value(in, "framerate"))
      gst_structure_set_value(out, "framerate", rate);
    result = gst_caps_merge_structure(result, out);
  }
  if (filter) {
    GstCaps *intersected = gst_caps_intersect_full(filter, result, GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref(result);
    result = intersected;
  }
  return result;
}

}  // namespace laser3d
