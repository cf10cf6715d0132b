// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the two media types every element exchanges.
 *
 * application/x-laser-profile: one stripe detection per image column/row (or per polar angle).
 * application/x-point-cloud:   metric points in millimetres.
 *
 * The byte layout, units, NaN convention and versioning are specified in docs/formats.md;
 * this header is the only place that knows them. Records are little-endian on the wire and in
 * buffers (every supported target is little-endian; a static_assert guards that).
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/core/profile_geometry.h>
#include <laser3d/core/records.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace laser3d {

static_assert(G_BYTE_ORDER == G_LITTLE_ENDIAN, "records are little-endian; big-endian hosts need byte swapping");

inline constexpr const char *kProfileMediaType = "application/x-laser-profile";
inline constexpr const char *kCloudMediaType = "application/x-point-cloud";
/* Bumped whenever a record layout or a mandatory caps field changes meaning. */
inline constexpr int kFormatVersion = 1;
/* Hard upper bound for samples per profile and points per cloud buffer (allocation guard). */
inline constexpr int kMaxRecords = 1 << 22;
/* Upper bound of a profile's analysed-image width and height (caps from upstream or the
 * network size tables by them: linetriangulate's, profileplot's). */
inline constexpr int kMaxImageSide = 1 << 16;

/* Whether `field` is one of the caps fields that ProfileInfo::to_caps() (media_type
 * kProfileMediaType) or CloudInfo::to_caps() (kCloudMediaType) can write. Caps text from the
 * network is held to these names before anything is built from it: GStreamer turns every field
 * name into a GQuark, which GLib never frees, so a sender inventing names would grow the
 * receiver's memory without bound. */
bool is_caps_field(const char *media_type, const std::string &field);

/* polarmap's output is plain video/x-raw (GRAY8/GRAY16_LE) with these extra caps fields, so any
 * video element can take it while laserpeak recovers the grid for its profile caps:
 *   polar-center-x, polar-center-y, polar-radius-start, polar-radius-step, polar-angle-start,
 *   polar-angle-step (double), polar-undistorted (boolean), polar-fx, polar-fy, polar-cx,
 *   polar-cy (double, optional), polar-rectify-phi, polar-rectify-omega (double, degrees). */
void set_polar_fields(GstStructure *s, const PolarImageInfo &info);
/* nullopt when the structure carries no polar fields (or malformed ones: *why says which). */
std::optional<PolarImageInfo> get_polar_fields(const GstStructure *s, std::string *why = nullptr);

struct ProfileInfo {
  int samples = 0;
  ProfileGeometry geometry = ProfileGeometry::Columns;
  int image_width = 0, image_height = 0; /* the analysed image (polar: angles x radii) */
  int fps_n = 0, fps_d = 1;
  std::optional<PolarGrid> polar;        /* mandatory when geometry == Polar */
  bool undistorted = false;              /* positions refer to an ideal pinhole image */
  std::optional<Intrinsics> intrinsics;  /* of that ideal image, when known */
  double rectify_phi_deg = 0, rectify_omega_deg = 0; /* rotation applied to the rays (002 II.E) */

  size_t buffer_size() const { return size_t(samples) * sizeof(ProfileSample); }
  GstCaps *to_caps() const;
  /* Parses fixed caps; on failure returns nullopt and explains why in *why. */
  static std::optional<ProfileInfo> from_caps(const GstCaps *caps, std::string *why = nullptr);
};

enum class CloudFrame { Camera, Scan };
const char *to_string(CloudFrame f);

struct CloudInfo {
  bool organized = true; /* one point per profile sample, in order; then `points` is fixed */
  int points = 0;        /* fixed count when organized, 0 otherwise */
  CloudFrame frame = CloudFrame::Camera;
  int fps_n = 0, fps_d = 1;

  GstCaps *to_caps() const;
  static std::optional<CloudInfo> from_caps(const GstCaps *caps, std::string *why = nullptr);
  /* Checks a buffer's size against the caps: exact for organized clouds, a whole number of
   * records (at most kMaxRecords) otherwise. */
  bool accepts_size(size_t bytes, std::string *why = nullptr) const;
};

/* Caps strings for pad templates. */
#define LASER3D_PROFILE_CAPS                                                              \
  "application/x-laser-profile, version = (int) 1, samples = (int) [ 1, 4194304 ], "     \
  "geometry = (string) { polar, rows, columns }"
#define LASER3D_PROFILE_POLAR_CAPS                                                        \
  "application/x-laser-profile, version = (int) 1, samples = (int) [ 1, 4194304 ], "     \
  "geometry = (string) polar"
#define LASER3D_PROFILE_PLAIN_CAPS                                                        \
  "application/x-laser-profile, version = (int) 1, samples = (int) [ 1, 4194304 ], "     \
  "geometry = (string) { rows, columns }"
#define LASER3D_CLOUD_CAPS "application/x-point-cloud, version = (int) 1"

/* A typed view of a mapped buffer of records. Maps on construction, unmaps on destruction;
 * valid() is false when mapping failed or the size is not a whole number of records. */
template <class Record>
class RecordView {
 public:
  RecordView(GstBuffer *buffer, GstMapFlags flags) : buffer_(buffer) {
    mapped_ = gst_buffer_map(buffer_, &map_, flags);
    if (mapped_ && map_.size % sizeof(Record) != 0) valid_ = false;
  }
  ~RecordView() {
    if (mapped_) gst_buffer_unmap(buffer_, &map_);
  }
  RecordView(const RecordView &) = delete;
  RecordView &operator=(const RecordView &) = delete;

  bool valid() const { return mapped_ && valid_; }
  size_t size() const { return valid() ? map_.size / sizeof(Record) : 0; }
  size_t bytes() const { return mapped_ ? map_.size : 0; }
  /* Records are naturally aligned in GstMemory (allocations are at least 8-byte aligned);
   * reinterpret_cast is the documented way to view them. */
  Record *data() const { return reinterpret_cast<Record *>(map_.data); }
  Record &operator[](size_t i) const { return data()[i]; }
  Record *begin() const { return data(); }
  Record *end() const { return data() + size(); }

 private:
  GstBuffer *buffer_;
  GstMapInfo map_{};
  bool mapped_ = false;
  bool valid_ = true;
};

using ProfileView = RecordView<ProfileSample>;
using CloudView = RecordView<CloudPoint>;

/* A new buffer of n records, every record "empty" (NaN position / NaN point, flags 0). */
GstBuffer *new_profile_buffer(int samples);
GstBuffer *new_cloud_buffer(int points);

/* GstBaseTransform::transform_caps of a profile -> point-cloud element that makes one point per
 * sample (conetriangulate, linetriangulate). Towards the source: an organised cloud in
 * `cloud_frame` ("camera", "scan") with points = samples; towards the sink: profiles with
 * samples = points, restricted to `geometries` (a NULL-terminated list; NULL for any). The
 * framerate is carried both ways. */
GstCaps *profile_to_cloud_transform_caps(GstPadDirection direction, GstCaps *caps, GstCaps *filter,
                                         const char *cloud_frame, const char *const *geometries);

}  // namespace laser3d
