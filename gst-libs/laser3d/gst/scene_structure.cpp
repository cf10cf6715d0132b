#include "scene_structure.h"

#include "gst_util.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace laser3d {

namespace {

double get_double(const GstStructure *s, const char *field) {
  double v = 0;
  if (!gst_structure_get_double(s, field, &v))
    throw std::invalid_argument(std::string("laserscene-truth: missing or non-double field '") +
                                field + "'");
  return v;
}

int get_int(const GstStructure *s, const char *field) {
  int v = 0;
  if (!gst_structure_get_int(s, field, &v))
    throw std::invalid_argument(std::string("laserscene-truth: missing or non-int field '") +
                                field + "'");
  return v;
}

std::string get_string(const GstStructure *s, const char *field) {
  const gchar *v = gst_structure_get_string(s, field);
  if (!v)
    throw std::invalid_argument(std::string("laserscene-truth: missing string field '") + field +
                                "'");
  return v;
}

void set_double_array(GstStructure *s, const char *field, const double *values, int n) {
  set_structure_doubles(s, field, values, size_t(n));
}

std::vector<double> get_double_array(const GstStructure *s, const char *field) {
  std::vector<double> out;
  if (!get_structure_doubles(s, field, &out))
    throw std::invalid_argument(std::string("laserscene-truth: missing or non-double array field '") +
                                field + "'");
  return out;
}

GstStructure *object_structure(const ConveyorObject &o) {
  GstStructure *s = gst_structure_new("object", "type", G_TYPE_STRING, to_string(o.type), "x",
                                      G_TYPE_DOUBLE, o.x_mm, "y", G_TYPE_DOUBLE, o.y_mm, "length",
                                      G_TYPE_DOUBLE, o.length_mm, "width", G_TYPE_DOUBLE,
                                      o.width_mm, "height", G_TYPE_DOUBLE, o.height_mm, "yaw",
                                      G_TYPE_DOUBLE, o.yaw_deg, "radius", G_TYPE_DOUBLE,
                                      o.radius_mm, "albedo", G_TYPE_DOUBLE, o.albedo, nullptr);
  std::vector<double> buds;
  for (const Bud &b : o.buds) buds.insert(buds.end(), {b.dx_mm, b.dy_mm, b.radius_mm, b.height_mm});
  set_double_array(s, "buds", buds.data(), int(buds.size()));
  return s;
}

ConveyorObject object_from_structure(const GstStructure *s) {
  ConveyorObject o;
  const auto type = object_type_from_string(get_string(s, "type"));
  if (!type) throw std::invalid_argument("laserscene-truth: unknown object type");
  o.type = *type;
  o.x_mm = get_double(s, "x");
  o.y_mm = get_double(s, "y");
  o.length_mm = get_double(s, "length");
  o.width_mm = get_double(s, "width");
  o.height_mm = get_double(s, "height");
  o.yaw_deg = get_double(s, "yaw");
  o.radius_mm = get_double(s, "radius");
  o.albedo = get_double(s, "albedo");
  const std::vector<double> buds = get_double_array(s, "buds");
  if (buds.size() % 4) throw std::invalid_argument("laserscene-truth: buds: 4 values per bud");
  for (size_t i = 0; i + 3 < buds.size(); i += 4)
    o.buds.push_back(Bud{buds[i], buds[i + 1], buds[i + 2], buds[i + 3]});
  return o;
}

}  // namespace

void scene_params_to_structure(const SceneParams &params, GstStructure *s) {
  const SceneParams &p = params;
  gst_structure_set(
      s, "scene", G_TYPE_STRING, to_string(p.kind), "speed", G_TYPE_DOUBLE, p.speed_mm_s,
      /* camera */
      "camera-width", G_TYPE_INT, p.camera.width, "camera-height", G_TYPE_INT, p.camera.height,
      "camera-fx", G_TYPE_DOUBLE, p.camera.fx, "camera-fy", G_TYPE_DOUBLE, p.camera.fy, "camera-cx",
      G_TYPE_DOUBLE, p.camera.cx, "camera-cy", G_TYPE_DOUBLE, p.camera.cy, "camera-lens",
      G_TYPE_STRING, p.camera.lens == LensModel::Fisheye ? "fisheye" : "pinhole",
      /* cone sensor */
      "cone-half-angle", G_TYPE_DOUBLE, p.cone.half_angle_deg, "cone-tz", G_TYPE_DOUBLE,
      p.cone.tz_mm, "cone-tx", G_TYPE_DOUBLE, p.cone.tx_mm, "cone-ty", G_TYPE_DOUBLE, p.cone.ty_mm,
      "cone-phi", G_TYPE_DOUBLE, p.cone.phi_deg, "cone-omega", G_TYPE_DOUBLE, p.cone.omega_deg,
      "occluded-start", G_TYPE_DOUBLE, p.occlusion.start_deg, "occluded-width", G_TYPE_DOUBLE,
      p.occlusion.width_deg,
      /* pipe */
      "pipe-radius", G_TYPE_DOUBLE, p.pipe.radius_mm, "pipe-offset-x", G_TYPE_DOUBLE,
      p.pipe.offset_x_mm, "pipe-offset-y", G_TYPE_DOUBLE, p.pipe.offset_y_mm, "pipe-tilt-x",
      G_TYPE_DOUBLE, p.pipe.tilt_x_deg, "pipe-tilt-y", G_TYPE_DOUBLE, p.pipe.tilt_y_deg,
      "pipe-ovality", G_TYPE_DOUBLE, p.pipe.ovality, "pipe-ovality-angle", G_TYPE_DOUBLE,
      p.pipe.ovality_angle_deg, "pipe-albedo", G_TYPE_DOUBLE, p.pipe.albedo, "dent-depth",
      G_TYPE_DOUBLE, p.pipe.dent.depth_mm, "dent-angle", G_TYPE_DOUBLE, p.pipe.dent.angle_deg,
      "dent-width", G_TYPE_DOUBLE, p.pipe.dent.width_mm, "dent-length", G_TYPE_DOUBLE,
      p.pipe.dent.length_mm, "dent-position", G_TYPE_DOUBLE, p.pipe.dent.position_mm,
      /* conveyor */
      "laser-origin-x", G_TYPE_DOUBLE, p.conveyor.laser.origin_mm.x(), "laser-origin-y",
      G_TYPE_DOUBLE, p.conveyor.laser.origin_mm.y(), "laser-origin-z", G_TYPE_DOUBLE,
      p.conveyor.laser.origin_mm.z(), "laser-tilt", G_TYPE_DOUBLE, p.conveyor.laser.tilt_deg,
      "laser-fan-half-angle", G_TYPE_DOUBLE, p.conveyor.laser.fan_half_angle_deg, "camera-pose",
      G_TYPE_STRING, p.conveyor.camera.to_text().c_str(), "belt-albedo", G_TYPE_DOUBLE,
      p.conveyor.belt_albedo,
      /* plane */
      "plane-poses", G_TYPE_STRING, PlanePose::to_text(p.plane.poses).c_str(), "plane-laser",
      G_TYPE_STRING, to_string(p.plane.laser), "plane-albedo", G_TYPE_DOUBLE, p.plane.albedo,
      "background-albedo", G_TYPE_DOUBLE, p.plane.background_albedo, "board-cols", G_TYPE_INT,
      p.plane.board.cols, "board-rows", G_TYPE_INT, p.plane.board.rows, "board-square",
      G_TYPE_DOUBLE, p.plane.board.square_mm, "board-margin", G_TYPE_DOUBLE, p.plane.board.margin_mm,
      "board-white", G_TYPE_DOUBLE, p.plane.board.white_albedo, "board-black", G_TYPE_DOUBLE,
      p.plane.board.black_albedo,
      /* image model */
      "stripe-sigma", G_TYPE_DOUBLE, p.image.stripe_sigma_px, "peak-level", G_TYPE_DOUBLE,
      p.image.peak_level, "saturation", G_TYPE_DOUBLE, p.image.saturation, "ambient", G_TYPE_DOUBLE,
      p.image.ambient, "ambient-gradient-x", G_TYPE_DOUBLE, p.image.ambient_gradient_x,
      "ambient-gradient-y", G_TYPE_DOUBLE, p.image.ambient_gradient_y, "blur", G_TYPE_DOUBLE, p.image.blur_px, "speckle", G_TYPE_DOUBLE,
      p.image.speckle, "noise-sigma", G_TYPE_DOUBLE, p.image.noise_sigma, "spot-level",
      G_TYPE_DOUBLE, p.image.spot_level, "spot-sigma", G_TYPE_DOUBLE, p.image.spot_sigma_px,
      "glow-level", G_TYPE_DOUBLE, p.image.glow_level, "glow-radius", G_TYPE_DOUBLE,
      p.image.glow_radius_px, "seed", G_TYPE_UINT, p.image.seed, nullptr);
  set_double_array(s, "camera-distortion", p.camera.dist.data(),
                   p.camera.lens == LensModel::Fisheye ? 4 : p.camera.num_coefficients);
  GValue objects = G_VALUE_INIT;
  gst_value_array_init(&objects, guint(p.conveyor.objects.size()));
  for (const ConveyorObject &o : p.conveyor.objects) {
    GValue v = G_VALUE_INIT;
    g_value_init(&v, GST_TYPE_STRUCTURE);
    g_value_take_boxed(&v, object_structure(o));
    gst_value_array_append_and_take_value(&objects, &v);
  }
  gst_structure_take_value(s, "objects", &objects);
}

SceneParams scene_params_from_structure(const GstStructure *s) {
  SceneParams p;
  const auto kind = scene_kind_from_string(get_string(s, "scene"));
  if (!kind) throw std::invalid_argument("laserscene-truth: unknown scene");
  p.kind = *kind;
  p.speed_mm_s = get_double(s, "speed");
  CameraModel &c = p.camera;
  c.width = get_int(s, "camera-width");
  c.height = get_int(s, "camera-height");
  c.fx = get_double(s, "camera-fx");
  c.fy = get_double(s, "camera-fy");
  c.cx = get_double(s, "camera-cx");
  c.cy = get_double(s, "camera-cy");
  c.lens = get_string(s, "camera-lens") == "fisheye" ? LensModel::Fisheye : LensModel::Pinhole;
  const std::vector<double> dist = get_double_array(s, "camera-distortion");
  if (dist.size() != 4 && dist.size() != 5 && dist.size() != 8)
    throw std::invalid_argument("laserscene-truth: camera-distortion needs 4, 5 or 8 values");
  c.dist.fill(0);
  for (size_t i = 0; i < dist.size(); ++i) c.dist[i] = dist[i];
  c.num_coefficients = int(dist.size());
  p.cone.half_angle_deg = get_double(s, "cone-half-angle");
  p.cone.tz_mm = get_double(s, "cone-tz");
  p.cone.tx_mm = get_double(s, "cone-tx");
  p.cone.ty_mm = get_double(s, "cone-ty");
  p.cone.phi_deg = get_double(s, "cone-phi");
  p.cone.omega_deg = get_double(s, "cone-omega");
  p.occlusion.start_deg = get_double(s, "occluded-start");
  p.occlusion.width_deg = get_double(s, "occluded-width");
  p.pipe.radius_mm = get_double(s, "pipe-radius");
  p.pipe.offset_x_mm = get_double(s, "pipe-offset-x");
  p.pipe.offset_y_mm = get_double(s, "pipe-offset-y");
  p.pipe.tilt_x_deg = get_double(s, "pipe-tilt-x");
  p.pipe.tilt_y_deg = get_double(s, "pipe-tilt-y");
  p.pipe.ovality = get_double(s, "pipe-ovality");
  p.pipe.ovality_angle_deg = get_double(s, "pipe-ovality-angle");
  p.pipe.albedo = get_double(s, "pipe-albedo");
  p.pipe.dent.depth_mm = get_double(s, "dent-depth");
  p.pipe.dent.angle_deg = get_double(s, "dent-angle");
  p.pipe.dent.width_mm = get_double(s, "dent-width");
  p.pipe.dent.length_mm = get_double(s, "dent-length");
  p.pipe.dent.position_mm = get_double(s, "dent-position");
  p.conveyor.laser.origin_mm = {get_double(s, "laser-origin-x"), get_double(s, "laser-origin-y"),
                                get_double(s, "laser-origin-z")};
  p.conveyor.laser.tilt_deg = get_double(s, "laser-tilt");
  p.conveyor.laser.fan_half_angle_deg = get_double(s, "laser-fan-half-angle");
  const auto pose = CameraPose::parse(get_string(s, "camera-pose"));
  if (!pose) throw std::invalid_argument("laserscene-truth: malformed camera-pose");
  p.conveyor.camera = *pose;
  p.conveyor.belt_albedo = get_double(s, "belt-albedo");
  const GValue *objects = gst_structure_get_value(s, "objects");
  if (!objects || !GST_VALUE_HOLDS_ARRAY(objects))
    throw std::invalid_argument("laserscene-truth: missing array field 'objects'");
  p.conveyor.objects.clear();
  for (guint i = 0; i < gst_value_array_get_size(objects); ++i) {
    const GValue *v = gst_value_array_get_value(objects, i);
    if (!GST_VALUE_HOLDS_STRUCTURE(v))
      throw std::invalid_argument("laserscene-truth: 'objects' holds a non-structure");
    p.conveyor.objects.push_back(object_from_structure(gst_value_get_structure(v)));
  }
  const auto poses = PlanePose::parse_list(get_string(s, "plane-poses"));
  if (!poses) throw std::invalid_argument("laserscene-truth: malformed plane-poses");
  p.plane.poses = *poses;
  const auto laser = plane_laser_from_string(get_string(s, "plane-laser"));
  if (!laser) throw std::invalid_argument("laserscene-truth: unknown plane-laser");
  p.plane.laser = *laser;
  p.plane.albedo = get_double(s, "plane-albedo");
  p.plane.background_albedo = get_double(s, "background-albedo");
  p.plane.board.cols = get_int(s, "board-cols");
  p.plane.board.rows = get_int(s, "board-rows");
  p.plane.board.square_mm = get_double(s, "board-square");
  p.plane.board.margin_mm = get_double(s, "board-margin");
  p.plane.board.white_albedo = get_double(s, "board-white");
  p.plane.board.black_albedo = get_double(s, "board-black");
  ImageModel &m = p.image;
  m.stripe_sigma_px = get_double(s, "stripe-sigma");
  m.peak_level = get_double(s, "peak-level");
  m.saturation = get_double(s, "saturation");
  m.ambient = get_double(s, "ambient");
  m.ambient_gradient_x = get_double(s, "ambient-gradient-x");
  m.ambient_gradient_y = get_double(s, "ambient-gradient-y");
  m.blur_px = get_double(s, "blur");
  m.speckle = get_double(s, "speckle");
  m.noise_sigma = get_double(s, "noise-sigma");
  m.spot_level = get_double(s, "spot-level");
  m.spot_sigma_px = get_double(s, "spot-sigma");
  m.glow_level = get_double(s, "glow-level");
  m.glow_radius_px = get_double(s, "glow-radius");
  guint seed = 0;
  if (!gst_structure_get_uint(s, "seed", &seed))
    throw std::invalid_argument("laserscene-truth: missing or non-uint field 'seed'");
  m.seed = seed;
  return p;
}

}  // namespace laser3d
