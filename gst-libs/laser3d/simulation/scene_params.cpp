// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Scene parameters: defaults, presets, the scene file and the truth structure round trip.
 * The geometry and the renderer are in scene.cpp. */
#include "scene.h"
#include "scene_parameters.h"

#include <laser3d/calibration/calib_file.h>
#include <laser3d/core/known_keys.h>
#include <laser3d/core/numeric.h>

#include <opencv2/core.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace laser3d {

namespace {


std::string format_double(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

/* Splits "a,b,c" into numbers; nullopt when a field is not a finite number. */
std::optional<std::vector<double>> parse_numbers(const std::string &text, char separator) {
  std::vector<double> out;
  std::string field;
  std::istringstream in(text);
  while (std::getline(in, field, separator)) {
    const char *begin = field.c_str();
    char *end = nullptr;
    const double v = std::strtod(begin, &end);
    while (end && *end == ' ') ++end;
    if (end == begin || (end && *end != '\0') || !std::isfinite(v)) return std::nullopt;
    out.push_back(v);
  }
  return out;
}

/* ---- scene file: nested cv::FileStorage maps with errors naming the file and the key path.
 * (CalibReader checks the file and reads top-level keys; the scene file also has lists of
 * objects and poses, read here with the same error conventions.) */
class NodeReader {
 public:
  NodeReader(std::string file, cv::FileNode node, std::string prefix)
      : file_(std::move(file)), node_(node), prefix_(std::move(prefix)) {}

  std::string key_path(const std::string &key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  [[noreturn]] void fail(const std::string &key, const std::string &what) const {
    throw CalibrationError(CalibrationError::Kind::BadValue, file_, key_path(key), what);
  }
  bool has(const std::string &key) const {
    const cv::FileNode n = node_[key];
    return !n.empty() && !n.isNone();
  }
  cv::FileNode get(const std::string &key) const {
    const cv::FileNode n = node_[key];
    if (n.empty() || n.isNone())
      throw CalibrationError(CalibrationError::Kind::MissingKey, file_, key_path(key), "missing");
    return n;
  }
  double real(const std::string &key) const {
    const cv::FileNode n = get(key);
    if (!n.isReal() && !n.isInt()) fail(key, "expected a number");
    const double v = n.real();
    if (!std::isfinite(v)) fail(key, "value is not finite");
    return v;
  }
  /* Reads `key` into *value when present, checking the closed range [lo, hi]. */
  void real_into(const std::string &key, double *value, double lo, double hi) const {
    if (!has(key)) return;
    const double v = real(key);
    if (v < lo || v > hi) {
      std::ostringstream what;
      what << "must be in [" << lo << ", " << hi << "], got " << v;
      fail(key, what.str());
    }
    *value = v;
  }
  void int_into(const std::string &key, int *value, int lo, int hi) const {
    if (!has(key)) return;
    const cv::FileNode n = get(key);
    if (!n.isInt()) fail(key, "expected an integer");
    const int v = int(n);
    if (v < lo || v > hi) {
      std::ostringstream what;
      what << "must be in [" << lo << ", " << hi << "], got " << v;
      fail(key, what.str());
    }
    *value = v;
  }
  std::string text(const std::string &key) const {
    const cv::FileNode n = get(key);
    if (!n.isString()) fail(key, "expected a string");
    return n.string();
  }
  NodeReader map(const std::string &key) const {
    const cv::FileNode n = get(key);
    if (!n.isMap()) fail(key, "expected a map of keys");
    return NodeReader(file_, n, key_path(key));
  }
  std::vector<NodeReader> list(const std::string &key) const {
    const cv::FileNode n = get(key);
    if (!n.isSeq()) fail(key, "expected a sequence");
    std::vector<NodeReader> out;
    int index = 0;
    for (const cv::FileNode &item : n) {
      const std::string path = key_path(key) + "[" + std::to_string(index++) + "]";
      if (!item.isMap())
        throw CalibrationError(CalibrationError::Kind::BadValue, file_, path, "expected a map");
      out.emplace_back(file_, item, path);
    }
    return out;
  }
  /* Unknown keys are errors: a misspelt key must not silently keep a default. */
  void only(std::initializer_list<const char *> allowed) const {
    only(std::vector<std::string>(allowed.begin(), allowed.end()));
  }
  void only(const std::vector<std::string> &allowed) const {
    for (const std::string &k : node_.keys())
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
        fail(k, unknown_key_message(k, allowed));
  }

 private:
  std::string file_;
  cv::FileNode node_;
  std::string prefix_;
};

}  // namespace

/* ------------------------------------------------------------------------------------------ */

const char *to_string(SceneKind kind) {
  switch (kind) {
    case SceneKind::Pipe: return "pipe";
    case SceneKind::Conveyor: return "conveyor";
    case SceneKind::Plane: return "plane";
  }
  return "pipe";
}

std::optional<SceneKind> scene_kind_from_string(const std::string &name) {
  if (name == "pipe") return SceneKind::Pipe;
  if (name == "conveyor") return SceneKind::Conveyor;
  if (name == "plane") return SceneKind::Plane;
  return std::nullopt;
}

const char *to_string(ObjectType type) {
  switch (type) {
    case ObjectType::Box: return "box";
    case ObjectType::Slab: return "slab";
    case ObjectType::Bottle: return "bottle";
  }
  return "box";
}

std::optional<ObjectType> object_type_from_string(const std::string &name) {
  if (name == "box") return ObjectType::Box;
  if (name == "slab") return ObjectType::Slab;
  if (name == "bottle") return ObjectType::Bottle;
  return std::nullopt;
}

const char *to_string(ConveyorPreset preset) {
  switch (preset) {
    case ConveyorPreset::Mixed: return "mixed";
    case ConveyorPreset::Blocks: return "blocks";
    case ConveyorPreset::Bottle: return "bottle";
    case ConveyorPreset::Slabs: return "slabs";
    case ConveyorPreset::Empty: return "empty";
    case ConveyorPreset::Edges: return "edges";
  }
  return "mixed";
}

const char *to_string(PlaneLaser laser) {
  switch (laser) {
    case PlaneLaser::None: return "none";
    case PlaneLaser::Cone: return "cone";
    case PlaneLaser::Line: return "line";
  }
  return "none";
}

std::optional<PlaneLaser> plane_laser_from_string(const std::string &name) {
  if (name == "none") return PlaneLaser::None;
  if (name == "cone") return PlaneLaser::Cone;
  if (name == "line") return PlaneLaser::Line;
  return std::nullopt;
}

bool ConeOcclusion::blocks(double theta_rad) const {
  if (!(width_deg > 0)) return false;
  const double relative = std::fmod(theta_rad / kDeg - start_deg, 360.0);
  const double wrapped = relative < 0 ? relative + 360.0 : relative;
  return wrapped < width_deg;
}

std::optional<double> ConveyorObject::height_at(double x, double y, double dy) const {
  const double cx = x_mm, cy = y_mm + dy;
  if (type == ObjectType::Bottle) {
    const double r = std::hypot(x - cx, y - cy);
    if (r > radius_mm) return std::nullopt;
    double top = height_mm;
    for (const Bud &b : buds) {
      const double q = (std::pow(x - cx - b.dx_mm, 2) + std::pow(y - cy - b.dy_mm, 2)) /
                       (b.radius_mm * b.radius_mm);
      if (q < 1) top = std::max(top, height_mm + b.height_mm * std::sqrt(1 - q));
    }
    return top;
  }
  const double c = std::cos(yaw_deg * kDeg), s = std::sin(yaw_deg * kDeg);
  const double lx = c * (x - cx) + s * (y - cy), ly = -s * (x - cx) + c * (y - cy);
  if (std::abs(lx) > width_mm / 2 || std::abs(ly) > length_mm / 2) return std::nullopt;
  return height_mm;
}

Eigen::Vector3d LineLaser::normal() const {
  return Eigen::AngleAxisd(tilt_deg * kDeg, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitY();
}

Eigen::Vector3d LineLaser::ray(double fan_rad) const {
  const Eigen::Vector3d down =
      Eigen::AngleAxisd(tilt_deg * kDeg, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -1);
  return std::sin(fan_rad) * Eigen::Vector3d::UnitX() + std::cos(fan_rad) * down;
}

CameraPose CameraPose::conveyor_left() {
  CameraPose p;
  p.position_mm = {0, -220, 350};
  p.yaw_deg = 0;
  /* looking at the sheet (y = 0) at z = 40 mm: mid height of the preset objects */
  p.pitch_deg = std::atan2(350.0 - 40.0, 220.0) / kDeg;
  p.roll_deg = 0;
  return p;
}

CameraPose CameraPose::conveyor_right() {
  CameraPose p = conveyor_left();
  p.position_mm = {0, 220, 350};
  p.yaw_deg = 180;
  return p;
}

CameraPose CameraPose::conveyor_oblique() {
  CameraPose p;
  p.position_mm = {200, -220, 330};
  /* yaw turns the view from +y toward -x: the horizontal direction to (0, 0) */
  p.yaw_deg = std::atan2(200.0, 220.0) / kDeg;
  p.pitch_deg = std::atan2(330.0 - 20.0, std::hypot(200.0, 220.0)) / kDeg;
  p.roll_deg = 0;
  return p;
}

Eigen::Isometry3d CameraPose::camera_to_world() const {
  /* neutral camera: looking along +y, image x = world x, image y = world -z */
  Eigen::Matrix3d neutral;
  neutral << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(-pitch_deg * kDeg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix() *
      neutral * Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = position_mm;
  return t;
}

std::optional<CameraPose> CameraPose::parse(const std::string &text) {
  const auto v = parse_numbers(text, ',');
  if (!v || v->size() != 6) return std::nullopt;
  CameraPose p;
  p.position_mm = {(*v)[0], (*v)[1], (*v)[2]};
  p.yaw_deg = (*v)[3];
  p.pitch_deg = (*v)[4];
  p.roll_deg = (*v)[5];
  return p;
}

std::string CameraPose::to_text() const {
  return format_double(position_mm.x()) + "," + format_double(position_mm.y()) + "," +
         format_double(position_mm.z()) + "," + format_double(yaw_deg) + "," +
         format_double(pitch_deg) + "," + format_double(roll_deg);
}

Eigen::Isometry3d PlanePose::board_to_camera() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(tilt_y_deg * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(tilt_x_deg * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(offset_x_mm, offset_y_mm, distance_mm);
  return t;
}

std::optional<std::vector<PlanePose>> PlanePose::parse_list(const std::string &text) {
  std::vector<PlanePose> poses;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ';')) {
    if (item.find_first_not_of(' ') == std::string::npos) continue;
    const auto v = parse_numbers(item, ',');
    if (!v || (v->size() != 3 && v->size() != 5)) return std::nullopt;
    PlanePose p;
    p.distance_mm = (*v)[0];
    p.tilt_x_deg = (*v)[1];
    p.tilt_y_deg = (*v)[2];
    if (v->size() == 5) {
      p.offset_x_mm = (*v)[3];
      p.offset_y_mm = (*v)[4];
    }
    if (!(p.distance_mm > 0) || std::abs(p.tilt_x_deg) >= 89 || std::abs(p.tilt_y_deg) >= 89)
      return std::nullopt;
    poses.push_back(p);
  }
  if (poses.empty()) return std::nullopt;
  return poses;
}

std::string PlanePose::to_text(const std::vector<PlanePose> &poses) {
  std::string out;
  for (const PlanePose &p : poses) {
    if (!out.empty()) out += ";";
    out += format_double(p.distance_mm) + "," + format_double(p.tilt_x_deg) + "," +
           format_double(p.tilt_y_deg) + "," + format_double(p.offset_x_mm) + "," +
           format_double(p.offset_y_mm);
  }
  return out;
}

Eigen::Vector2d Checkerboard::corner(int i, int j) const {
  return {(i + 1) * square_mm - (cols + 1) * square_mm / 2,
          (j + 1) * square_mm - (rows + 1) * square_mm / 2};
}

std::vector<ConveyorObject> ConveyorParams::preset(ConveyorPreset preset) {
  std::vector<ConveyorObject> objects;
  auto box = [](double x, double y, double length, double width, double height) {
    ConveyorObject o;
    o.type = ObjectType::Box;
    o.x_mm = x;
    o.y_mm = y;
    o.length_mm = length;
    o.width_mm = width;
    o.height_mm = height;
    return o;
  };
  auto slab = [](double y, double height) {
    ConveyorObject o;
    o.type = ObjectType::Slab;
    o.y_mm = y;
    o.length_mm = 40;
    o.width_mm = 300;
    o.height_mm = height;
    o.albedo = 0.85;
    return o;
  };
  auto bottle = [](double x, double y) {
    ConveyorObject o;
    o.type = ObjectType::Bottle;
    o.x_mm = x;
    o.y_mm = y;
    o.radius_mm = 40;
    o.height_mm = 110;
    o.albedo = 0.7;
    /* 000's Pleurotus eryngii buds: a few strong ones and small ones around them */
    o.buds = {Bud{-12, 6, 11, 24}, Bud{10, -8, 10, 19}, Bud{14, 16, 7, 11}, Bud{-8, -20, 6, 8}};
    return o;
  };
  switch (preset) {
    case ConveyorPreset::Mixed:
      /* everything enters the sheet within the first 4 s at 50 mm/s */
      objects = {box(-70, -40, 60, 40, 30), bottle(50, -90), box(-60, -180, 50, 50, 60)};
      break;
    case ConveyorPreset::Blocks:
      objects = {box(-80, -40, 60, 40, 20), box(0, -60, 40, 40, 40), box(80, -50, 50, 30, 60)};
      break;
    case ConveyorPreset::Bottle:
      objects = {bottle(0, -50)};
      break;
    case ConveyorPreset::Slabs:
      objects = {slab(-30, 10), slab(-90, 25), slab(-150, 40), slab(-210, 60)};
      break;
    case ConveyorPreset::Empty:
      break;
    case ConveyorPreset::Edges: /* 10, 25, 40 mm blocks across the belt, each edge at a known x */
      objects = {box(-100, -40, 40, 36, 10), box(-10, -45, 44, 36, 25), box(85, -50, 50, 40, 40)};
      break;
  }
  return objects;
}

CameraModel pirate_camera() {
  /* 002 Table I: f_c = 375.5 px at 640x480; principal point near the centre; a webcam's
   * barrel distortion (monotonic over the whole image: 1 - 3 k1 r^2 + 5 k2 r^4 > 0). */
  CameraModel m = CameraModel::ideal(640, 480, 375.5, 321.8, 241.3);
  m.dist = {-0.24, 0.06, 0.0005, -0.0004, 0, 0, 0, 0};
  m.num_coefficients = 5;
  return m;
}

CameraModel conveyor_camera() {
  CameraModel m = CameraModel::ideal(640, 480, 560.0, 318.6, 242.2);
  m.dist = {-0.12, 0.03, -0.0003, 0.0002, 0, 0, 0, 0};
  m.num_coefficients = 5;
  return m;
}

SceneParams SceneParams::defaults(SceneKind kind) {
  SceneParams p;
  p.kind = kind;
  p.conveyor.objects = ConveyorParams::preset(ConveyorPreset::Mixed);
  switch (kind) {
    case SceneKind::Pipe:
      p.image.ambient = 4;
      break;
    case SceneKind::Conveyor:
      p.image.ambient = 12;
      p.speed_mm_s = 50;
      break;
    case SceneKind::Plane:
      p.image.ambient = 12;
      break;
  }
  p.camera = p.uses_conveyor_rig() ? conveyor_camera() : pirate_camera();
  return p;
}

bool SceneParams::uses_conveyor_rig() const {
  return kind == SceneKind::Conveyor ||
         (kind == SceneKind::Plane && plane.laser == PlaneLaser::Line);
}

namespace {

/* Reads every table row present in `n` into *p (range-checked). */
void read_rows(const NodeReader &n, SceneParams *p) {
  for (const SceneParameter &row : scene_parameter_rows()) {
    if (!n.has(row.key)) continue;
    const cv::FileNode v = n.get(row.key);
    if (row.type != SceneParameterType::Real && !v.isInt()) n.fail(row.key, "expected an integer");
    const double value = row.type == SceneParameterType::Real ? n.real(row.key) : v.real();
    if (const auto why = row.refusal(value)) n.fail(row.key, *why);
    row.set(*p, value);
  }
}

}  // namespace

void SceneParams::load_scene_file(const std::string &path) {
  const CalibReader checked(path); /* file exists, parses, has a top-level map */
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception &e) {
    throw CalibrationError(CalibrationError::Kind::Syntax, path, "", "malformed file: " + describe_opencv_error(e));
  }
  const NodeReader top(path, fs.root(), "");
  std::vector<std::string> allowed{"scene",      "objects",     "camera-pose", "plane-poses",
                                   "plane-laser", "dents",      "oval-stretches"};
  for (const SceneParameter &row : scene_parameter_rows()) allowed.emplace_back(row.key);
  top.only(allowed);
  if (top.has("scene")) {
    const auto k = scene_kind_from_string(top.text("scene"));
    if (!k) top.fail("scene", "expected pipe, conveyor or plane");
    kind = *k;
  }
  read_rows(top, this);
  if (top.has("objects")) {
    conveyor.objects.clear();
    for (const NodeReader &n : top.list("objects")) {
      n.only({"type", "x_mm", "y_mm", "length_mm", "width_mm", "height_mm", "yaw_deg",
              "radius_mm", "albedo", "buds"});
      ConveyorObject o;
      const auto type = object_type_from_string(n.text("type"));
      if (!type) n.fail("type", "expected box, slab or bottle");
      o.type = *type;
      if (o.type == ObjectType::Slab) {
        o.width_mm = 300;
        o.length_mm = 40;
        o.albedo = 0.85;
      }
      if (o.type == ObjectType::Bottle) {
        o.height_mm = 110;
        o.radius_mm = 40;
        o.albedo = 0.7;
      }
      n.real_into("x_mm", &o.x_mm, -1e5, 1e5);
      n.real_into("y_mm", &o.y_mm, -1e6, 1e6);
      n.real_into("length_mm", &o.length_mm, 0.1, 1e5);
      n.real_into("width_mm", &o.width_mm, 0.1, 1e5);
      n.real_into("height_mm", &o.height_mm, 0.1, 1e4);
      n.real_into("yaw_deg", &o.yaw_deg, -360, 360);
      n.real_into("radius_mm", &o.radius_mm, 0.1, 1e4);
      n.real_into("albedo", &o.albedo, 0, 1);
      if (n.has("buds")) {
        if (o.type != ObjectType::Bottle) n.fail("buds", "only a bottle has buds");
        for (const NodeReader &b : n.list("buds")) {
          b.only({"dx_mm", "dy_mm", "radius_mm", "height_mm"});
          Bud bud;
          b.real_into("dx_mm", &bud.dx_mm, -1e4, 1e4);
          b.real_into("dy_mm", &bud.dy_mm, -1e4, 1e4);
          b.real_into("radius_mm", &bud.radius_mm, 0.1, 1e4);
          b.real_into("height_mm", &bud.height_mm, 0.1, 1e4);
          if (std::hypot(bud.dx_mm, bud.dy_mm) + bud.radius_mm > o.radius_mm + 1e-9)
            b.fail("radius_mm", "the bud must lie on the bottle top (|d| + radius <= bottle radius)");
          o.buds.push_back(bud);
        }
      }
      conveyor.objects.push_back(o);
    }
  }
  if (top.has("dents")) {
    pipe_run.dents.clear();
    for (const NodeReader &n : top.list("dents")) {
      n.only({"depth_mm", "angle_deg", "width_mm", "length_mm", "position_mm"});
      PipeDent d;
      n.real_into("depth_mm", &d.depth_mm, 0, 1000);
      n.real_into("angle_deg", &d.angle_deg, -360, 360);
      n.real_into("width_mm", &d.width_mm, 0.1, 10000);
      n.real_into("length_mm", &d.length_mm, 0, 100000);
      n.real_into("position_mm", &d.position_mm, -1e6, 1e6);
      pipe_run.dents.push_back(d);
    }
  }
  if (top.has("oval-stretches")) {
    pipe_run.oval_stretches.clear();
    for (const NodeReader &n : top.list("oval-stretches")) {
      n.only({"ovality", "angle_deg", "start_mm", "end_mm", "taper_mm"});
      OvalStretch o;
      n.real_into("ovality", &o.ovality, 0, 0.5);
      n.real_into("angle_deg", &o.angle_deg, -360, 360);
      n.real_into("start_mm", &o.start_mm, -1e6, 1e6);
      n.real_into("end_mm", &o.end_mm, -1e6, 1e6);
      if (!(o.end_mm > o.start_mm)) n.fail("end_mm", "must be greater than start_mm");
      if (n.has("taper_mm")) n.real_into("taper_mm", &o.taper_mm, 0, 0.5 * (o.end_mm - o.start_mm));
      pipe_run.oval_stretches.push_back(o);
    }
  }
  if (top.has("camera-pose")) {
    const auto pose = CameraPose::parse(top.text("camera-pose"));
    if (!pose) top.fail("camera-pose", "expected \"x,y,z,yaw,pitch,roll\" (mm, deg)");
    conveyor.camera = *pose;
  }
  if (top.has("plane-poses")) {
    /* each pose is a map of the plane-distance, plane-tilt-x, ... rows (absent: their default) */
    std::vector<std::string> pose_keys;
    SceneParams probe;
    for (const SceneParameter &row : scene_parameter_rows())
      if (row.lies_in(probe, &probe.plane.poses.front(), sizeof(PlanePose)))
        pose_keys.emplace_back(row.key);
    std::vector<PlanePose> poses;
    for (const NodeReader &n : top.list("plane-poses")) {
      n.only(pose_keys);
      SceneParams one;
      read_rows(n, &one);
      poses.push_back(one.plane.poses.front());
    }
    if (poses.empty()) top.fail("plane-poses", "needs at least one pose");
    plane.poses = poses;
  }
  if (top.has("plane-laser")) {
    const auto l = plane_laser_from_string(top.text("plane-laser"));
    if (!l) top.fail("plane-laser", "expected none, cone or line");
    plane.laser = *l;
  }
}

void SceneParams::validate() const {
  auto fail = [](const std::string &what) { throw std::invalid_argument(what); };
  if (!(camera.width > 0 && camera.height > 0 && camera.fx > 0 && camera.fy > 0))
    fail("camera: invalid intrinsics");
  if (plane.poses.empty()) fail("the scene needs at least one plane pose");
  /* the table's ranges, for every plane pose in turn (the rows address the first) */
  for (size_t i = 0; i < plane.poses.size(); ++i) {
    SceneParams one = *this;
    one.plane.poses = {plane.poses[i]};
    for (const SceneParameter &row : scene_parameter_rows()) {
      if (i > 0 && !row.lies_in(one, &one.plane.poses.front(), sizeof(PlanePose))) continue;
      if (const auto why = row.refusal(row.get(one)))
        fail(std::string(row.key) + (i > 0 ? " of plane pose " + std::to_string(i) : "") + " " +
             *why);
    }
  }
  if (kind == SceneKind::Pipe) {
    double ovality_max = pipe.ovality, dents = 0;
    for (const OvalStretch &o : pipe_run.oval_stretches) {
      if (!(o.ovality >= 0 && o.ovality <= 0.5)) fail("an oval stretch's ovality must be in [0, 0.5]");
      if (!(o.end_mm > o.start_mm)) fail("an oval stretch must end after its start");
      ovality_max = std::max(ovality_max, o.ovality);
    }
    for (const PipeDent &d : pipe_dents()) {
      if (!(d.depth_mm >= 0 && d.width_mm > 0 && d.length_mm >= 0))
        fail("a dent needs depth >= 0, width > 0 and length >= 0");
      dents += d.depth_mm;
    }
    /* the sum bounds overlapping dents */
    const double inner = pipe.radius_mm * (1 - ovality_max / 2) - dents;
    if (!(inner > 0)) fail("the dent is deeper than the pipe radius");
    /* the camera centre and the cone apex must be inside the (smallest) wall */
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(pipe.tilt_y_deg * kDeg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(pipe.tilt_x_deg * kDeg, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d origin(pipe.offset_x_mm, pipe.offset_y_mm, 0);
    for (const Eigen::Vector3d &p : {Eigen::Vector3d(Eigen::Vector3d::Zero()), cone.apex()}) {
      const Eigen::Vector3d q = r.transpose() * (p - origin);
      if (std::hypot(q.x(), q.y()) >= inner)
        fail("the sensor (camera centre or cone apex) is not inside the pipe: reduce the pipe "
             "offset/tilt or the dent, or enlarge the radius");
    }
  }
  if (kind == SceneKind::Conveyor || (kind == SceneKind::Plane && plane.laser == PlaneLaser::Line)) {
    if (!(conveyor.laser.origin_mm.z() > 0)) fail("the laser must be above the belt");
    if (!(conveyor.camera.position_mm.z() > 0)) fail("the camera must be above the belt");
  }
  for (const ConveyorObject &o : conveyor.objects) {
    if (!(o.height_mm > 0)) fail("object heights must be positive");
    if (o.type == ObjectType::Bottle) {
      if (!(o.radius_mm > 0)) fail("bottle radius must be positive");
      for (const Bud &b : o.buds)
        if (!(b.radius_mm > 0 && b.height_mm > 0) ||
            std::hypot(b.dx_mm, b.dy_mm) + b.radius_mm > o.radius_mm + 1e-9)
          fail("a bud must lie on its bottle's top");
    } else if (!(o.length_mm > 0 && o.width_mm > 0)) {
      fail("box and slab sizes must be positive");
    }
  }
  if (kind == SceneKind::Plane) {
    if ((plane.board.cols > 0) != (plane.board.rows > 0))
      fail("checkerboard needs both cols and rows (or neither)");
  }
}

size_t FrameTruth::point_count() const {
  size_t n = 0;
  for (const StripeCurve &c : curves) n += c.points.size();
  return n;
}

}  // namespace laser3d
