#include "calibration_slabs.h"

#include "scene.h"

#include <laser3d/core/calib_error.h>

#include <cmath>

namespace laser3d {

std::vector<CalibrationSlab> load_calibration_slabs(const std::string &scene_file) {
  std::vector<ConveyorObject> objects;
  if (scene_file.empty()) {
    objects = ConveyorParams::preset(ConveyorPreset::Slabs);
  } else {
    SceneParams params = SceneParams::defaults(SceneKind::Conveyor);
    params.conveyor.objects.clear();
    params.load_scene_file(scene_file);
    objects = params.conveyor.objects;
  }
  std::vector<CalibrationSlab> slabs;
  for (const ConveyorObject &o : objects) {
    if (o.type == ObjectType::Bottle) continue;
    if (std::abs(std::remainder(o.yaw_deg, 180.0)) > 1e-9)
      throw CalibrationError(CalibrationError::Kind::BadValue, scene_file, "objects",
                             "calibration slabs must have yaw_deg 0 (edges across the belt)");
    slabs.push_back({o.height_mm, o.x_mm - o.width_mm / 2, o.x_mm + o.width_mm / 2});
  }
  if (slabs.empty())
    throw CalibrationError(CalibrationError::Kind::MissingKey, scene_file, "objects",
                           "no slab or box to calibrate with");
  return slabs;
}

}  // namespace laser3d
