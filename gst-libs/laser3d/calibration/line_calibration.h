/* gst-laser3d: calibration of the line-laser scanner of 000 (laser3d-calibrate-line-poly,
 * laser3d-calibrate-laser-plane; docs/calibration.md, "Line-laser scanner (000)").
 *
 * 1. Polynomial model (000 section 3.1): profiles of flat slabs of known height and known
 *    extent across the belt, lying on the belt under the laser line (stationary views or a
 *    moving belt). Each profile is cut into flat runs; runs on the same image line are one
 *    surface level; the level seen most is the belt (z = 0) and defines the reference line;
 *    the other levels, ordered by their distance from it, are the slab heights in increasing
 *    order. Z = f(x_offset) (eq. 1) is fitted to every sample, each level weighted equally;
 *    the slab ends (the stripe stops at the slab edges) give ratio = f(x_offset) (eq. 3) and
 *    the reference along the line (eq. 2). Residuals are reported per slab.
 * 2. Laser plane from checkerboards: board pose by PnP on every view, the laser pixels on the
 *    board back-projected onto the board plane, then RANSAC and least squares of the plane
 *    with its RMS residual.
 * 3. Laser plane from flat slabs of known height: the same profiles as 1 back-projected onto
 *    the planes z = h of the world frame (needs the camera pose).
 * 4. World frame (camera_to_world): a board lying on the belt gives z (up) and the origin; a
 *    board translated along the conveyor gives the motion direction y (otherwise the laser
 *    sheet's normal, the sheet being perpendicular to the motion as in 000); x = y cross z.
 */
#pragma once

#include <laser3d/calibration/calibration.h>
#include <laser3d/core/profile_geometry.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/line_models.h>

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace laser3d {

/* Least-squares polynomial sum c_k x^k (k = 0..degree), weighted, solved on a scaled variable
 * for conditioning; throws std::invalid_argument with fewer distinct points than unknowns. */
std::vector<double> fit_polynomial(const std::vector<double> &x, const std::vector<double> &y,
                                   int degree, const std::vector<double> &weights = {});

/* A profile as the calibration sees it: (along, across) per sample in the model's image
 * (undistorted when a camera is given), NaN when the sample has no stripe, and the sample
 * strengths (used to place the slab edges at half strength; may be empty). */
using AlongAcross = std::vector<Eigen::Vector2d>;
struct CalibrationProfile {
  AlongAcross samples;
  std::vector<float> strength;
};

/* Raw profile positions (px of the stream) -> (along, across) of the model's image:
 * undistorted with `camera` (at the stream size) when given. */
CalibrationProfile make_calibration_profile(const std::vector<float> &positions,
                                            const std::vector<float> &strength,
                                            ProfileGeometry geometry, const CameraModel *camera);

/* A run of consecutive samples lying on one straight image line (a flat surface). */
struct FlatRun {
  int first = 0, last = 0;      /* sample indices, inclusive */
  double a = 0, b = 0;          /* across = a + b * along (least squares) */
  double rms_px = 0;
  int samples() const { return last - first + 1; }
  double across_at(double along) const { return a + b * along; }
};
struct RunOptions {
  double jump_px = 1.5;    /* a step larger than this between neighbours ends a run */
  int max_gap = 2;         /* missing samples bridged inside a run */
  int min_samples = 12;    /* shorter runs are ignored (walls, edges, noise) */
  double max_rms_px = 0.6; /* a run must be straight */
};
std::vector<FlatRun> find_flat_runs(const AlongAcross &profile, const RunOptions &options = {});

/* A slab of known height spanning [x_min, x_max] across the belt (world x, mm). */
struct CalibrationSlab {
  double height_mm = 0;
  double x_min_mm = 0, x_max_mm = 0;
};
/* The slabs of a laserscenesrc scene file: simulation/calibration_slabs.h. */

enum class CameraSide { Upstream, Downstream };

struct PolyCalibrationOptions {
  int degree = 2;                              /* 000: quadratic */
  CameraSide side = CameraSide::Upstream;      /* the camera looks along (upstream) or against
                                                  (downstream) the motion: fixes the sign of x */
  RunOptions runs;
  double level_tolerance_px = 1.5;             /* runs closer than this are one level */
  double min_level_fraction = 0.003;           /* levels with fewer samples are noise */
  /* Where y_offset = 0 (eq. 2), along px. For undistorted profiles of a camera pitched about
   * x only (000's geometry) eq. 2 is exact with the principal point (cx for columns, cy for
   * rows): the tool passes it. Unset: estimated from the slab ends (A = x0 - u0 B over the
   * levels), which is poorly conditioned (a fraction of a pixel of edge error moves it by
   * pixels), so give it whenever the camera is known. */
  std::optional<double> reference_along_px;
};

struct LevelReport {
  double height_mm = 0;       /* known height (0 = belt) */
  int samples = 0, frames = 0;
  double x_offset_px = 0;     /* median */
  double height_rms_mm = 0, height_max_mm = 0; /* eq. 1 residuals of its samples */
  int edges = 0;              /* slab ends used for eq. 2-3 */
  double ratio_mm_per_px = 0; /* measured at this level */
  double edge_rms_mm = 0, edge_max_mm = 0;     /* x residuals of its edges */
};

struct PolyCalibration {
  LinePolynomialModel model;
  std::vector<LevelReport> levels; /* belt first, then slabs by height */
  double height_rms_mm = 0, edge_rms_mm = 0;
  int frames = 0;
};

/* `profiles`: one per frame, from make_calibration_profile; image_width/height: the model's
 * image size. Throws std::runtime_error with a one-line reason (no belt, level count mismatch, too
 * few levels for the degree, no slab edges). */
PolyCalibration calibrate_polynomial(const std::vector<CalibrationProfile> &profiles,
                                     const std::vector<CalibrationSlab> &slabs,
                                     ProfileGeometry geometry, int image_width, int image_height,
                                     bool undistorted, const PolyCalibrationOptions &options = {});
std::string format_poly_report(const PolyCalibration &c);

/* ---- laser plane -------------------------------------------------------------------------- */

struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); /* unit */
  double distance = 0;                                /* normal . X = distance */
  double rms = 0;                                     /* inliers, orthogonal */
  double threshold = 0;                               /* RANSAC inlier threshold used */
  int points = 0, inliers = 0;
};
/* RANSAC (seeded, deterministic) then least squares on the inliers. Candidate planes through
 * three points of different groups (views, levels: each is a line, so a plane through one
 * group alone is meaningless) are scored by the median over the groups of each group's
 * median absolute residual, so that no group dominates by its size; without groups, by the
 * median absolute residual (LMedS). The inlier threshold is automatic: 4 x a robust sigma
 * (1.4826 x that score), at least `min_threshold`. The result has distance >= 0 (the normal
 * points away from the origin, the camera centre). Throws std::runtime_error for fewer than 3
 * points or collinear data. */
PlaneFit fit_plane_ransac(const std::vector<Eigen::Vector3d> &points,
                          const std::vector<int> &groups = {}, double min_threshold = 0.02,
                          unsigned seed = 1);

/* A checkerboard view: corners (pixels, OpenCV order for `board`) and the laser pixels of the
 * same frame (raw image pixels). */
struct BoardView {
  std::string name;
  std::vector<cv::Point2f> corners;
  std::vector<Eigen::Vector2d> laser_pixels;
};

/* Board pose (board -> camera) by PnP on the undistorted corners; nullopt if it fails. */
std::optional<Eigen::Isometry3d> board_pose(const CameraModel &camera, const BoardSpec &board,
                                            const std::vector<cv::Point2f> &corners,
                                            double *rms_px = nullptr);

struct BoardViewReport {
  std::string name;
  bool used = false;
  double pnp_rms_px = 0;
  int laser_points = 0; /* on the board */
  std::string note;
};

struct LaserPlaneCalibration {
  PlaneFit plane; /* camera frame */
  std::vector<BoardViewReport> views;
  std::vector<Eigen::Vector3d> points; /* all laser points on the boards, camera frame */
};

/* Throws std::runtime_error when fewer than two views give laser points or the points are
 * (nearly) collinear. */
LaserPlaneCalibration calibrate_laser_plane(const CameraModel &camera, const BoardSpec &board,
                                            const std::vector<BoardView> &views);

/* The laser sheet from slab profiles (method 3): raw pixels of the stripe on surfaces of known
 * height (world z), with the camera pose. */
struct HeightPixels {
  double height_mm = 0;
  std::vector<Eigen::Vector2d> pixels;
};
LaserPlaneCalibration calibrate_plane_from_heights(const CameraModel &camera,
                                                   const Eigen::Isometry3d &camera_to_world,
                                                   const std::vector<HeightPixels> &levels);
/* The levels of slab profiles as raw pixels (the segmentation of calibrate_polynomial):
 * profiles are raw positions with their geometry; the camera undistorts for the
 * segmentation. Throws std::runtime_error like calibrate_polynomial. */
std::vector<HeightPixels> slab_level_pixels(const std::vector<std::vector<float>> &positions,
                                            ProfileGeometry geometry, const CameraModel &camera,
                                            const std::vector<CalibrationSlab> &slabs,
                                            const PolyCalibrationOptions &options = {});

/* Surface levels of slab profiles (the segmentation shared by 1 and 3). */
struct SurfaceLevel {
  double height_mm = 0;
  std::vector<std::pair<int, int>> members; /* (frame, sample) */
  double x_offset_px = 0;                    /* median distance from the belt line */
};
struct LevelSegmentation {
  double belt_a = 0, belt_b = 0; /* belt line across = a + b * along */
  std::vector<SurfaceLevel> levels; /* belt first, then slabs in increasing height */
  std::vector<std::vector<FlatRun>> runs; /* per frame */
  std::vector<std::vector<int>> run_level; /* per frame and run: level index or -1 */
};
LevelSegmentation segment_levels(const std::vector<CalibrationProfile> &profiles,
                                 const std::vector<CalibrationSlab> &slabs,
                                 const PolyCalibrationOptions &options = {});

/* ---- world frame -------------------------------------------------------------------------- */

struct WorldFrameInput {
  Eigen::Isometry3d floor_board_to_camera;   /* a board lying flat on the belt */
  BoardSpec board;
  Eigen::Vector3d floor_board_centre_world{0, 0, 0}; /* where its centre is (z = thickness) */
  std::vector<Eigen::Isometry3d> motion_board_to_camera; /* the board translated along the
                                                            conveyor, in travel order */
  std::vector<double> motion_travel_mm;      /* optional: travel of each motion view */
  std::optional<Eigen::Vector3d> sheet_normal_camera; /* fallback for the motion direction */
  CameraSide side = CameraSide::Upstream;
};
struct WorldFrame {
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();
  bool motion_from_board = false;
  double motion_rms_mm = 0;      /* board centres' distance from the fitted line */
  double travel_scale = 0;       /* measured / given travel (1 = the given speed is right) */
  double sheet_tilt_deg = 0;     /* angle between the sheet normal and the motion, if known */
};
/* Throws std::runtime_error with a one-line reason. */
WorldFrame calibrate_world_frame(const WorldFrameInput &input);

/* Centre of a board (mean of its inner corners) in board coordinates. */
Eigen::Vector3d board_centre(const BoardSpec &board);

}  // namespace laser3d
