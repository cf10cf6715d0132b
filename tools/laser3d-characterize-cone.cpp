/* laser3d-characterize-cone: the sensor characterisation of 002 G.0.3 / III.C.3.
 *
 * Rings of the laser cone on a plane perpendicular to the optical axis at several known
 * distances (measured from the camera centre, e.g. with the micrometer of Fig. G.3):
 *
 *   laser3d-characterize-cone --camera-file camera.yaml \
 *       --ring 150=ring-150mm.png --ring 200=ring-200mm.png --ring 250=ring-250mm.png \
 *       -o sensor.yaml
 *
 * A ring source is an image file or any gst-launch source description (all its frames are
 * used: "several measurements are taken at each distance and all data is used"). Each goes
 * through polarmap (undistortion with the camera file) and laserpeak; the ideal pixels are
 * back-projected onto their plane and the cone (apex, axis, half angle) is fitted by least
 * squares (calibration.h). The sensor file (cone_model.h keys, units in the names) is written
 * atomically; the report goes to standard output.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/model_files.h>

#include "cone_tool_util.h"
#include "tool_args.h"

#include <gst/gst.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-characterize-cone --camera-file FILE --ring MM=SOURCE [--ring MM=SOURCE ...] -o FILE\n"
               "  --camera-file FILE   camera calibration (OpenCV YAML)\n"
               "  --ring MM=SOURCE     plane distance from the camera centre (mm) and an image file or a gst-launch\n"
               "                       source description whose frames show the ring on that plane (repeat, >= 2)\n"
               "  --frames N           frames per ring source at most (default: all)\n"
               "  --polarmap PROPS     extra polarmap properties (e.g. \"radius-min=100 radius-max=300\")\n"
               "  --laserpeak PROPS    extra laserpeak properties\n"
               "  -o, --output FILE    sensor file to write (atomically)\n");
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  std::string camera_file, output, polarmap_props, laserpeak_props;
  std::vector<std::pair<double, std::string>> rings;
  int frames = 0;
  tools::ArgParser args("laser3d-characterize-cone", usage);
  args.text("--camera-file", &camera_file)
      .text("--ring",
            [&](const std::string &value) {
              const size_t eq = value.find('=');
              const auto distance = eq == std::string::npos ? std::nullopt : tools::parse_double(value.substr(0, eq));
              if (!distance || !(*distance > 0))
                throw tools::UsageError("--ring wants MM=SOURCE with MM > 0, got '" + value + "'");
              rings.emplace_back(*distance, value.substr(eq + 1));
            })
      .integer("--frames", &frames)
      .text("--polarmap", &polarmap_props)
      .text("--laserpeak", &laserpeak_props)
      .text("-o|--output", &output);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (camera_file.empty() || output.empty() || rings.size() < 2)
    return args.usage_error("need --camera-file, -o and at least two --ring");
  try {
    std::vector<RingObservation> observations;
    std::optional<Intrinsics> intrinsics;
    for (const auto &ring : rings) {
      RingObservation obs;
      obs.distance_mm = ring.first;
      int count = 0;
      tools::for_each_profile(ring.second, "camera-file=\"" + camera_file + "\" " + polarmap_props, laserpeak_props,
                              frames, [&](const ProfileInfo &info, const std::vector<ProfileSample> &samples, GstClockTime) {
                                const auto pixels = tools::ideal_pixels(info, samples);
                                obs.pixels.insert(obs.pixels.end(), pixels.begin(), pixels.end());
                                intrinsics = *info.intrinsics;
                                ++count;
                                return true;
                              });
      std::printf("ring at %.2f mm: %d frames, %zu points\n", ring.first, count, obs.pixels.size());
      observations.push_back(obs);
    }
    const ConeCharacterization c = characterize_cone(observations, *intrinsics);
    std::fputs(format_characterization_report(c).c_str(), stdout);
    save_model_file(c.sensor, output, "gst-laser3d cone sensor from laser3d-characterize-cone (002 G.0.3): " +
                              std::to_string(rings.size()) + " rings, residual RMS " + std::to_string(c.rms_mm) +
                              " mm; X_p = R_y(omega) R_x(phi) X_c + [t_x, t_y, t_z]");
    std::printf("wrote %s\n", output.c_str());
  } catch (const std::exception &e) { /* CalibrationError too: its message names the file and key */
    std::fprintf(stderr, "laser3d-characterize-cone: %s\n", e.what());
    return 1;
  }
  return 0;
}
