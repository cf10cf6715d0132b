// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the record layouts of the two media types and the polar valid-row ranges.
 *
 * Plain C++ (no GStreamer): the element kernels include only this header, so they build and are
 * tested on their own, also cross-compiled for ARM (tests/cross). The caps side of the formats
 * is media.h; the layouts are specified in docs/formats.md.
 */
#pragma once

#include <cstdint>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "records are little-endian; big-endian hosts need byte swapping"
#endif

namespace laser3d {

/* Per-sample flags (profile) and per-point flags (cloud); a cloud point inherits its sample's. */
enum SampleFlags : uint32_t {
  kFlagInterpolated = 1u << 0, /* filled by gap interpolation, not measured */
  kFlagSaturated = 1u << 1,    /* peak reached full scale: centre of the plateau */
  kFlagOutside = 1u << 2,      /* search window touched samples outside the source image */
  kFlagAmbiguous = 1u << 3,    /* several stripes competed; the `peak` policy chose one */
  kFlagBorder = 1u << 4,       /* window clamped at the image border */
  kFlagOutlier = 1u << 5,      /* rejected by a robust fit downstream (cloud only) */
  kFlagLost = 1u << 6,         /* lost in transport: filled with NaN by rtppolardepay partial=fill */
  kFlagEdgeLow = 1u << 7,      /* a lit segment begins at this sample: its end lies on the side of
                                  the lower sample index, edge_offset_low() samples away */
  kFlagEdgeHigh = 1u << 8,     /* a lit segment ends at this sample, edge_offset_high() samples
                                  beyond it toward the higher index */
  kFlagMerged = 1u << 9,       /* the line saw several surfaces' stripes as one (a lit face beside
                                  a top): no point (NaN), or a sample of the surface's own track
                                  up to the located corner (with kFlagInterpolated) */
};

/* The sub-sample distance of a segment's end from the sample that carries kFlagEdgeLow /
 * kFlagEdgeHigh, [0, 1) sample in steps of 1/256, in flags bits 16-23 (low end) and 24-31 (high
 * end); laserpeak writes them (its stripe-end rule, docs/elements/laserpeak.md), linetriangulate
 * puts an edge point there. */
inline constexpr uint32_t kEdgeOffsetLowShift = 16, kEdgeOffsetHighShift = 24;
inline constexpr uint32_t kEdgeOffsetMask = 0xFFu;
inline constexpr uint32_t kEdgeFieldsMask = kFlagEdgeLow | kFlagEdgeHigh |
                                            (kEdgeOffsetMask << kEdgeOffsetLowShift) |
                                            (kEdgeOffsetMask << kEdgeOffsetHighShift);
inline uint32_t encode_edge_offset(double offset) {
  const double clamped = offset < 0 ? 0.0 : (offset > 255.0 / 256.0 ? 255.0 / 256.0 : offset);
  return uint32_t(clamped * 256.0 + 0.5) & kEdgeOffsetMask;
}
inline float edge_offset_low(uint32_t flags) {
  return float((flags >> kEdgeOffsetLowShift) & kEdgeOffsetMask) * (1.0f / 256.0f);
}
inline float edge_offset_high(uint32_t flags) {
  return float((flags >> kEdgeOffsetHighShift) & kEdgeOffsetMask) * (1.0f / 256.0f);
}

/* One profile sample: 16 bytes. position = NaN means no stripe in this column/row. */
struct ProfileSample {
  float position; /* sub-pixel position along the search axis, px of the analysed image */
  float strength; /* peak height above background, DN of the analysed image */
  float width;    /* stripe full width at half maximum along the search axis, px */
  uint32_t flags; /* SampleFlags */
};
static_assert(sizeof(ProfileSample) == 16, "profile record is 16 bytes");

/* One cloud point: 20 bytes. x = NaN means no point (organized clouds keep the slot). */
struct CloudPoint {
  float x, y, z;  /* mm, in the frame named by the caps field `frame` */
  float strength; /* copied from the profile sample, DN */
  uint32_t flags; /* SampleFlags */
};
static_assert(sizeof(CloudPoint) == 20, "cloud record is 20 bytes");

/* Inclusive range of valid rows of one polar column; first > last means none. */
struct ColumnRange {
  int32_t first;
  int32_t last;
};

}  // namespace laser3d
