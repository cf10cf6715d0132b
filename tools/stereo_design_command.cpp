// SPDX-License-Identifier: LGPL-2.1-or-later
/* laser3d-cone-design stereo: the design calculator of 001's passive multi-camera rig.
 *
 *   laser3d-cone-design stereo                 001's parameters (75 mm, 2.91 mm lens, 1.4 um
 *                                              pixels, 2738.4 um sensor, 21.6 cm head, 0.4 m)
 *   laser3d-cone-design stereo --depth-step 0.2 --baseline 75
 *   laser3d-cone-design stereo --focal 2.91 --distance 400 --f-number 2.72 --skew-ms 8.6
 *
 * Prints the disparity and the depth and lateral steps at the distance (eq. 3-6), the gain of
 * several baselines (eq. 7-9), the focal length that fills the sensor (eq. 10), the largest
 * focal length and the optimal distance for the wanted depth step (eq. 11 with the square, eq.
 * 12), the depth of field (eq. 13-15) and the frame rate / time offset for the subject speed
 * (eq. 16), plus what a given capture skew does. docs/design-calculator.md explains every line.
 */
#include "stereo_design_command.h"

#include <laser3d/geometry/stereo_design.h>

#include "tool_args.h"

#include <cstdio>

namespace laser3d::tools {

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-cone-design stereo [options]\n"
               "  --baseline MM       distance between a camera and the reference, BW_x (75)\n"
               "  --focal MM          lens focal length f (2.91)\n"
               "  --pixel UM          pixel size, 1/m (1.4)\n"
               "  --sensor UM         sensor size along the object, size_im (2738.4: the height)\n"
               "  --object MM         object size, size_obj (216: a head)\n"
               "  --distance MM       object distance Z (400)\n"
               "  --depth-step MM     wanted depth step per pixel of disparity, dZ/dd (0.2)\n"
               "  --pairs N           baseline pairs combined (4: the '+')\n"
               "  --f-number F        lens F-stop (2.72)\n"
               "  --focus MM          focus distance S1 (400)\n"
               "  --coc UM            acceptable circle of confusion (1.4: one pixel)\n"
               "  --speed M/S         largest speed of a point of the subject, v_max (12.6)\n"
               "  --min-spacing MM    smallest distance to resolve, d_min (0.2)\n"
               "  --k K               tracking efficiency K (1)\n"
               "  --skew-ms MS        capture skew to evaluate (001's pin trigger: 8.6)\n"
               "  -h, --help\n");
}

}  // namespace

int stereo_design_command(int argc, char **argv) {
  StereoDesign d;
  double skew_ms = 8.6;
  auto positive = [](const char *option, double *target) {
    return [=](double v) {
      if (!(v > 0)) {
        char text[160];
        std::snprintf(text, sizeof text, "bad option or out-of-range value: %s %g", option, v);
        throw UsageError(text, true);
      }
      *target = v;
    };
  };
  ArgParser args("laser3d-cone-design stereo", usage);
  args.number("--baseline", positive("--baseline", &d.baseline_mm))
      .number("--focal", positive("--focal", &d.focal_mm))
      .number("--pixel", positive("--pixel", &d.pixel_um))
      .number("--sensor", positive("--sensor", &d.sensor_size_um))
      .number("--object", positive("--object", &d.object_mm))
      .number("--distance", positive("--distance", &d.distance_mm))
      .number("--depth-step", positive("--depth-step", &d.depth_step_mm))
      .integer("--pairs",
               [&](int v) {
                 if (v < 1) throw UsageError("bad option or out-of-range value: --pairs " + std::to_string(v), true);
                 d.pairs = v;
               })
      .number("--f-number", positive("--f-number", &d.f_number))
      .number("--focus", positive("--focus", &d.focus_mm))
      .number("--coc", positive("--coc", &d.coc_um))
      .number("--speed", [&](double v) {
        if (!(v > 0)) throw UsageError("bad option or out-of-range value: --speed " + std::to_string(v), true);
        d.speed_mm_s = v * 1000.0;
      })
      .number("--min-spacing", positive("--min-spacing", &d.min_spacing_mm))
      .number("--k", positive("--k", &d.tracking_k))
      .number("--skew-ms", [&](double v) {
        if (!(v >= 0)) throw UsageError("bad option or out-of-range value: --skew-ms " + std::to_string(v), true);
        skew_ms = v;
      });
  if (const auto status = args.parse(argc, argv)) return *status;
  if (!(d.focus_mm > d.focal_mm)) return args.usage_error("--focus must be farther than the focal length");

  const double z = d.distance_mm;
  std::printf("stereo rig: baseline %.2f mm, f %.3f mm, pixel %.3f um (m = %.2f px/mm, f m = %.2f px), sensor %.1f um "
              "(%.0f px), object %.1f mm\n",
              d.baseline_mm, d.focal_mm, d.pixel_um, d.pixels_per_mm(), d.focal_px(), d.sensor_size_um,
              d.sensor_size_um / d.pixel_um, d.object_mm);
  std::printf("at Z = %.1f mm: disparity %.2f px (eq. 3), depth step %.4f mm per px of disparity (eq. 6), lateral step "
              "%.4f mm per px (eq. 4, 5)\n",
              z, disparity_px(d, z), depth_step_mm(d, z), lateral_step_mm(d, z));
  std::printf("%d baseline pairs (eq. 7-9): standard deviation / %.3f, i.e. %.4f mm per px of disparity\n", d.pairs,
              multi_baseline_gain(d.pairs), depth_step_mm(d, z) / multi_baseline_gain(d.pairs));
  std::printf("focal length that fills the sensor with the object at Z (eq. 10): %.3f mm\n", filling_focal_mm(d, z));
  std::printf("for a depth step of %.3f mm: f_max %.3f mm (eq. 11, with the square of size_im / size_obj), Z_opt %.1f mm "
              "(eq. 12)\n",
              d.depth_step_mm, max_focal_mm(d), optimal_distance_mm(d));
  const auto dof = depth_of_field_mm(d);
  if (dof.second)
    std::printf("depth of field at focus %.1f mm, F %.2f, circle of confusion %.2f um (eq. 13-15): %.1f .. %.1f mm\n",
                d.focus_mm, d.f_number, d.coc_um, dof.first, *dof.second);
  else
    std::printf("depth of field at focus %.1f mm, F %.2f, circle of confusion %.2f um (eq. 13-15): %.1f mm .. infinity\n",
                d.focus_mm, d.f_number, d.coc_um, dof.first);
  std::printf("timing (eq. 16): v_max %.2f m/s, d_min %.3f mm, K %.2f: > %.0f fps, largest time offset %.4f ms\n",
              d.speed_mm_s / 1000, d.min_spacing_mm, d.tracking_k, min_frame_rate_hz(d), max_time_offset_s(d) * 1e3);
  std::printf("a capture skew of %.3f ms moves such a point by %.3f mm (%.1f depth steps at Z)\n", skew_ms,
              motion_during_mm(d, skew_ms * 1e-3), motion_during_mm(d, skew_ms * 1e-3) / depth_step_mm(d, z));
  return 0;
}

}  // namespace laser3d::tools
