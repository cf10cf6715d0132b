// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: how far the scanner has moved when a buffer was taken, shared by linetriangulate
 * (the belt travel of 000 section 3.1) and conetriangulate (the chainage along a pipe): from the
 * buffer timestamps x speed (000 eq. 4), from an encoder/odometer's Laser3dScanPositionMeta
 * (meta.h), or from the buffer offset x a step. One set of property names for both elements:
 * position-source, speed, mm-per-offset, start-time.
 */
#pragma once

#include <gst/gst.h>

#include <optional>
#include <string>

namespace laser3d {

enum class PositionSource { Timestamp, Meta, Offset };

/* The GType of the position-source property ("Laser3dPositionSource"), registered once. */
GType position_source_get_type();

struct TravelSettings {
  PositionSource source = PositionSource::Timestamp;
  double speed_mm_s = 0;       /* timestamp: mm/s; may change while playing */
  double mm_per_offset = 1.0;  /* offset: mm per unit of buffer offset */
  guint64 start_time = GST_CLOCK_TIME_NONE; /* timestamp: PTS (ns) of travel 0; none = first */
};

/* The travel of successive buffers of one stream (reset() at start). Not thread-safe: call
 * from the streaming thread. */
class ScanTravel {
 public:
  void reset() { *this = ScanTravel(); }
  /* Travel in mm of `buffer` under `settings` with the speed in effect now (a speed changed
   * while playing applies from the previous buffer on, so the travel stays continuous); nullopt
   * and *why (one line naming the property to change) when the buffer lacks what the source
   * needs. */
  std::optional<double> travel(GstBuffer *buffer, const TravelSettings &settings, double speed,
                               std::string *why);

 private:
  bool have_start_ = false;
  GstClockTime anchor_pts_ = GST_CLOCK_TIME_NONE;
  double anchor_travel_ = 0;
  double anchor_speed_ = 0;
  guint64 first_offset_ = 0;
  double first_position_ = 0;
  double last_travel_ = 0;
  GstClockTime last_pts_ = GST_CLOCK_TIME_NONE;
};

/* The four properties with one wording; `what` names the motion in the blurbs ("Belt",
 * "Sensor"), `along` where it runs ("along 'direction'", "along the pipe"). Speed is
 * MUTABLE_PLAYING, the others READY. */
void install_travel_properties(GObjectClass *klass, guint prop_source, guint prop_speed,
                               guint prop_mm_per_offset, guint prop_start_time, const char *what,
                               const char *along);
/* Sets / gets the property `prop_id` when it is one of the four (true), else false. Call with
 * the object lock held. */
bool travel_set_property(TravelSettings *s, guint prop_id, const GValue *value, guint prop_source,
                         guint prop_speed, guint prop_mm_per_offset, guint prop_start_time);
bool travel_get_property(const TravelSettings &s, guint prop_id, GValue *value, guint prop_source,
                         guint prop_speed, guint prop_mm_per_offset, guint prop_start_time);

}  // namespace laser3d
