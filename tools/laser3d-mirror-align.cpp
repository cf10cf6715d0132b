/* laser3d-mirror-align: the mirror alignment aid of 002 G.0.2 / III.C.2.
 *
 * Point the sensor at a plane perpendicular to its optical axis (aligned with the PnP step of
 * G.0.2) and run
 *
 *   laser3d-mirror-align --camera-file camera.yaml \
 *       --source "v4l2src device=/dev/video0 ! video/x-raw,format=YUY2,width=640,height=480"
 *
 * Every frame goes through polarmap (undistortion with the camera file) and laserpeak; the ring's
 * ideal pixels get an ellipse fit (calibration.h) and one line is printed: major and minor radii
 * (px, and mm when --plane-distance is given), their difference (and its mean over the last
 * --average frames: the difference is a second-order effect of the tilt, 0.1 px for 2 deg at
 * 200 mm, so averaging matters), the direction of the major axis, the ring centre and the cone
 * tilt the ellipse implies. Turn the mirror screws until
 * major = minor (002: "the calibration is performed by equalizing the major and minor radii").
 * Ctrl-C ends it; --frames N stops after N frames.
 */
#include <laser3d/calibration/calibration.h>

#include "cone_tool_util.h"
#include "tool_args.h"

#include <gst/gst.h>

#include <algorithm>
#include <cstdio>
#include <deque>
#include <numeric>
#include <string>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-mirror-align --camera-file FILE [options]\n"
               "  --camera-file FILE     camera calibration (OpenCV YAML); polarmap undistorts with it\n"
               "  --source DESC          gst-launch source, or an image file (default: v4l2src on /dev/video0,\n"
               "                         YUY2 640x480)\n"
               "  --frames N             stop after N frames (default: until Ctrl-C / end of stream)\n"
               "  --plane-distance MM    distance of the plane from the camera centre: radii also in mm\n"
               "  --half-angle DEG       cone half angle for the tilt estimate (17.4)\n"
               "  --tolerance PX         mean |major - minor| regarded as aligned (0.05)\n"
               "  --average N            frames in the running mean of major - minor (10)\n"
               "  --polarmap PROPS       extra polarmap properties (e.g. \"radius-max=300\")\n"
               "  --laserpeak PROPS      extra laserpeak properties\n");
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  std::string camera_file, polarmap_props, laserpeak_props;
  std::string source = "v4l2src device=/dev/video0 ! video/x-raw,format=YUY2,width=640,height=480";
  int frames = 0;
  double distance = 0, half_angle = 17.4, tolerance = 0.05;
  int average = 10;
  tools::ArgParser args("laser3d-mirror-align", usage);
  args.text("--camera-file", &camera_file)
      .text("--source", &source)
      .integer("--frames", &frames)
      .number("--plane-distance", &distance)
      .number("--half-angle", &half_angle)
      .number("--tolerance", &tolerance)
      .integer("--average", [&](int n) { average = std::max(1, n); })
      .text("--polarmap", &polarmap_props)
      .text("--laserpeak", &laserpeak_props);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (camera_file.empty()) {
    std::fprintf(stderr, "laser3d-mirror-align: --camera-file is required (the ring must be undistorted)\n");
    return 2;
  }
  tools::stop_on_sigint();
  int printed = 0;
  std::deque<double> recent; /* major - minor of the last `average` frames */
  try {
    tools::for_each_profile(
        source, "camera-file=\"" + camera_file + "\" " + polarmap_props, laserpeak_props, frames,
        [&](const ProfileInfo &info, const std::vector<ProfileSample> &samples, GstClockTime pts) {
          const std::vector<Eigen::Vector2d> pixels = tools::ideal_pixels(info, samples);
          const EllipseFit e = fit_ellipse(pixels);
          const double t = GST_CLOCK_TIME_IS_VALID(pts) ? double(pts) / GST_SECOND : 0.0;
          if (!e.valid) {
            std::printf("t %8.3f s  no ring (%zu points)\n", t, pixels.size());
          } else {
            const double diff = e.major - e.minor;
            recent.push_back(diff);
            while (int(recent.size()) > average) recent.pop_front();
            const double mean = std::accumulate(recent.begin(), recent.end(), 0.0) / double(recent.size());
            std::printf("t %8.3f s  major %8.3f px  minor %8.3f px  diff %6.3f px  mean diff %6.3f px  axis %5.1f deg  "
                        "centre (%7.2f, %7.2f) px  tilt %5.2f deg",
                        t, e.major, e.minor, diff, mean, e.angle_deg, e.center.x(), e.center.y(),
                        tilt_from_ellipse_deg(e, half_angle));
            if (distance > 0) {
              const double scale = distance / info.intrinsics->fx; /* mm per px on the plane */
              std::printf("  major %7.3f mm  minor %7.3f mm", e.major * scale, e.minor * scale);
            }
            std::printf("  %s\n", mean <= tolerance ? "ALIGNED" : "turn the mirror screws");
          }
          std::fflush(stdout);
          ++printed;
          return !tools::stop_requested();
        });
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-mirror-align: %s\n", e.what());
    return 1;
  }
  if (printed == 0) {
    std::fprintf(stderr, "laser3d-mirror-align: the source gave no frames\n");
    return 1;
  }
  return 0;
}
