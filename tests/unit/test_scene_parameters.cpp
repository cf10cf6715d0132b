// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The scene parameter table (laser3d/simulation/scene_parameters.h) is the one definition of
 * every scalar scene parameter: each row reaches its SceneParams member through the scene file
 * and the truth structure, and nothing else; every SceneParams scalar has a row; a value out of
 * the row's range is refused by the scene file, the structure and validate() with the same
 * limit. (The property path: tests/elements/test_laserscenesrc.cpp.) */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/gst/scene_structure.h>
#include <laser3d/simulation/scene_parameters.h>

#include <gtest/gtest.h>

#include <gst/gst.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "test_util.h"

using namespace laser3d;

namespace {

std::string number(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::string write_yaml(const test::TempDir &dir, const std::string &body) {
  const std::string path = dir.file("scene.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\n" << body;
  return path;
}

/* Every row but `except` has the same value in a and b. */
void expect_other_rows_equal(const SceneParams &a, const SceneParams &b, const SceneParameter *except) {
  for (const SceneParameter &row : scene_parameter_rows())
    if (&row != except) {
      EXPECT_EQ(row.get(a), row.get(b)) << row.key << " changed with " << except->key;
    }
}

/* Bytes of [object, object + bytes) that no row reaches must be only tail padding. */
void expect_covered(SceneParams &p, const void *object, size_t bytes, size_t align, const char *what) {
  std::vector<bool> covered(bytes, false);
  for (const SceneParameter &row : scene_parameter_rows()) {
    if (!row.lies_in(p, object, bytes)) continue;
    const size_t at = size_t(static_cast<const char *>(row.address(p)) - static_cast<const char *>(object));
    for (size_t i = 0; i < row.size(); ++i) covered[at + i] = true;
  }
  size_t end = bytes;
  while (end > 0 && !covered[end - 1]) --end;
  EXPECT_LT(bytes - end, align) << what << ": members after the last row";
  for (size_t i = 0; i < end; ++i) EXPECT_TRUE(covered[i]) << what << ": byte " << i << " has no row";
}

}  // namespace

TEST(SceneParameters, RowsAreWellFormed) {
  std::set<std::string> keys;
  std::set<const void *> members;
  SceneParams p;
  for (const SceneParameter &row : scene_parameter_rows()) {
    EXPECT_TRUE(keys.insert(row.key).second) << "duplicate key " << row.key;
    EXPECT_TRUE(members.insert(row.address(p)).second) << row.key << " shares its member";
    EXPECT_EQ(find_scene_parameter(row.key), &row);
    EXPECT_LT(row.minimum, row.maximum) << row.key;
    EXPECT_TRUE(row.in_range(row.fallback)) << row.key << ": default out of range";
    const std::string blurb = row.blurb;
    EXPECT_EQ(blurb.back(), '.') << row.key << ": one sentence";
    EXPECT_EQ(blurb.find('.'), blurb.size() - 1) << row.key << ": one sentence";
    if (std::strlen(row.unit) > 0) {
      EXPECT_NE(blurb.find(row.unit), std::string::npos) << row.key << ": the blurb names the unit";
    }
  }
  EXPECT_EQ(find_scene_parameter("speed_mm_per_s"), nullptr);
}

/* The key -> member table written out by hand from the key names and the struct definitions
 * (scene.h, cone_model.h), not taken from scene_parameters.cpp: a row that reaches the wrong
 * member (pipe-offset-x setting offset_y_mm) or a key renamed in one place fails here. */
TEST(SceneParameters, EveryKeyReachesTheMemberItNames) {
  SceneParams p;
  const std::vector<std::pair<const char *, const void *>> expected = {
      {"speed", &p.speed_mm_s},
      {"cone-half-angle", &p.cone.half_angle_deg},
      {"cone-base-distance", &p.cone.tz_mm},
      {"cone-tx", &p.cone.tx_mm},
      {"cone-ty", &p.cone.ty_mm},
      {"cone-phi", &p.cone.phi_deg},
      {"cone-omega", &p.cone.omega_deg},
      {"occluded-start", &p.occlusion.start_deg},
      {"occluded-width", &p.occlusion.width_deg},
      {"pipe-radius", &p.pipe.radius_mm},
      {"pipe-offset-x", &p.pipe.offset_x_mm},
      {"pipe-offset-y", &p.pipe.offset_y_mm},
      {"pipe-tilt-x", &p.pipe.tilt_x_deg},
      {"pipe-tilt-y", &p.pipe.tilt_y_deg},
      {"pipe-ovality", &p.pipe.ovality},
      {"pipe-ovality-angle", &p.pipe.ovality_angle_deg},
      {"pipe-albedo", &p.pipe.albedo},
      {"dent-depth", &p.pipe.dent.depth_mm},
      {"dent-angle", &p.pipe.dent.angle_deg},
      {"dent-width", &p.pipe.dent.width_mm},
      {"dent-length", &p.pipe.dent.length_mm},
      {"dent-position", &p.pipe.dent.position_mm},
      {"laser-origin-x", &p.conveyor.laser.origin_mm.x()},
      {"laser-origin-y", &p.conveyor.laser.origin_mm.y()},
      {"laser-height", &p.conveyor.laser.origin_mm.z()},
      {"laser-tilt", &p.conveyor.laser.tilt_deg},
      {"laser-fan-angle", &p.conveyor.laser.fan_half_angle_deg},
      {"belt-albedo", &p.conveyor.belt_albedo},
      {"plane-distance", &p.plane.poses.front().distance_mm},
      {"plane-tilt-x", &p.plane.poses.front().tilt_x_deg},
      {"plane-tilt-y", &p.plane.poses.front().tilt_y_deg},
      {"plane-offset-x", &p.plane.poses.front().offset_x_mm},
      {"plane-offset-y", &p.plane.poses.front().offset_y_mm},
      {"plane-albedo", &p.plane.albedo},
      {"background-albedo", &p.plane.background_albedo},
      {"checkerboard-cols", &p.plane.board.cols},
      {"checkerboard-rows", &p.plane.board.rows},
      {"checkerboard-square", &p.plane.board.square_mm},
      {"checkerboard-margin", &p.plane.board.margin_mm},
      {"checkerboard-white", &p.plane.board.white_albedo},
      {"checkerboard-black", &p.plane.board.black_albedo},
      {"stripe-sigma", &p.image.stripe_sigma_px},
      {"peak-level", &p.image.peak_level},
      {"saturation", &p.image.saturation},
      {"ambient", &p.image.ambient},
      {"ambient-gradient-x", &p.image.ambient_gradient_x},
      {"ambient-gradient-y", &p.image.ambient_gradient_y},
      {"blur", &p.image.blur_px},
      {"speckle", &p.image.speckle},
      {"noise-sigma", &p.image.noise_sigma},
      {"spot-level", &p.image.spot_level},
      {"spot-sigma", &p.image.spot_sigma_px},
      {"glow-level", &p.image.glow_level},
      {"glow-radius", &p.image.glow_radius_px},
      {"seed", &p.image.seed},
  };
  std::set<std::string> listed;
  for (const auto &[key, member] : expected) {
    SCOPED_TRACE(key);
    listed.insert(key);
    const SceneParameter *row = find_scene_parameter(key);
    ASSERT_NE(row, nullptr) << "no row for " << key;
    EXPECT_EQ(row->address(p), member) << key << " reaches another member";
  }
  for (const SceneParameter &row : scene_parameter_rows())
    EXPECT_TRUE(listed.count(row.key)) << "row " << row.key << " is not in the hand-written list";
  EXPECT_EQ(listed.size(), expected.size()) << "a key listed twice";
}

/* A new scalar in one of these structs without a row fails here: it would be reachable by one
 * path (the one that sets it by hand) and not the others. */
TEST(SceneParameters, EveryScalarMemberHasARow) {
  SceneParams p;
  expect_covered(p, &p.cone, sizeof p.cone, alignof(ConeSensor), "ConeSensor");
  expect_covered(p, &p.occlusion, sizeof p.occlusion, alignof(ConeOcclusion), "ConeOcclusion");
  expect_covered(p, &p.pipe, sizeof p.pipe, alignof(PipeParams), "PipeParams");
  expect_covered(p, &p.image, sizeof p.image, alignof(ImageModel), "ImageModel");
  expect_covered(p, &p.conveyor.laser, sizeof p.conveyor.laser, alignof(LineLaser), "LineLaser");
  expect_covered(p, &p.plane.board, sizeof p.plane.board, alignof(Checkerboard), "Checkerboard");
  expect_covered(p, &p.plane.poses.front(), sizeof(PlanePose), alignof(PlanePose), "PlanePose");
  for (const void *member : {static_cast<const void *>(&p.speed_mm_s),
                             static_cast<const void *>(&p.conveyor.belt_albedo),
                             static_cast<const void *>(&p.plane.albedo),
                             static_cast<const void *>(&p.plane.background_albedo)}) {
    bool found = false;
    for (const SceneParameter &row : scene_parameter_rows()) found |= row.address(p) == member;
    EXPECT_TRUE(found) << "a SceneParams scalar without a row";
  }
}

TEST(SceneParameters, EveryRowRoundTripsTheSceneFileAndTheStructure) {
  test::TempDir dir;
  for (const SceneParameter &row : scene_parameter_rows()) {
    SCOPED_TRACE(row.key);
    const double v = test::scene_parameter_test_value(row);
    ASSERT_NE(v, row.get(SceneParams::defaults(SceneKind::Pipe)));
    /* scene file: the key sets this member and no other */
    const SceneParams base = SceneParams::defaults(SceneKind::Pipe);
    SceneParams from_file = base;
    from_file.load_scene_file(write_yaml(dir, std::string(row.key) + ": " + number(v) + "\n"));
    EXPECT_EQ(row.get(from_file), v);
    expect_other_rows_equal(from_file, base, &row);
    /* structure: written and read under the same name, exactly */
    GstStructure *s = gst_structure_new_empty("laserscene-truth");
    scene_params_to_structure(from_file, s);
    EXPECT_TRUE(gst_structure_has_field(s, row.key));
    const SceneParams back = scene_params_from_structure(s);
    gst_structure_free(s);
    EXPECT_EQ(row.get(back), v);
    expect_other_rows_equal(back, from_file, &row);
  }
  /* a pose of the plane-poses list takes the plane-* keys */
  SceneParams p;
  p.load_scene_file(write_yaml(dir, "plane-poses: [ { plane-distance: 250, plane-tilt-y: 7 }, "
                                    "{ plane-offset-x: -12 } ]\n"));
  ASSERT_EQ(p.plane.poses.size(), 2u);
  EXPECT_EQ(p.plane.poses[0].distance_mm, 250);
  EXPECT_EQ(p.plane.poses[0].tilt_y_deg, 7);
  EXPECT_EQ(p.plane.poses[1].distance_mm, 300) << "absent keys: the default pose";
  EXPECT_EQ(p.plane.poses[1].offset_x_mm, -12);
}

TEST(SceneParameters, OutOfRangeIsRefusedEverywhereWithTheSameLimit) {
  test::TempDir dir;
  for (const SceneParameter &row : scene_parameter_rows()) {
    SCOPED_TRACE(row.key);
    const double margin = std::max(1.0, 0.1 * (row.maximum - row.minimum));
    for (double bad : {row.minimum - margin, row.maximum + margin}) {
      if (row.type != SceneParameterType::Real) bad = std::round(bad); /* an integer out of range */
      const auto why = row.refusal(bad);
      ASSERT_TRUE(why.has_value());
      EXPECT_NE(why->find("[" + number(row.minimum) + ", " + number(row.maximum) + "]"),
                std::string::npos) << *why;
      const bool representable =
          row.type == SceneParameterType::Real ||
          (row.type == SceneParameterType::Int && bad >= INT32_MIN && bad <= INT32_MAX) ||
          (row.type == SceneParameterType::UInt && bad >= 0 && bad <= UINT32_MAX);
      /* a scene file's integers are cv::FileStorage's, 32-bit signed */
      const bool in_file = row.type == SceneParameterType::Real || (bad >= INT32_MIN && bad <= INT32_MAX);
      /* scene file */
      SceneParams p = SceneParams::defaults(SceneKind::Pipe);
      try {
        p.load_scene_file(write_yaml(dir, std::string(row.key) + ": " + number(bad) + "\n"));
        ADD_FAILURE() << "scene file accepted " << bad;
      } catch (const CalibrationError &e) {
        EXPECT_EQ(e.key(), row.key);
        if (representable && in_file) {
          EXPECT_NE(std::string(e.what()).find(*why), std::string::npos) << e.what();
        }
      }
      if (!representable) continue; /* uint seed: every uint is in range */
      /* validate() */
      SceneParams q = SceneParams::defaults(SceneKind::Pipe);
      row.set(q, bad);
      try {
        q.validate();
        ADD_FAILURE() << "validate() accepted " << bad;
      } catch (const std::invalid_argument &e) {
        EXPECT_EQ(std::string(e.what()), std::string(row.key) + " " + *why);
      }
      /* structure */
      GstStructure *s = gst_structure_new_empty("laserscene-truth");
      scene_params_to_structure(SceneParams::defaults(SceneKind::Pipe), s);
      if (row.type == SceneParameterType::Real)
        gst_structure_set(s, row.key, G_TYPE_DOUBLE, bad, nullptr);
      else if (row.type == SceneParameterType::UInt)
        gst_structure_set(s, row.key, G_TYPE_UINT, guint(bad), nullptr);
      else
        gst_structure_set(s, row.key, G_TYPE_INT, int(bad), nullptr);
      try {
        scene_params_from_structure(s);
        ADD_FAILURE() << "structure accepted " << bad;
      } catch (const std::invalid_argument &e) {
        EXPECT_NE(std::string(e.what()).find(row.key), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(*why), std::string::npos) << e.what();
      }
      gst_structure_free(s);
    }
    /* the limits themselves are accepted, by every path, and kept exactly (not only by
     * refusal(): by the scene file, validate() and the structure) */
    for (const double edge : {row.minimum, row.maximum}) {
      EXPECT_FALSE(row.refusal(edge)) << edge;
      const bool representable =
          row.type == SceneParameterType::Real ||
          (row.type == SceneParameterType::Int && edge >= INT32_MIN && edge <= INT32_MAX) ||
          (row.type == SceneParameterType::UInt && edge >= 0 && edge <= UINT32_MAX);
      if (!representable) continue;
      SceneParams from_file = SceneParams::defaults(SceneKind::Pipe);
      EXPECT_NO_THROW(from_file.load_scene_file(write_yaml(dir, std::string(row.key) + ": " + number(edge) + "\n")))
          << "scene file refused the limit " << edge;
      EXPECT_EQ(row.get(from_file), edge) << "scene file";
      SceneParams q = SceneParams::defaults(SceneKind::Pipe);
      row.set(q, edge);
      EXPECT_EQ(row.get(q), edge);
      try {
        q.validate();
      } catch (const std::invalid_argument &e) {
        /* a limit may be inconsistent with the other defaults (the sensor outside a 5 mm pipe):
         * then the reason names another check, never this row's range */
        EXPECT_EQ(std::string(e.what()).find(*row.refusal(edge > row.minimum ? row.maximum + 1 : row.minimum - 1)),
                  std::string::npos)
            << "validate() refused the limit " << edge << " as out of range: " << e.what();
      }
      if (row.type == SceneParameterType::Real) {
        GstStructure *s = gst_structure_new_empty("laserscene-truth");
        scene_params_to_structure(SceneParams::defaults(SceneKind::Pipe), s);
        gst_structure_set(s, row.key, G_TYPE_DOUBLE, edge, nullptr);
        try {
          EXPECT_EQ(row.get(scene_params_from_structure(s)), edge) << "structure";
        } catch (const std::invalid_argument &e) {
          EXPECT_EQ(std::string(e.what()).find(row.key), std::string::npos)
              << "structure refused the limit " << edge << ": " << e.what();
        }
        gst_structure_free(s);
      }
    }
  }
  /* a later plane pose is checked too */
  SceneParams p = SceneParams::defaults(SceneKind::Plane);
  p.plane.poses.push_back(PlanePose{});
  p.plane.poses.back().tilt_x_deg = 86;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(SceneParameters, UnknownKeysAreErrors) {
  test::TempDir dir;
  for (const char *body : {"pipe: { radius_mm: 40 }\n", "laser-origin-z: 400\n", "board-square: 20\n",
                           "plane-poses: [ { distance_mm: 300 } ]\n"}) {
    SceneParams p;
    EXPECT_THROW(p.load_scene_file(write_yaml(dir, body)), CalibrationError) << body;
  }
}
