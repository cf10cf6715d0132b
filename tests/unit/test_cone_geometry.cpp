/* The cone sensor model (002 eq. 3-10): the exact ray-cone intersection against the aligned
 * closed form of eq. 10, points on the cone satisfy eq. 5, sensor files round-trip. */
#include <laser3d/calib_file.h>
#include <laser3d/cone_model.h>

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

using laser3d::ConeSensor;

namespace {

TEST(ConeModel, ExactIntersectionMatchesEquation10WhenAligned) {
  const ConeSensor s = ConeSensor::pirate_aligned();
  const double f = 375.5;
  for (double r_c = 130; r_c < 330; r_c += 7.3) {
    const auto closed = laser3d::triangulate_aligned(s, r_c, f);
    ASSERT_TRUE(closed);
    for (double theta = 0; theta < 2 * M_PI; theta += 0.7) {
      const Eigen::Vector3d ray(r_c * std::cos(theta) / f, r_c * std::sin(theta) / f, 1.0);
      const auto p = s.intersect_camera_ray(ray);
      ASSERT_TRUE(p);
      EXPECT_NEAR(p->z(), closed->depth_mm, 1e-9);
      EXPECT_NEAR(std::hypot(p->x(), p->y()), closed->radius_mm, 1e-9);
    }
  }
}

TEST(ConeModel, IntersectionLiesOnTheConeWhenMisaligned) {
  const ConeSensor s = ConeSensor::pirate_prototype();
  for (double theta = 0; theta < 2 * M_PI; theta += 0.1) {
    const Eigen::Vector3d ray(0.5 * std::cos(theta), 0.45 * std::sin(theta), 1.0);
    const auto p = s.intersect_camera_ray(ray);
    ASSERT_TRUE(p);
    const Eigen::Vector3d q = s.to_projector(*p);
    EXPECT_NEAR(std::hypot(q.x(), q.y()), q.z() * s.tan_alpha(), 1e-9) << "eq. 5";
    EXPECT_GT(q.z(), 0);
    EXPECT_NEAR(s.cone_residual(*p), 0, 1e-9);
  }
  /* a ray along the cone axis never meets the lit cone */
  EXPECT_FALSE(s.intersect_camera_ray(s.axis()));
}

TEST(ConeModel, GeneratorsStartAtTheApexAndLieOnTheCone) {
  const ConeSensor s = ConeSensor::pirate_prototype();
  for (double theta = 0; theta < 2 * M_PI; theta += 0.3) {
    const Eigen::Vector3d p = s.apex() + 120.0 * s.generator(theta);
    EXPECT_NEAR(s.cone_residual(p), 0, 1e-9);
  }
  EXPECT_LT(s.cone_residual(Eigen::Vector3d::Zero()), 0) << "camera centre inside the cone";
  EXPECT_NEAR(s.apex().z(), -76.3, 0.1);
}

TEST(ConeModel, SensorFileRoundTripAndErrors) {
  laser3d::test::TempDir dir;
  const ConeSensor s = ConeSensor::pirate_prototype();
  s.save(dir.file("sensor.yaml"));
  const ConeSensor r = ConeSensor::load(dir.file("sensor.yaml"));
  EXPECT_EQ(r.half_angle_deg, s.half_angle_deg);
  EXPECT_EQ(r.tz_mm, s.tz_mm);
  EXPECT_EQ(r.tx_mm, s.tx_mm);
  EXPECT_EQ(r.omega_deg, s.omega_deg);
  FILE *f = fopen(dir.file("bad.yaml").c_str(), "w");
  fputs("%YAML:1.0\n---\ncone_half_angle_deg: 17.4\n", f);
  fclose(f);
  try {
    ConeSensor::load(dir.file("bad.yaml"));
    ADD_FAILURE() << "missing base distance must fail";
  } catch (const laser3d::CalibrationError &e) {
    EXPECT_EQ(e.key(), "base_distance_tz_mm");
  }
}

}  // namespace
