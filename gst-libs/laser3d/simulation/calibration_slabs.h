/* gst-laser3d: the calibration slabs of the line-laser polynomial calibration (000 section 3.1,
 * calibration/line_calibration.h) read from a laserscenesrc scene file, so that the scene that
 * renders the calibration frames and the calibration that uses them share one description.
 */
#pragma once

#include <laser3d/calibration/line_calibration.h>

#include <string>
#include <vector>

namespace laser3d {

/* The slabs of a laserscenesrc scene file (objects of type slab or box, yaw 0), or of the
 * built-in `slabs` preset when path is empty. Throws CalibrationError. */
std::vector<CalibrationSlab> load_calibration_slabs(const std::string &scene_file);

}  // namespace laser3d
