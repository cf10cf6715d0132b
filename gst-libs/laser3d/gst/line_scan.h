/* gst-laser3d: the line scanner's (000) GStreamer side: the height map's grid in the video caps
 * of heightmap's output, and the belt travel from buffer timestamps (000 eq. 4). The encoder
 * position meta is in meta.h.
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/geometry/line_models.h>

#include <optional>
#include <string>

namespace laser3d {

/* The heightmap-pixel-size, heightmap-x-first, heightmap-y-first, heightmap-z-offset and
 * heightmap-z-scale caps fields (double, mm) of a HeightMapGrid. */
void height_map_grid_to_caps_fields(const HeightMapGrid &grid, GstStructure *s);
/* From video caps with the heightmap-* fields (width/height from the caps); nullopt and *why
 * when they are missing. */
std::optional<HeightMapGrid> height_map_grid_from_caps_fields(const GstStructure *s,
                                                              std::string *why = nullptr);

/* 000 eq. 4: belt travel since the start, speed (mm/s) x (PTS - start) (ns); 0 when either
 * time is GST_CLOCK_TIME_NONE. */
double travel_from_time(double speed_mm_per_s, GstClockTime pts, GstClockTime start);

}  // namespace laser3d
