/* The design calculator (cone_design.h, 002 eq. 13-17) reproduces the document's figures from
 * Table I (f_c = 375.5 px, alpha = 17.4 deg = half of the 34.8 deg fan, t_z = 76.3 mm, 640x480):
 * the 46.8 mm minimum full-circle radius, 194 deg of a 37.8 mm pipe, and the ~0.35 mm
 * resolution; eq. 13/14 are checked against numerical derivatives of eq. 10. */
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/cone_design.h>
#include <laser3d/geometry/cone_model.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace laser3d;

namespace {


TEST(ConeDesign, FieldOfViewIsEquation15) {
  const ConeDesign d = ConeDesign::pirate();
  EXPECT_NEAR(field_of_view_deg(480, d.focal_px), 2 * std::atan(240 / 375.5) / kDeg, 1e-12);
  EXPECT_NEAR(field_of_view_deg(480, d.focal_px), 65.17, 0.01);
  EXPECT_NEAR(field_of_view_deg(640, d.focal_px), 80.875, 0.001);
}

TEST(ConeDesign, MinimumFullCircleRadiusIs46_8mm) {
  const ConeDesign d = ConeDesign::pirate();
  const auto r = min_full_circle_radius_mm(d);
  ASSERT_TRUE(r);
  /* eq. 16 with v from N_v = 480: tan(a) tan(v/2) / (tan(v/2) - tan(a)) t_z = 46.92 mm; the
   * document prints 46.8 mm (docs/design-calculator.md) */
  EXPECT_NEAR(*r, 46.8, 0.15);
  const double t = std::tan(17.4 * kDeg), h = 240 / 375.5;
  EXPECT_NEAR(*r, t * h / (h - t) * 76.3, 1e-9);
  /* eq. 17 */
  EXPECT_NEAR(min_depth_mm(d, *r), *r / t - 76.3, 1e-12);
  /* the ring of that pipe touches the top and bottom edges exactly: 240 px */
  const auto r_c = ring_radius_px(d, *r);
  ASSERT_TRUE(r_c);
  EXPECT_NEAR(*r_c, 240.0, 1e-9);
  EXPECT_NEAR(visible_arc_deg(d, *r + 0.01), 360.0, 1e-9);
  EXPECT_LT(visible_arc_deg(d, *r - 0.5), 360.0);
  /* read as the half angle, Table I's 34.8 deg would give no minimum at all (alpha > v / 2) */
  ConeDesign printed = d;
  printed.half_angle_deg = 34.8;
  EXPECT_FALSE(min_full_circle_radius_mm(printed));
}

TEST(ConeDesign, VisibleArcOfThe37_8mmPipeIs194Degrees) {
  const ConeDesign d = ConeDesign::pirate();
  /* 37.8 mm is eq. 16 with the full width (N_u = 640): the ring then just fits between the left
   * and right edges and the top and bottom cut it */
  const auto r = min_radius_horizontal_mm(d);
  ASSERT_TRUE(r);
  EXPECT_NEAR(*r, 37.8, 0.05);
  EXPECT_NEAR(visible_arc_deg(d, *r), 194.0, 0.5);
  /* analytically: 4 asin(240 / 320) */
  EXPECT_NEAR(visible_arc_deg(d, *r), 4 * std::asin(240.0 / 320.0) / kDeg, 0.01);
  /* at exactly 37.8 mm the ring (320.26 px) overhangs the sides by 0.26 px: 185 deg remain */
  EXPECT_NEAR(*ring_radius_px(d, 37.8), 320.26, 0.005);
  EXPECT_NEAR(visible_arc_deg(d, 37.8), 184.9, 0.1);
  /* a pipe whose ring misses the frame entirely */
  EXPECT_EQ(visible_arc_deg(d, 28.5), 0.0);
}

TEST(ConeDesign, ResolutionEstimateAt172pxAnd0_4px) {
  const ConeDesign d = ConeDesign::pirate();
  /* 002 III.D.3: eq. 13 with Delta = sigma_est = 0.4 px at r-bar = 172 px: "0.35 mm". The exact
   * figure from Table I is 0.3815 mm; 0.35 mm would need Delta = 0.367 px or r-bar = 174.4 px
   * (docs/design-calculator.md). */
  const double resolution = radial_resolution_mm(d, 172.0, 0.4);
  EXPECT_NEAR(resolution, 0.35, 0.035);
  EXPECT_NEAR(resolution, 0.3815, 0.0005);
  EXPECT_NEAR(axial_resolution_mm(d, 172.0, 0.4), resolution / std::tan(17.4 * kDeg), 1e-12);
}

TEST(ConeDesign, Equations13And14AreTheDerivativesOfEquation10) {
  const ConeDesign d = ConeDesign::pirate();
  const ConeSensor sensor = ConeSensor::pirate_aligned();
  for (double r_c : {130.0, 172.0, 198.0, 240.0, 320.0}) {
    const double h = 1e-4;
    const auto plus = triangulate_aligned(sensor, r_c + h, d.focal_px);
    const auto minus = triangulate_aligned(sensor, r_c - h, d.focal_px);
    ASSERT_TRUE(plus && minus);
    const double dR = (plus->radius_mm - minus->radius_mm) / (2 * h);
    const double dZ = (plus->depth_mm - minus->depth_mm) / (2 * h);
    EXPECT_NEAR(radial_resolution_mm(d, r_c, 1.0), std::abs(dR), 1e-6 * std::abs(dR)) << r_c;
    EXPECT_NEAR(axial_resolution_mm(d, r_c, 1.0), std::abs(dZ), 1e-6 * std::abs(dZ)) << r_c;
  }
}

TEST(ConeDesign, RingOfAPipeAndItsInverseAgreeWithEquation10) {
  const ConeDesign d = ConeDesign::pirate();
  const ConeSensor sensor = ConeSensor::pirate_aligned();
  for (double radius : {40.0, 47.0, 59.0, 75.0}) {
    const auto r_c = ring_radius_px(d, radius);
    ASSERT_TRUE(r_c);
    const auto point = triangulate_aligned(sensor, *r_c, d.focal_px);
    ASSERT_TRUE(point);
    EXPECT_NEAR(point->radius_mm, radius, 1e-9);
    EXPECT_NEAR(point->depth_mm, *ring_depth_mm(d, radius), 1e-9);
    EXPECT_NEAR(*pipe_radius_for_ring_mm(d, *r_c), radius, 1e-9);
  }
  /* the 118 mm test pipe of 002 III.D images at 197.9 px with Table I (not the 172 px the
   * document measured in it), where 0.4 px means 0.18 mm */
  EXPECT_NEAR(*ring_radius_px(d, 59.0), 197.9, 0.05);
  EXPECT_NEAR(*radial_resolution_at_radius_mm(d, 59.0, 0.4), 0.176, 0.002);
  EXPECT_FALSE(pipe_radius_for_ring_mm(d, 100.0)) << "inside r_p = f tan(alpha): no intersection";
}

}  // namespace
