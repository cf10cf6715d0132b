/* laser3d-line-board-poses: laserscenesrc `plane-poses` for checkerboards placed in the
 * conveyor's world frame, to simulate the laser-plane calibration of the line scanner
 * (pipelines/calibrate-line-laser.sh; on a real scanner you place the board instead).
 *
 *   laser3d-line-board-poses --floor 0,0            the board flat on the belt, centred there
 *   laser3d-line-board-poses --motion 0,-20,10,5    5 flat poses 10 mm apart along +y (travel)
 *   laser3d-line-board-poses --sheet                5 tilted boards crossing the laser sheet
 *   laser3d-line-board-poses --camera right --sheet
 *
 * Poses are printed as laserscenesrc wants them: camera frame, 'distance,tilt_x,tilt_y,offset_x,
 * offset_y' separated by ';' (the board centre at (offset_x, offset_y, distance), rotated
 * R_y(tilt_y) R_x(tilt_x)). --camera is left, right or 'x,y,z,yaw,pitch,roll' as laserscenesrc's
 * camera-pose.
 */
#include <laser3d/core/numeric.h>
#include <laser3d/simulation/scene.h>

#include "tool_args.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {


void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-line-board-poses [--camera left|right|POSE] (--floor X,Y | --motion "
               "X,Y,STEP,N | --sheet)\n");
}

/* A board centred at world point `centre` whose z axis (OpenCV: into the board, away from the
 * viewer) is `board_z_world`, as a PlanePose of the camera. */
PlanePose pose_for(const CameraPose &camera, const Eigen::Vector3d &centre,
                   const Eigen::Vector3d &board_z_world) {
  const Eigen::Isometry3d w2c = camera.world_to_camera();
  const Eigen::Vector3d c = w2c * centre;
  const Eigen::Vector3d v = (w2c.linear() * board_z_world).normalized();
  PlanePose p;
  p.distance_mm = c.z();
  p.offset_x_mm = c.x();
  p.offset_y_mm = c.y();
  p.tilt_x_deg = -std::asin(std::clamp(v.y(), -1.0, 1.0)) / kDeg;
  p.tilt_y_deg = std::atan2(v.x(), v.z()) / kDeg;
  return p;
}

}  // namespace

int main(int argc, char **argv) {
  CameraPose camera = CameraPose::conveyor_left();
  std::vector<PlanePose> poses;
  /* handled in command-line order: each pose uses the --camera given before it */
  tools::ArgParser args("laser3d-line-board-poses", usage);
  args.flag("--sheet",
            [&] {
              /* boards crossing the sheet y = 0 at several heights and positions, tilted about both
               * camera axes from facing the camera: the laser lines on them span the sheet */
              const double xs[] = {-30, 20, 0, 30, -20}, zs[] = {10, 25, 40, 55, 70};
              const double tx[] = {-20, 0, 15, 0, -30}, ty[] = {0, 0, 10, -15, 5};
              for (int k = 0; k < 5; ++k) {
                PlanePose p = pose_for(camera, Eigen::Vector3d(xs[k], 0, zs[k]),
                                       camera.camera_to_world().linear().col(2));
                p.tilt_x_deg = tx[k];
                p.tilt_y_deg = ty[k];
                poses.push_back(p);
              }
            })
      .text("--camera",
            [&](const std::string &value) {
              if (value == "left") {
                camera = CameraPose::conveyor_left();
              } else if (value == "right") {
                camera = CameraPose::conveyor_right();
              } else if (const auto p = CameraPose::parse(value)) {
                camera = *p;
              } else {
                throw tools::UsageError("--camera is left, right or x,y,z,yaw,pitch,roll");
              }
            })
      .text("--floor",
            [&](const std::string &value) {
              const auto v = tools::parse_numbers(value, 2);
              if (!v) throw tools::UsageError("--floor is X,Y", /*show_usage=*/true);
              poses.push_back(pose_for(camera, Eigen::Vector3d((*v)[0], (*v)[1], 0), -Eigen::Vector3d::UnitZ()));
            })
      .text("--motion", [&](const std::string &value) {
        const auto v = tools::parse_numbers(value, 4);
        if (!v || (*v)[3] < 1) throw tools::UsageError("--motion is X,Y,STEP,N with N >= 1", /*show_usage=*/true);
        for (int k = 0; k < int((*v)[3]); ++k)
          poses.push_back(
              pose_for(camera, Eigen::Vector3d((*v)[0], (*v)[1] + k * (*v)[2], 0), -Eigen::Vector3d::UnitZ()));
      });
  if (const auto status = args.parse(argc, argv)) return *status;
  if (poses.empty()) return args.usage_error("no pose: give --floor, --motion or --sheet");
  std::printf("%s\n", PlanePose::to_text(poses).c_str());
  return 0;
}
