// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "scan_travel.h"

#include "gst_util.h"
#include "line_scan.h"
#include "meta.h"

namespace laser3d {

GType position_source_get_type() {
  static GType type = 0;
  static const GEnumValue values[] = {
      {int(PositionSource::Timestamp), "speed x (PTS - start) (000 section 3.1)", "timestamp"},
      {int(PositionSource::Meta),
       "Encoder: position-mm of the buffer's Laser3dScanPositionMeta minus the first buffer's",
       "meta"},
      {int(PositionSource::Offset), "(buffer offset - first offset) x mm-per-offset", "offset"},
      {0, nullptr, nullptr}};
  if (g_once_init_enter(&type)) g_once_init_leave(&type, g_enum_register_static("Laser3dPositionSource", values));
  return type;
}

std::optional<double> ScanTravel::travel(GstBuffer *buffer, const TravelSettings &s, double speed,
                                         std::string *why) {
  std::optional<double> out;
  switch (s.source) {
    case PositionSource::Timestamp: {
      const GstClockTime pts = GST_BUFFER_PTS(buffer);
      if (!GST_CLOCK_TIME_IS_VALID(pts)) {
        if (why)
          *why = "buffer without a timestamp; position-source=timestamp needs PTS (or use "
                 "position-source=offset or meta)";
        return std::nullopt;
      }
      if (!have_start_) {
        have_start_ = true;
        anchor_pts_ = GST_CLOCK_TIME_IS_VALID(s.start_time) ? s.start_time : pts;
        anchor_travel_ = 0;
        anchor_speed_ = speed;
      } else if (speed != anchor_speed_ && GST_CLOCK_TIME_IS_VALID(last_pts_)) {
        /* speed changed while playing: the new speed applies from the previous buffer on */
        anchor_travel_ = last_travel_;
        anchor_pts_ = last_pts_;
        anchor_speed_ = speed;
      }
      out = anchor_travel_ + travel_from_time(anchor_speed_, pts, anchor_pts_); /* 000 eq. 4 */
      last_pts_ = pts;
      break;
    }
    case PositionSource::Meta: {
      const auto position = find_scan_position(buffer);
      if (!position) {
        if (why)
          *why = std::string("position-source=meta but the buffer carries no ") +
                 kScanPositionMeta + " with a double position-mm";
        return std::nullopt;
      }
      if (!have_start_) {
        have_start_ = true;
        first_position_ = *position;
      }
      out = *position - first_position_;
      break;
    }
    case PositionSource::Offset: {
      const guint64 offset = GST_BUFFER_OFFSET(buffer);
      if (offset == GST_BUFFER_OFFSET_NONE) {
        if (why) *why = "position-source=offset but the buffer has no offset";
        return std::nullopt;
      }
      if (!have_start_) {
        have_start_ = true;
        first_offset_ = offset;
      }
      out = (double(offset) - double(first_offset_)) * s.mm_per_offset;
      break;
    }
  }
  if (out) last_travel_ = *out;
  return out;
}

void install_travel_properties(GObjectClass *klass, guint prop_source, guint prop_speed,
                               guint prop_mm_per_offset, guint prop_start_time, const char *what,
                               const char *along) {
  /* GParamSpec keeps the strings: interned, they live as long as the class */
  gchar *lowered = g_ascii_strdown(what, -1);
  const std::string lower = lowered;
  g_free(lowered);
  g_object_class_install_property(
      klass, prop_source,
      g_param_spec_enum("position-source", "Position source",
                        g_intern_string((std::string("Where the ") + lower + " travel of each "
                                         "buffer comes from").c_str()),
                        position_source_get_type(), int(PositionSource::Timestamp),
                        kParamReadWriteReady));
  g_object_class_install_property(
      klass, prop_speed,
      g_param_spec_double("speed", "Speed",
                          g_intern_string((std::string(what) + " speed " + along +
                                           " in mm/s (000 section 3.1); negative runs backwards")
                                              .c_str()),
                          -1.0e5, 1.0e5, 0.0, kParamReadWritePlaying));
  g_object_class_install_property(
      klass, prop_mm_per_offset,
      g_param_spec_double("mm-per-offset", "mm per offset",
                          g_intern_string((std::string(what) +
                                           " travel in mm per unit of buffer offset, for "
                                           "position-source=offset")
                                              .c_str()),
                          -1.0e6, 1.0e6, 1.0, kParamReadWriteReady));
  g_object_class_install_property(
      klass, prop_start_time,
      g_param_spec_uint64("start-time", "Start time",
                          "PTS in ns at which the travel is 0, for position-source=timestamp; none = the first buffer's",
                          0, G_MAXUINT64, GST_CLOCK_TIME_NONE, kParamReadWriteReady));
  gst_type_mark_as_plugin_api(position_source_get_type(), GstPluginAPIFlags(0));
}

bool travel_set_property(TravelSettings *s, guint prop_id, const GValue *value, guint prop_source,
                         guint prop_speed, guint prop_mm_per_offset, guint prop_start_time) {
  if (prop_id == prop_source)
    s->source = PositionSource(g_value_get_enum(value));
  else if (prop_id == prop_speed)
    s->speed_mm_s = g_value_get_double(value);
  else if (prop_id == prop_mm_per_offset)
    s->mm_per_offset = g_value_get_double(value);
  else if (prop_id == prop_start_time)
    s->start_time = g_value_get_uint64(value);
  else
    return false;
  return true;
}

bool travel_get_property(const TravelSettings &s, guint prop_id, GValue *value, guint prop_source,
                         guint prop_speed, guint prop_mm_per_offset, guint prop_start_time) {
  if (prop_id == prop_source)
    g_value_set_enum(value, int(s.source));
  else if (prop_id == prop_speed)
    g_value_set_double(value, s.speed_mm_s);
  else if (prop_id == prop_mm_per_offset)
    g_value_set_double(value, s.mm_per_offset);
  else if (prop_id == prop_start_time)
    g_value_set_uint64(value, s.start_time);
  else
    return false;
  return true;
}

}  // namespace laser3d
