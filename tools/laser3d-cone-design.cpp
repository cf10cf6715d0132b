// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-cone-design: the design calculator of the cone-laser pipe sensor (002 eq. 13-17).
 *
 *   laser3d-cone-design                       Table I (f 375.5 px, alpha 17.4 deg, t_z 76.3 mm)
 *   laser3d-cone-design --pipe-radius 59 --noise 0.05
 *   laser3d-cone-design --focal 300 --half-angle 20 --tz 60 --width 1280 --height 960
 *
 * Prints the field of view (eq. 15), the minimum radii (eq. 16, full circle and touching the
 * sides) with their depths (eq. 17), and for every pipe radius asked for (default 002's 37.8,
 * 46.8 and 59 mm) the ring's depth and image radius, the visible arc, and the resolutions in R
 * and Z (eq. 13, 14) for the given sampling error; plus the eq. 13 figure at --rc (default 002
 * III.D.3: r = 172 px, 0.4 px). docs/design-calculator.md explains every line.
 *
 *   laser3d-cone-design stereo [options]      the stereo rig calculator (001 eq. 1-16),
 *                                             tools/stereo_design_command.cpp
 */
#include <laser3d/geometry/cone_design.h>

#include "stereo_design_command.h"
#include "tool_args.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-cone-design [options]\n"
               "  --focal PX          camera focal length f_c, px (375.5)\n"
               "  --half-angle DEG    cone half angle alpha, deg (17.4 = half of Table I's 34.8 fan)\n"
               "  --tz MM             triangulation base distance t_z, mm (76.3)\n"
               "  --width PX          image width N_u (640)\n"
               "  --height PX         image height N_v (480)\n"
               "  --noise PX          sampling error Delta_r of the ring radius, px (0.4)\n"
               "  --rc PX             image radius r_c for the eq. 13/14 line, px (172)\n"
               "  --pipe-radius MM    pipe radius to evaluate (repeatable; default 37.8 46.8 59)\n"
               "  -h, --help\n"
               "or:    laser3d-cone-design stereo [options]   (the stereo rig of 001; stereo --help)\n");
}

/* The design options share one refusal, which the calibration test relies on
 * ("bad option or out-of-range value: --focal -3"). */
[[noreturn]] void out_of_range(const char *option, double value) {
  char text[128];
  std::snprintf(text, sizeof text, "bad option or out-of-range value: %s %g", option, value);
  throw tools::UsageError(text, /*show_usage=*/true);
}

}  // namespace

int main(int argc, char **argv) {
  if (argc > 1 && std::string(argv[1]) == "stereo") return tools::stereo_design_command(argc - 1, argv + 1);
  ConeDesign d = ConeDesign::pirate();
  double noise = 0.4, r_c = 172;
  std::vector<double> radii;
  /* each value must be a number (the parser refuses "12x") and within the model's range */
  auto in_range = [](const char *option, double *target, double low, double high) {
    return [=](double v) {
      if (!(v > low && v < high)) out_of_range(option, v);
      *target = v;
    };
  };
  auto image_size = [](const char *option, int *target) {
    return [=](int v) {
      if (v < 2 || v > 65535) out_of_range(option, v);
      *target = v;
    };
  };
  constexpr double kUnbounded = HUGE_VAL;
  tools::ArgParser args("laser3d-cone-design", usage);
  args.number("--focal", in_range("--focal", &d.focal_px, 0, kUnbounded))
      .number("--half-angle", in_range("--half-angle", &d.half_angle_deg, 0, 89))
      .number("--tz", in_range("--tz", &d.tz_mm, 0, kUnbounded))
      .integer("--width", image_size("--width", &d.image_width))
      .integer("--height", image_size("--height", &d.image_height))
      .number("--noise",
              [&](double v) {
                if (!(v >= 0)) out_of_range("--noise", v);
                noise = v;
              })
      .number("--rc", in_range("--rc", &r_c, 0, kUnbounded))
      .number("--pipe-radius", [&](double v) {
        if (!(v > 0)) out_of_range("--pipe-radius", v);
        radii.push_back(v);
      });
  if (const auto status = args.parse(argc, argv)) return *status;
  if (radii.empty()) radii = {37.8, 46.8, 59.0};

  std::printf("cone sensor: f_c %.2f px, alpha %.3f deg, t_z %.2f mm, image %dx%d, r_p = f_c tan(alpha) = %.2f px\n",
              d.focal_px, d.half_angle_deg, d.tz_mm, d.image_width, d.image_height,
              d.focal_px * d.tan_alpha());
  std::printf("field of view (eq. 15): vertical %.2f deg, horizontal %.2f deg\n",
              field_of_view_deg(d.image_height, d.focal_px), field_of_view_deg(d.image_width, d.focal_px));
  if (const auto full = min_full_circle_radius_mm(d)) {
    std::printf("min radius, full circle (eq. 16, N_v): %.2f mm at Z_c,min %.2f mm (eq. 17)\n", *full,
                min_depth_mm(d, *full));
  } else {
    std::printf("min radius, full circle (eq. 16): none (alpha >= v / 2: the ring always leaves the frame)\n");
  }
  if (const auto side = min_radius_horizontal_mm(d)) {
    std::printf("min radius, ring touching the sides (eq. 16, N_u): %.2f mm, visible arc %.1f deg\n", *side,
                visible_arc_deg(d, *side));
  }
  std::printf("resolution at r_c %.1f px, Delta_r %.3f px: R %.4f mm (eq. 13), Z %.4f mm (eq. 14)\n", r_c, noise,
              radial_resolution_mm(d, r_c, noise), axial_resolution_mm(d, r_c, noise));
  std::printf("%10s %10s %10s %10s %10s %10s\n", "R mm", "Z_c mm", "r_c px", "arc deg", "dR mm", "dZ mm");
  for (double radius : radii) {
    const auto z = ring_depth_mm(d, radius);
    const auto r = ring_radius_px(d, radius);
    if (!z || !r) {
      std::printf("%10.2f  the cone meets this wall behind the camera (R < t_z tan(alpha) = %.2f mm)\n", radius,
                  d.tz_mm * d.tan_alpha());
      continue;
    }
    std::printf("%10.2f %10.2f %10.2f %10.1f %10.4f %10.4f\n", radius, *z, *r, visible_arc_deg(d, radius),
                radial_resolution_mm(d, *r, noise), axial_resolution_mm(d, *r, noise));
  }
  return 0;
}
