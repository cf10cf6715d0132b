/* laser3d-calibrate-line-poly: the polynomial calibration of the line-laser scanner, 000
 * section 3.1 (eq. 1-3), from frames of flat slabs of known height and extent.
 *
 *   laser3d-calibrate-line-poly --camera camera.yaml -o line-poly.yaml 'slabs-*.png'
 *   laser3d-calibrate-line-poly --camera camera.yaml --slabs my-slabs.yaml -o line-poly.yaml \
 *       "v4l2src num-buffers=200 ! video/x-raw,width=640,height=480"
 *   laser3d-calibrate-line-poly --profiles slabs.csv --size 640x480 -o line-poly.yaml
 *
 * Inputs are image files (patterns are expanded), gst-launch source descriptions, or the CSV
 * of `laserpeak ! pointcloudsink format=csv`. Every frame goes through the project's laserpeak
 * (--peak sets its properties) so the calibration sees the stripe as the scanner will. The
 * slabs are those of a laserscenesrc scene file (objects of type slab or box: height_mm, x_mm,
 * width_mm), by default the `slabs` preset: 300 mm wide slabs of 10, 25, 40 and 60 mm centred on
 * the belt. The empty belt must be seen beside them (it is the most seen surface). With a
 * camera file the offsets are measured after undistortion (000 section 3.2) and eq. 2's
 * reference point is the principal point. The report gives the residuals per slab; exit status
 * 1 when the calibration fails or the height RMS exceeds --max-rms.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/line_calibration.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/simulation/calibration_slabs.h>

#include "line_tool_util.h"
#include "tool_args.h"

#include <gst/gst.h>

#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(
      out,
      "usage: laser3d-calibrate-line-poly -o FILE [options] INPUT...\n"
      "  INPUT                 image files / patterns, or gst-launch sources, of slabs under the line\n"
      "  -o, --output FILE     polynomial model to write (atomically)\n"
      "  --camera FILE         camera intrinsics: measure the offsets undistorted (recommended)\n"
      "  --slabs FILE          laserscenesrc scene file listing the slabs (default: the slabs preset)\n"
      "  --degree N            polynomial degree of eq. 1 and 3 (2, as 000)\n"
      "  --camera-side SIDE    upstream (looks along the motion, default) or downstream\n"
      "  --peak PROPS          laserpeak properties (\"axis=columns\")\n"
      "  --profiles CSV        profiles from pointcloudsink format=csv instead of frames\n"
      "  --size WxH            --profiles: the image size (640x480)\n"
      "  --geometry G          --profiles: rows or columns (columns)\n"
      "  --max-rms MM          fail (exit 1) above this height RMS (0.5)\n"
      "  --report FILE         also write the report there\n");
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  std::string output, camera_file, slabs_file, peak = "axis=columns", csv, report_file;
  std::vector<std::string> inputs;
  PolyCalibrationOptions options;
  std::pair<int, int> size{640, 480};
  ProfileGeometry geometry = ProfileGeometry::Columns;
  double max_rms = 0.5;
  tools::ArgParser args("laser3d-calibrate-line-poly", usage);
  args.text("-o|--output", &output)
      .text("--camera", &camera_file)
      .text("--slabs", &slabs_file)
      .integer("--degree", &options.degree)
      .text("--camera-side", [&](const std::string &value) { options.side = tools::camera_side_option(value); })
      .text("--peak", &peak)
      .text("--profiles", &csv)
      .text("--size",
            [&](const std::string &value) {
              const auto s = tools::parse_size(value);
              if (!s) throw tools::UsageError("--size is WIDTHxHEIGHT");
              size = *s;
            })
      .text("--geometry",
            [&](const std::string &value) {
              const auto g = profile_geometry_from_string(value.c_str());
              if (!g || *g == ProfileGeometry::Polar) throw tools::UsageError("--geometry is rows or columns");
              geometry = *g;
            })
      .number("--max-rms", &max_rms)
      .text("--report", &report_file)
      .positionals(&inputs);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (output.empty() || (inputs.empty() && csv.empty()))
    return args.usage_error("need -o FILE and inputs or --profiles");
  try {
    std::vector<tools::LineProfile> profiles;
    if (!csv.empty()) {
      ProfileInfo info;
      info.geometry = geometry;
      info.image_width = size.first;
      info.image_height = size.second;
      info.samples = geometry == ProfileGeometry::Rows ? size.second : size.first;
      profiles = tools::read_profile_csv(csv, info);
    }
    if (!inputs.empty()) {
      tools::PeakRunner runner(peak);
      for (const tools::Frame &f : tools::read_frames(inputs)) profiles.push_back(runner.run(f.gray, f.pts));
    }
    const ProfileInfo &info = profiles.front().info;
    for (const auto &p : profiles)
      if (p.info.image_width != info.image_width || p.info.image_height != info.image_height ||
          p.info.geometry != info.geometry)
        throw std::runtime_error("all frames must have the same size and profile geometry");
    std::optional<CameraModel> camera;
    if (!camera_file.empty()) {
      camera = load_camera_model(camera_file).scaled_to(info.image_width, info.image_height);
      options.reference_along_px = info.geometry == ProfileGeometry::Rows ? camera->cy : camera->cx;
    }
    std::vector<CalibrationProfile> calibration;
    for (const auto &p : profiles)
      calibration.push_back(make_calibration_profile(p.position, p.strength, info.geometry,
                                                     camera ? &*camera : nullptr));
    const std::vector<CalibrationSlab> slabs = load_calibration_slabs(slabs_file);
    const PolyCalibration c = calibrate_polynomial(calibration, slabs, info.geometry, info.image_width,
                                                   info.image_height, camera.has_value(), options);
    const std::string report = format_poly_report(c);
    std::printf("%s", report.c_str());
    save_model_file(c.model, output);
    std::printf("wrote %s\n", output.c_str());
    if (!report_file.empty()) {
      std::string error;
      if (!write_file_atomically(report_file, [&](FILE *f) { return std::fputs(report.c_str(), f) >= 0; },
                                 &error))
        throw std::runtime_error(error);
    }
    if (c.height_rms_mm > max_rms) {
      std::fprintf(stderr, "laser3d-calibrate-line-poly: height RMS %.3f mm exceeds --max-rms %.3f\n",
                   c.height_rms_mm, max_rms);
      return 1;
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-calibrate-line-poly: %s\n", e.what());
    return 1;
  }
  return 0;
}
