// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "scene_structure.h"

#include "gst_util.h"

#include <laser3d/simulation/scene_parameters.h>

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
      s, "scene", G_TYPE_STRING, to_string(p.kind),
      /* camera */
      "camera-width", G_TYPE_INT, p.camera.width, "camera-height", G_TYPE_INT, p.camera.height,
      "camera-fx", G_TYPE_DOUBLE, p.camera.fx, "camera-fy", G_TYPE_DOUBLE, p.camera.fy, "camera-cx",
      G_TYPE_DOUBLE, p.camera.cx, "camera-cy", G_TYPE_DOUBLE, p.camera.cy, "camera-lens",
      G_TYPE_STRING, p.camera.lens == LensModel::Fisheye ? "fisheye" : "pinhole", "camera-pose",
      G_TYPE_STRING, p.conveyor.camera.to_text().c_str(), "plane-poses", G_TYPE_STRING,
      PlanePose::to_text(p.plane.poses).c_str(), "plane-laser", G_TYPE_STRING,
      to_string(p.plane.laser), nullptr);
  /* every scalar of the parameter table, under its property name */
  for (const SceneParameter &row : scene_parameter_rows()) {
    switch (row.type) {
      case SceneParameterType::Real:
        gst_structure_set(s, row.key, G_TYPE_DOUBLE, row.get(p), nullptr);
        break;
      case SceneParameterType::Int:
        gst_structure_set(s, row.key, G_TYPE_INT, int(row.get(p)), nullptr);
        break;
      case SceneParameterType::UInt:
        gst_structure_set(s, row.key, G_TYPE_UINT, guint(row.get(p)), nullptr);
        break;
    }
  }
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
  /* the run's extra dents (5 values each) and oval stretches (5 values each) */
  std::vector<double> dents, stretches;
  for (const PipeDent &d : p.pipe_run.dents)
    dents.insert(dents.end(), {d.depth_mm, d.angle_deg, d.width_mm, d.length_mm, d.position_mm});
  for (const OvalStretch &o : p.pipe_run.oval_stretches)
    stretches.insert(stretches.end(), {o.ovality, o.angle_deg, o.start_mm, o.end_mm, o.taper_mm});
  set_double_array(s, "dents", dents.data(), int(dents.size()));
  set_double_array(s, "oval-stretches", stretches.data(), int(stretches.size()));
}

SceneParams scene_params_from_structure(const GstStructure *s) {
  SceneParams p;
  const auto kind = scene_kind_from_string(get_string(s, "scene"));
  if (!kind) throw std::invalid_argument("laserscene-truth: unknown scene");
  p.kind = *kind;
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
  const auto pose = CameraPose::parse(get_string(s, "camera-pose"));
  if (!pose) throw std::invalid_argument("laserscene-truth: malformed camera-pose");
  p.conveyor.camera = *pose;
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
  /* absent in structures written before runs existed: none */
  if (gst_structure_has_field(s, "dents")) {
    const std::vector<double> dents = get_double_array(s, "dents");
    if (dents.size() % 5) throw std::invalid_argument("laserscene-truth: dents: 5 values per dent");
    for (size_t i = 0; i + 4 < dents.size(); i += 5)
      p.pipe_run.dents.push_back(PipeDent{dents[i], dents[i + 1], dents[i + 2], dents[i + 3], dents[i + 4]});
  }
  if (gst_structure_has_field(s, "oval-stretches")) {
    const std::vector<double> st = get_double_array(s, "oval-stretches");
    if (st.size() % 5)
      throw std::invalid_argument("laserscene-truth: oval-stretches: 5 values per stretch");
    for (size_t i = 0; i + 4 < st.size(); i += 5)
      p.pipe_run.oval_stretches.push_back(
          OvalStretch{st[i], st[i + 1], st[i + 2], st[i + 3], st[i + 4]});
  }
  const auto poses = PlanePose::parse_list(get_string(s, "plane-poses"));
  if (!poses) throw std::invalid_argument("laserscene-truth: malformed plane-poses");
  p.plane.poses = *poses;
  const auto laser = plane_laser_from_string(get_string(s, "plane-laser"));
  if (!laser) throw std::invalid_argument("laserscene-truth: unknown plane-laser");
  p.plane.laser = *laser;
  /* the table's scalars after the pose list: the plane-* rows address its first pose */
  for (const SceneParameter &row : scene_parameter_rows()) {
    double v = 0;
    switch (row.type) {
      case SceneParameterType::Real: v = get_double(s, row.key); break;
      case SceneParameterType::Int: v = get_int(s, row.key); break;
      case SceneParameterType::UInt: {
        guint u = 0;
        if (!gst_structure_get_uint(s, row.key, &u))
          throw std::invalid_argument(std::string("laserscene-truth: missing or non-uint field '") +
                                      row.key + "'");
        v = u;
        break;
      }
    }
    if (const auto why = row.refusal(v))
      throw std::invalid_argument(std::string("laserscene-truth: field '") + row.key + "' " + *why);
    row.set(p, v);
  }
  return p;
}

}  // namespace laser3d
