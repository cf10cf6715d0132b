/* gst-laser3d: calibration of the cone-laser pipe sensor (002 section III.C and appendix G).
 *
 *  1. Camera (G.0.1): checkerboard views -> pinhole (5 coefficients, 002 III.C.1) or fisheye
 *     model by cv::calibrateCamera / cv::fisheye::calibrate, with the RMS reprojection error of
 *     every view and rejection of bad views (a view whose error exceeds both an absolute limit
 *     and a multiple of the median is dropped and the camera recalibrated without it, worst first).
 *  2. Mirror alignment aid (G.0.2, III.C.2): an ellipse fit to the ring on a plane
 *     perpendicular to the optical axis; the person turns the mirror screws until the major and
 *     minor radii are equal. A cone tilted by tau cuts that plane in an ellipse of eccentricity
 *     e = sin(tau) / cos(alpha) (the plane makes 90 deg - tau with the axis), so the aid also
 *     prints tau = asin(e cos(alpha)) (its sign is not observable from one ring).
 *  3. Cone characterisation (G.0.3, III.C.3): rings on a plane at several known distances ->
 *     apex, axis and half angle by least squares -> the sensor file (cone_model.h). Start as the
 *     document does (a line through the ring centres gives the axis, the radii extrapolate to the
 *     apex), then every ring point's orthogonal distance to the cone, rho cos(alpha) -
 *     h sin(alpha) (h along the axis from the apex, rho from the axis), is minimised over the six
 *     parameters (alpha, t_x, t_y, t_z, phi, omega) by Levenberg-Marquardt.
 */
#pragma once

#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace laser3d {

/* ---- 1. camera ------------------------------------------------------------------------------ */

struct BoardSpec {
  int cols = 9, rows = 6;  /* inner corners */
  double square_mm = 25;
  std::vector<cv::Point3f> object_points() const; /* row-major, z = 0, as OpenCV detects them */
};

/* Corners of a checkerboard in an 8-bit gray image, refined to sub-pixel (cornerSubPix);
 * nullopt when the board is not found completely. */
std::optional<std::vector<cv::Point2f>> find_checkerboard(const cv::Mat &gray, const BoardSpec &board);

struct CalibrationView {
  std::string name;                 /* file name or frame number, for the report */
  std::vector<cv::Point2f> corners; /* empty: the board was not found */
};

struct CameraCalibrationOptions {
  LensModel lens = LensModel::Pinhole;
  double reject_above_px = 0.5;   /* a view is bad only above this RMS... */
  double reject_factor = 3.0;     /* ...and above this multiple of the median view RMS */
  int min_views = 4;              /* never drop below this many views */
};

struct ViewReport {
  std::string name;
  bool found = false;
  bool used = false;
  double rms_px = 0; /* reprojection RMS with the final camera (also for rejected views) */
  std::string note;  /* why it was not used */
};

struct CameraCalibration {
  CameraModel camera;
  double rms_px = 0;         /* over the used views' corners */
  int used_views = 0;
  std::vector<ViewReport> views;
  std::vector<cv::Vec3d> rvecs, tvecs; /* per view (zero for views without a board) */
};

/* Throws std::runtime_error with a one-line reason (fewer than min_views usable views, OpenCV
 * failure). */
CameraCalibration calibrate_camera(const std::vector<CalibrationView> &views, const BoardSpec &board,
                                   cv::Size image_size, const CameraCalibrationOptions &options = {});
/* A readable multi-line report: camera, overall RMS, one line per view. */
std::string format_calibration_report(const CameraCalibration &calibration);

/* ---- 2. ellipse (mirror alignment) --------------------------------------------------------- */

struct EllipseFit {
  bool valid = false;
  int points = 0, inliers = 0;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double major = 0, minor = 0; /* semi-axes (radii) */
  double angle_deg = 0;        /* direction of the major axis, image convention */
  double rms = 0;              /* RMS geometric distance of the inliers (approximate) */
  double ratio() const { return major > 0 ? minor / major : 0; }
};
/* Direct least-squares ellipse (cv::fitEllipseDirect) with one rejection round at 4 robust
 * sigmas; nullopt-like (valid = false) for fewer than 6 points. */
EllipseFit fit_ellipse(const std::vector<Eigen::Vector2d> &points);
/* Cone tilt implied by the ellipse of its cut with a perpendicular plane (deg, >= 0). */
double tilt_from_ellipse_deg(const EllipseFit &ellipse, double half_angle_deg);

/* ---- 3. cone characterisation ------------------------------------------------------------- */

/* One cross-cut of the cone: ring pixels in the ideal (undistorted) image of the camera `k`, on
 * a plane n . X = distance (camera frame, mm; n = optical axis by default). */
struct RingObservation {
  double distance_mm = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector2d> pixels;
};

struct RingSummary {
  double distance_mm = 0;
  int points = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero(); /* mm, camera frame */
  double radius_mm = 0;                              /* mean */
  double rms_mm = 0;                                 /* orthogonal distance to the fitted cone */
};

struct ConeCharacterization {
  ConeSensor sensor;
  double rms_mm = 0;                 /* all points, orthogonal distance to the cone */
  int points = 0;
  /* 1-sigma uncertainties from the residuals and the Jacobian */
  double half_angle_sigma_deg = 0, tz_sigma_mm = 0, tx_sigma_mm = 0, ty_sigma_mm = 0;
  double phi_sigma_deg = 0, omega_sigma_deg = 0;
  std::vector<RingSummary> rings;
  int iterations = 0;
};

/* Throws std::runtime_error when fewer than two rings (or too few points) are given, or when
 * the camera centre ends up outside the fitted cone. */
ConeCharacterization characterize_cone(const std::vector<RingObservation> &rings, const Intrinsics &k);
std::string format_characterization_report(const ConeCharacterization &c);

}  // namespace laser3d
