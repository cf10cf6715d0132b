// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "scene_parameters.h"

#include <cmath>
#include <sstream>

namespace laser3d {

namespace {

using T = SceneParameterType;

#define REAL(member) T::Real, [](SceneParams &p) { return &p.member; }, nullptr, nullptr
#define INT(member) T::Int, nullptr, [](SceneParams &p) { return &p.member; }, nullptr
#define UINT(member) T::UInt, nullptr, nullptr, [](SceneParams &p) { return &p.member; }

/* key, nick, unit, blurb, minimum, maximum, default, automatic, member. The ranges are the
 * widest that validate() and the renderer handle (the geometric consistency, e.g. the sensor
 * inside the pipe, is validate()'s). */
const SceneParameter kRows[] = {
    {"speed", "Speed", "mm/s",
     "Scene motion (mm/s): the sensor along the pipe, or the objects along the belt.",
     -10000, 10000, 50, false, REAL(speed_mm_s)},
    /* cone sensor (002 eq. 3-4) */
    {"cone-half-angle", "Cone half angle", "deg",
     "Half fan angle alpha of the laser cone (deg), unless sensor-file is set.",
     1, 60, 17.4, false, REAL(cone.half_angle_deg)},
    {"cone-base-distance", "Cone base distance t_z", "mm",
     "Distance t_z (mm) from the camera centre back to the cone apex, unless sensor-file set.",
     0.1, 1000, 76.3, false, REAL(cone.tz_mm)},
    {"cone-tx", "Cone apex offset t_x", "mm",
     "Translational misalignment t_x of the cone (mm), unless sensor-file is set.",
     -50, 50, 0, false, REAL(cone.tx_mm)},
    {"cone-ty", "Cone apex offset t_y", "mm",
     "Translational misalignment t_y of the cone (mm), unless sensor-file is set.",
     -50, 50, 0, false, REAL(cone.ty_mm)},
    {"cone-phi", "Cone tilt phi", "deg",
     "Tilt phi of the cone axis about the camera x axis (deg), unless sensor-file is set.",
     -20, 20, 0, false, REAL(cone.phi_deg)},
    {"cone-omega", "Cone tilt omega", "deg",
     "Tilt omega of the cone axis about the camera y axis (deg), unless sensor-file is set.",
     -20, 20, 0, false, REAL(cone.omega_deg)},
    {"occluded-start", "Occluded sector start", "deg",
     "Start of the sector of cone angles blocked by the camera wiring (deg).",
     -360, 360, 0, false, REAL(occlusion.start_deg)},
    {"occluded-width", "Occluded sector width", "deg",
     "Width of the blocked sector of cone angles (deg), 0 = none.",
     0, 360, 0, false, REAL(occlusion.width_deg)},
    /* pipe */
    {"pipe-radius", "Pipe radius", "mm", "Nominal inner radius of the pipe (mm).",
     5, 5000, 59, false, REAL(pipe.radius_mm)},
    {"pipe-offset-x", "Pipe offset x", "mm",
     "Camera-frame x (mm) where the pipe axis crosses the camera centre's plane z = 0.",
     -1000, 1000, 0, false, REAL(pipe.offset_x_mm)},
    {"pipe-offset-y", "Pipe offset y", "mm",
     "Camera-frame y (mm) where the pipe axis crosses the camera centre's plane z = 0.",
     -1000, 1000, 0, false, REAL(pipe.offset_y_mm)},
    {"pipe-tilt-x", "Pipe tilt about x", "deg", "Tilt of the pipe axis about the camera x axis (deg).",
     -45, 45, 0, false, REAL(pipe.tilt_x_deg)},
    {"pipe-tilt-y", "Pipe tilt about y", "deg", "Tilt of the pipe axis about the camera y axis (deg).",
     -45, 45, 0, false, REAL(pipe.tilt_y_deg)},
    {"pipe-ovality", "Pipe ovality", "",
     "Ovality (D_max - D_min) / D_nominal of an elliptic cross-section, 0 = round.",
     0, 0.5, 0, false, REAL(pipe.ovality)},
    {"pipe-ovality-angle", "Pipe ovality angle", "deg", "Pipe angle of the largest diameter (deg).",
     -360, 360, 0, false, REAL(pipe.ovality_angle_deg)},
    {"pipe-albedo", "Pipe albedo", "", "Reflectance of the pipe wall, from 0 to 1.",
     0, 1, 0.8, false, REAL(pipe.albedo)},
    {"dent-depth", "Dent depth", "mm", "Inward depth of a dent in the pipe wall (mm), 0 = no dent.",
     0, 1000, 0, false, REAL(pipe.dent.depth_mm)},
    {"dent-angle", "Dent angle", "deg", "Pipe angle of the dent centre (deg).",
     -360, 360, 90, false, REAL(pipe.dent.angle_deg)},
    {"dent-width", "Dent width", "mm", "Full width of the dent along the wall (mm of arc).",
     0.1, 10000, 20, false, REAL(pipe.dent.width_mm)},
    {"dent-length", "Dent length", "mm",
     "Full axial length of the dent (mm), 0 = along the whole pipe.",
     0, 100000, 0, false, REAL(pipe.dent.length_mm)},
    {"dent-position", "Dent position", "mm",
     "Axial position of the dent centre (mm from the camera centre at time 0).",
     -1e6, 1e6, 0, false, REAL(pipe.dent.position_mm)},
    /* conveyor */
    {"laser-origin-x", "Line laser origin x", "mm",
     "World x of the line laser's fan origin (mm), across the belt.",
     -1e5, 1e5, 0, false, REAL(conveyor.laser.origin_mm.x())},
    {"laser-origin-y", "Line laser origin y", "mm",
     "World y of the line laser's fan origin (mm), along the motion.",
     -1e5, 1e5, 0, false, REAL(conveyor.laser.origin_mm.y())},
    {"laser-height", "Line laser height", "mm",
     "Height of the line laser's fan origin above the belt (mm).",
     1, 1e5, 400, false, REAL(conveyor.laser.origin_mm.z())},
    {"laser-tilt", "Line laser tilt", "deg",
     "Tilt of the light sheet about the x axis (deg), 0 = vertical.",
     -60, 60, 0, false, REAL(conveyor.laser.tilt_deg)},
    {"laser-fan-angle", "Line laser fan half angle", "deg",
     "Half opening angle of the laser fan within the sheet (deg).",
     1, 85, 45, false, REAL(conveyor.laser.fan_half_angle_deg)},
    {"belt-albedo", "Belt albedo", "", "Reflectance of the conveyor belt, from 0 to 1.",
     0, 1, 0.5, false, REAL(conveyor.belt_albedo)},
    /* plane: the first pose (plane-poses, a list, replaces them all) */
    {"plane-distance", "Plane distance", "mm",
     "Distance of the target centre along the camera z axis (mm) without plane-poses.",
     1, 1e5, 300, false, REAL(plane.poses.front().distance_mm)},
    {"plane-tilt-x", "Plane tilt about x", "deg", "Tilt of the target about the camera x axis (deg).",
     -85, 85, 0, false, REAL(plane.poses.front().tilt_x_deg)},
    {"plane-tilt-y", "Plane tilt about y", "deg", "Tilt of the target about the camera y axis (deg).",
     -85, 85, 0, false, REAL(plane.poses.front().tilt_y_deg)},
    {"plane-offset-x", "Plane offset x", "mm", "Camera-frame x of the target centre (mm).",
     -1e5, 1e5, 0, false, REAL(plane.poses.front().offset_x_mm)},
    {"plane-offset-y", "Plane offset y", "mm", "Camera-frame y of the target centre (mm).",
     -1e5, 1e5, 0, false, REAL(plane.poses.front().offset_y_mm)},
    {"plane-albedo", "Plane albedo", "", "Reflectance of a plain target, from 0 to 1.",
     0, 1, 0.8, false, REAL(plane.albedo)},
    {"background-albedo", "Background albedo", "",
     "Reflectance beyond a finite (checkerboard) target, from 0 to 1.",
     0, 1, 0.03, false, REAL(plane.background_albedo)},
    {"checkerboard-cols", "Checkerboard columns", "",
     "Inner corners per checkerboard row, 0 = a plain target.",
     0, 100, 0, false, INT(plane.board.cols)},
    {"checkerboard-rows", "Checkerboard rows", "",
     "Inner corners per checkerboard column, 0 = a plain target.",
     0, 100, 0, false, INT(plane.board.rows)},
    {"checkerboard-square", "Checkerboard square", "mm", "Side of a checkerboard square (mm).",
     0.5, 1000, 20, false, REAL(plane.board.square_mm)},
    {"checkerboard-margin", "Checkerboard margin", "mm",
     "White margin around the checkerboard squares, where the target ends (mm).",
     0, 1000, 15, false, REAL(plane.board.margin_mm)},
    {"checkerboard-white", "Checkerboard white albedo", "",
     "Reflectance of the white squares and the margin, from 0 to 1.",
     0, 1, 0.85, false, REAL(plane.board.white_albedo)},
    {"checkerboard-black", "Checkerboard black albedo", "",
     "Reflectance of the black squares, from 0 to 1.",
     0, 1, 0.12, false, REAL(plane.board.black_albedo)},
    /* image model */
    {"stripe-sigma", "Stripe sigma", "px",
     "Standard deviation of the stripe's Gaussian cross-section (px).",
     0.3, 50, 1.5, false, REAL(image.stripe_sigma_px)},
    {"peak-level", "Peak level", "DN",
     "Stripe centre level on albedo 1 before clipping (DN, 8-bit scale).",
     0, 10000, 200, false, REAL(image.peak_level)},
    {"saturation", "Saturation", "DN", "Full-scale clip level (DN, 8-bit scale).",
     1, 255, 255, false, REAL(image.saturation)},
    {"ambient", "Ambient light", "DN",
     "Ambient light on albedo 1 at the image centre (DN), -1 = the scene's default.",
     0, 255, 4, true, REAL(image.ambient)},
    {"ambient-gradient-x", "Ambient gradient x", "DN",
     "Change of the ambient light from the left to the right edge (DN).",
     -255, 255, 0, false, REAL(image.ambient_gradient_x)},
    {"ambient-gradient-y", "Ambient gradient y", "DN",
     "Change of the ambient light from the top to the bottom edge (DN).",
     -255, 255, 0, false, REAL(image.ambient_gradient_y)},
    {"blur", "Lens blur", "px", "Gaussian sigma of the lens blur of the lit surfaces (px).",
     0, 20, 1.0, false, REAL(image.blur_px)},
    {"speckle", "Speckle", "", "Relative standard deviation of the laser speckle, 0 = none.",
     0, 1, 0.1, false, REAL(image.speckle)},
    {"noise-sigma", "Noise sigma", "DN", "Standard deviation of the sensor noise (DN, 8-bit scale).",
     0, 50, 1.0, false, REAL(image.noise_sigma)},
    {"spot-level", "Spot level", "DN", "Peak of the cone's undiffracted spot (DN), 0 = none.",
     0, 10000, 0, false, REAL(image.spot_level)},
    {"spot-sigma", "Spot sigma", "px", "Gaussian radius of the undiffracted spot (px).",
     0.3, 100, 2.5, false, REAL(image.spot_sigma_px)},
    {"glow-level", "Glow level", "DN", "Stray-light glow at the spot's centre (DN), 0 = none.",
     0, 255, 0, false, REAL(image.glow_level)},
    {"glow-radius", "Glow radius", "px", "Half-level radius of the stray-light glow (px).",
     1, 10000, 80, false, REAL(image.glow_radius_px)},
    /* at most 2^31 - 1: a scene file is read by cv::FileStorage, whose integers are 32-bit
     * signed (a larger seed in a file would wrap to a negative number) */
    {"seed", "Seed", "", "Seed of the noise and speckle: the same seed gives the same frames.",
     0, 2147483647.0, 0, false, UINT(image.seed)},
};

#undef REAL
#undef INT
#undef UINT

}  // namespace

double SceneParameter::get(const SceneParams &p) const {
  SceneParams &q = const_cast<SceneParams &>(p); /* the accessors only take addresses */
  switch (type) {
    case SceneParameterType::Real: return *real(q);
    case SceneParameterType::Int: return double(*integer(q));
    case SceneParameterType::UInt: return double(*uinteger(q));
  }
  return 0;
}

void SceneParameter::set(SceneParams &p, double v) const {
  switch (type) {
    case SceneParameterType::Real: *real(p) = v; break;
    case SceneParameterType::Int: *integer(p) = int(v); break;
    case SceneParameterType::UInt: *uinteger(p) = uint32_t(v); break;
  }
}

const void *SceneParameter::address(SceneParams &p) const {
  switch (type) {
    case SceneParameterType::Real: return real(p);
    case SceneParameterType::Int: return integer(p);
    case SceneParameterType::UInt: return uinteger(p);
  }
  return nullptr;
}

size_t SceneParameter::size() const {
  switch (type) {
    case SceneParameterType::Real: return sizeof(double);
    case SceneParameterType::Int: return sizeof(int);
    case SceneParameterType::UInt: return sizeof(uint32_t);
  }
  return 0;
}

bool SceneParameter::lies_in(SceneParams &p, const void *object, size_t bytes) const {
  const auto at = reinterpret_cast<uintptr_t>(address(p));
  const auto begin = reinterpret_cast<uintptr_t>(object);
  return at >= begin && at + size() <= begin + bytes;
}

std::optional<std::string> SceneParameter::refusal(double v) const {
  const bool integral = type == SceneParameterType::Real || v == std::floor(v);
  if (std::isfinite(v) && in_range(v) && integral) return std::nullopt;
  std::ostringstream what;
  what.precision(17);
  what << "must be " << (type == SceneParameterType::Real ? "in" : "an integer in") << " ["
       << minimum << ", " << maximum << "], got " << v;
  return what.str();
}

const SceneParameter *scene_parameters_begin() { return kRows; }
const SceneParameter *scene_parameters_end() { return kRows + scene_parameter_count(); }
size_t scene_parameter_count() { return sizeof kRows / sizeof kRows[0]; }

const SceneParameter *find_scene_parameter(const std::string &key) {
  for (const SceneParameter &row : kRows)
    if (key == row.key) return &row;
  return nullptr;
}

}  // namespace laser3d
