#include "line_scan.h"

namespace laser3d {

void height_map_grid_to_caps_fields(const HeightMapGrid &g, GstStructure *s) {
  gst_structure_set(s, "heightmap-pixel-size", G_TYPE_DOUBLE, g.pixel_mm, "heightmap-x-first",
                    G_TYPE_DOUBLE, g.x_first_mm, "heightmap-y-first", G_TYPE_DOUBLE, g.y_first_mm,
                    "heightmap-z-offset", G_TYPE_DOUBLE, g.z_offset_mm, "heightmap-z-scale",
                    G_TYPE_DOUBLE, g.z_scale_mm, nullptr);
}

std::optional<HeightMapGrid> height_map_grid_from_caps_fields(const GstStructure *s, std::string *why) {
  HeightMapGrid g;
  if (!gst_structure_get_int(s, "width", &g.width) ||
      !gst_structure_get_int(s, "height", &g.height) ||
      !gst_structure_get_double(s, "heightmap-pixel-size", &g.pixel_mm) ||
      !gst_structure_get_double(s, "heightmap-x-first", &g.x_first_mm) ||
      !gst_structure_get_double(s, "heightmap-y-first", &g.y_first_mm) ||
      !gst_structure_get_double(s, "heightmap-z-offset", &g.z_offset_mm) ||
      !gst_structure_get_double(s, "heightmap-z-scale", &g.z_scale_mm) || !(g.pixel_mm > 0) ||
      !(g.z_scale_mm > 0)) {
    if (why) *why = "caps lack the heightmap-* fields (not the output of heightmap)";
    return std::nullopt;
  }
  return g;
}

double travel_from_time(double speed_mm_per_s, GstClockTime pts, GstClockTime start) {
  if (!GST_CLOCK_TIME_IS_VALID(pts) || !GST_CLOCK_TIME_IS_VALID(start)) return 0.0;
  /* signed difference: a buffer stamped before `start` lies behind the scan origin */
  const double dt = (double(pts) - double(start)) / double(GST_SECOND);
  return speed_mm_per_s * dt; /* 000 eq. 4 */
}

}  // namespace laser3d
