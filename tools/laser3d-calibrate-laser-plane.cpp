/* laser3d-calibrate-laser-plane: the camera + laser-plane model of the line-laser scanner
 * (Horus / SLStudio): the light sheet in the camera frame and the camera's pose on the conveyor.
 *
 *   laser3d-calibrate-laser-plane --camera camera.yaml --board 9x6 --square 20 \
 *       --floor floor.png --motion 'motion-*.png' \
 *       --views 'laser-on-*.png' --laser-off 'laser-off-*.png' -o line-plane.yaml
 *   laser3d-calibrate-laser-plane --camera camera.yaml --board 9x6 --square 20 \
 *       --floor floor.png --slab-frames 'slabs-*.png' -o line-plane.yaml
 *
 * 1. World frame: a checkerboard lying flat on the belt (--floor) gives the belt plane (z up)
 *    and the origin: its centre is at --floor-centre (x,y,z mm, default 0,0,0; z = the board's
 *    thickness). The same board translated along the conveyor (--motion, in travel order; with
 *    --motion-step the travel between views is checked) gives the motion direction y; without
 *    it y is the laser sheet's normal (000's sheet is perpendicular to the motion). x = y x z.
 * 2. Sheet from checkerboards (--views, optionally with the same poses laser-off in
 *    --laser-off, subtracted before the stripe detection and used for the corners): board pose
 *    by PnP, laser pixels (the project's laserpeak, --peak) on the board back-projected onto the
 *    board plane, RANSAC then least squares with the RMS residual.
 * 3. Sheet from flat slabs of known height (--slab-frames, --slabs as for
 *    laser3d-calibrate-line-poly): the stripe on the belt and on each slab back-projected onto
 *    z = height. 2 and 3 may be combined.
 * Inputs are image files (patterns expanded) or gst-launch sources. Exit status 1 when the
 * calibration fails or the plane RMS exceeds --max-rms.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/line_calibration.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/core/numeric.h>
#include <laser3d/simulation/calibration_slabs.h>

#include "line_tool_util.h"
#include "tool_args.h"

#include <gst/gst.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(
      out,
      "usage: laser3d-calibrate-laser-plane --camera FILE --floor INPUT -o FILE [options]\n"
      "  --camera FILE         camera intrinsics (OpenCV calibration format), scaled to the frames\n"
      "  --board COLSxROWS     inner corners of the checkerboard (9x6)\n"
      "  --square MM           square size, mm (20)\n"
      "  --floor INPUT         the board lying flat on the belt (laser off is best)\n"
      "  --floor-centre X,Y,Z  world position of that board's centre, mm (0,0,0)\n"
      "  --motion INPUT        the board translated along the conveyor, in travel order (repeatable)\n"
      "  --motion-step MM      travel between consecutive --motion views, for a check\n"
      "  --views INPUT         boards lit by the laser line (repeatable)\n"
      "  --laser-off INPUT     the same poses with the laser off (as many frames as --views)\n"
      "  --slab-frames INPUT   slabs of known height under the line (repeatable)\n"
      "  --slabs FILE          laserscenesrc scene file of those slabs (default: the slabs preset)\n"
      "  --camera-side SIDE    upstream (looks along the motion, default) or downstream\n"
      "  --peak PROPS          laserpeak properties (\"axis=columns\")\n"
      "  --max-rms MM          fail (exit 1) above this plane RMS (0.2)\n"
      "  -o, --output FILE     plane model to write (atomically)\n");
}


std::vector<Eigen::Vector2d> laser_pixels(const tools::LineProfile &p) {
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i < p.position.size(); ++i)
    if (std::isfinite(p.position[i]))
      out.push_back(profile_sample_pixel(p.info.geometry, double(i), p.position[i]));
  return out;
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  std::string output, camera_file, slabs_file, peak = "axis=columns";
  std::vector<std::string> floor_inputs, motion_inputs, view_inputs, off_inputs, slab_inputs;
  BoardSpec board;
  board.square_mm = 20;
  Eigen::Vector3d floor_centre(0, 0, 0);
  double motion_step = 0, max_rms = 0.2;
  CameraSide side = CameraSide::Upstream;
  tools::ArgParser args("laser3d-calibrate-laser-plane", usage);
  args.text("-o|--output", &output)
      .text("--camera", &camera_file)
      .text("--board",
            [&](const std::string &value) {
              const auto s = tools::parse_size(value);
              if (!s || s->first < 2 || s->second < 2) throw tools::UsageError("--board is COLSxROWS");
              board.cols = s->first;
              board.rows = s->second;
            })
      .number("--square", &board.square_mm)
      .texts("--floor", &floor_inputs)
      .text("--floor-centre",
            [&](const std::string &value) {
              const auto v = tools::parse_numbers(value, 3);
              if (!v) throw tools::UsageError("--floor-centre is X,Y,Z");
              floor_centre = Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
            })
      .texts("--motion", &motion_inputs)
      .number("--motion-step", &motion_step)
      .texts("--views", &view_inputs)
      .texts("--laser-off", &off_inputs)
      .texts("--slab-frames", &slab_inputs)
      .text("--slabs", &slabs_file)
      .text("--camera-side", [&](const std::string &value) { side = tools::camera_side_option(value); })
      .text("--peak", &peak)
      .number("--max-rms", &max_rms);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (output.empty() || camera_file.empty() || floor_inputs.empty() ||
      (view_inputs.empty() && slab_inputs.empty()))
    return args.usage_error("needs -o, --camera, --floor and --views and/or --slab-frames");
  try {
    const CameraModel calibrated = load_camera_model(camera_file);
    /* 1. the board on the belt */
    const std::vector<tools::Frame> floor = tools::read_frames(floor_inputs);
    const CameraModel camera = calibrated.scaled_to(floor.front().gray.cols, floor.front().gray.rows);
    std::optional<Eigen::Isometry3d> floor_pose;
    double floor_rms = 0;
    for (const tools::Frame &f : floor) {
      const auto corners = find_checkerboard(f.gray, board);
      if (corners && (floor_pose = board_pose(camera, board, *corners, &floor_rms))) break;
    }
    if (!floor_pose)
      throw std::runtime_error("the board lying on the belt (--floor) was not found (" +
                               std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                               " inner corners)");
    std::printf("floor board: PnP RMS %.3f px, centre %.1f mm from the camera\n", floor_rms,
                (*floor_pose * board_centre(board)).norm());
    WorldFrameInput world_in;
    world_in.board = board;
    world_in.floor_board_to_camera = *floor_pose;
    world_in.floor_board_centre_world = floor_centre;
    world_in.side = side;
    int motion_index = 0;
    for (const tools::Frame &f : tools::read_frames(motion_inputs)) {
      const auto corners = find_checkerboard(f.gray, board);
      const auto pose = corners ? board_pose(camera, board, *corners) : std::nullopt;
      if (!pose) {
        std::printf("motion view %s: board not found, skipped\n", f.name.c_str());
      } else {
        world_in.motion_board_to_camera.push_back(*pose);
        world_in.motion_travel_mm.push_back(motion_step * motion_index);
      }
      ++motion_index;
    }
    if (!(motion_step > 0)) world_in.motion_travel_mm.clear();

    tools::PeakRunner runner(peak);
    std::vector<Eigen::Vector3d> points;
    std::vector<int> groups;
    std::optional<PlaneFit> sheet;
    /* 2. boards lit by the line */
    if (!view_inputs.empty()) {
      const std::vector<tools::Frame> on = tools::read_frames(view_inputs);
      const std::vector<tools::Frame> off = tools::read_frames(off_inputs.empty() ? std::vector<std::string>{} : off_inputs);
      if (!off.empty() && off.size() != on.size())
        throw std::runtime_error("--laser-off gives " + std::to_string(off.size()) + " frames for " +
                                 std::to_string(on.size()) + " --views frames");
      std::vector<BoardView> views;
      for (size_t v = 0; v < on.size(); ++v) {
        BoardView view;
        view.name = on[v].name;
        cv::Mat stripe = on[v].gray;
        const cv::Mat &pattern = off.empty() ? on[v].gray : off[v].gray;
        if (!off.empty()) cv::subtract(on[v].gray, off[v].gray, stripe); /* saturating */
        if (const auto corners = find_checkerboard(pattern, board)) view.corners = *corners;
        view.laser_pixels = laser_pixels(runner.run(stripe, on[v].pts));
        views.push_back(std::move(view));
      }
      const LaserPlaneCalibration c = calibrate_laser_plane(camera, board, views);
      for (const BoardViewReport &r : c.views)
        std::printf("view %s: %s, PnP RMS %.3f px, %d laser points on the board%s%s\n", r.name.c_str(),
                    r.used ? "used" : "not used", r.pnp_rms_px, r.laser_points, r.note.empty() ? "" : ": ",
                    r.note.c_str());
      std::printf("sheet from %zu board views: %d of %d points within %.3f mm, RMS %.4f mm\n",
                  views.size(), c.plane.inliers, c.plane.points, c.plane.threshold, c.plane.rms);
      for (const auto &p : c.points) {
        points.push_back(p);
        groups.push_back(0);
      }
      sheet = c.plane;
      world_in.sheet_normal_camera = c.plane.normal;
    }
    /* 3. slabs of known height (the belt's z is enough for the back-projection) */
    if (!slab_inputs.empty()) {
      WorldFrameInput provisional = world_in;
      if (!provisional.sheet_normal_camera && provisional.motion_board_to_camera.size() < 2)
        provisional.sheet_normal_camera = floor_pose->linear().col(0); /* any direction in the belt */
      const WorldFrame frame = calibrate_world_frame(provisional);
      std::vector<std::vector<float>> positions;
      ProfileGeometry geometry = ProfileGeometry::Columns;
      for (const tools::Frame &f : tools::read_frames(slab_inputs)) {
        const tools::LineProfile p = runner.run(f.gray, f.pts);
        geometry = p.info.geometry;
        positions.push_back(p.position);
      }
      const auto levels = slab_level_pixels(positions, geometry, camera, load_calibration_slabs(slabs_file));
      const LaserPlaneCalibration c = calibrate_plane_from_heights(camera, frame.camera_to_world, levels);
      std::printf("sheet from %zu slab frames (%zu levels): %d of %d points within %.3f mm, RMS %.4f mm\n",
                  positions.size(), levels.size(), c.plane.inliers, c.plane.points, c.plane.threshold,
                  c.plane.rms);
      for (const auto &p : c.points) {
        points.push_back(p);
        groups.push_back(1);
      }
      sheet = sheet ? fit_plane_ransac(points, groups) /* both methods: one fit, two groups */
                    : c.plane;
    }
    const PlaneFit plane = *sheet;
    world_in.sheet_normal_camera = plane.normal;
    const WorldFrame world = calibrate_world_frame(world_in);

    LaserPlaneModel model;
    model.normal = plane.normal;
    model.distance_mm = plane.distance;
    model.set_camera_to_world(world.camera_to_world);
    model.rms_mm = plane.rms;
    model.fit_points = plane.inliers;
    save_model_file(model, output);
    const Eigen::Vector3d c = world.camera_to_world.translation();
    std::printf("laser plane: n = (%s, %s, %s), d = %s mm (camera frame), RMS %.4f mm over %d points\n",
                fixed(plane.normal.x(), 5).c_str(), fixed(plane.normal.y(), 5).c_str(),
                fixed(plane.normal.z(), 5).c_str(), fixed(plane.distance).c_str(), plane.rms, plane.inliers);
    std::printf("camera centre in the world: (%s, %s, %s) mm; motion from %s", fixed(c.x(), 2).c_str(),
                fixed(c.y(), 2).c_str(), fixed(c.z(), 2).c_str(),
                world.motion_from_board ? "the translated board" : "the sheet normal");
    if (world.motion_from_board)
      std::printf(" (board centres within %.3f mm of a line%s%s)", world.motion_rms_mm,
                  world.travel_scale > 0 ? ", travel scale " : "",
                  world.travel_scale > 0 ? fixed(world.travel_scale, 4).c_str() : "");
    std::printf("; sheet %.3f deg off perpendicular to the motion\n", world.sheet_tilt_deg);
    std::printf("wrote %s\n", output.c_str());
    if (plane.rms > max_rms) {
      std::fprintf(stderr, "laser3d-calibrate-laser-plane: plane RMS %.3f mm exceeds --max-rms %.3f\n",
                   plane.rms, max_rms);
      return 1;
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-calibrate-laser-plane: %s\n", e.what());
    return 1;
  }
  return 0;
}
