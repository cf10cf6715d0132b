#include "calibration.h"

#include <laser3d/core/numeric.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace laser3d {

namespace {


/* ---- camera helpers ---- */

struct CameraSolution {
  cv::Mat k, d;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
};

CameraSolution solve_camera(const std::vector<std::vector<cv::Point3f>> &object,
                            const std::vector<std::vector<cv::Point2f>> &image, cv::Size size,
                            LensModel lens) {
  CameraSolution s;
  if (lens == LensModel::Fisheye) {
    cv::Matx33d k;
    cv::Vec4d d;
    std::vector<cv::Vec3d> r, t;
    s.rms = cv::fisheye::calibrate(object, image, size, k, d, r, t,
                                   cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
    s.k = cv::Mat(k);
    s.d = cv::Mat(d);
    for (size_t i = 0; i < r.size(); ++i) {
      s.rvecs.push_back(cv::Mat(r[i]).clone());
      s.tvecs.push_back(cv::Mat(t[i]).clone());
    }
  } else {
    /* 002 III.C.1: 3 radial + 2 tangential coefficients, no skew */
    s.rms = cv::calibrateCamera(object, image, size, s.k, s.d, s.rvecs, s.tvecs, 0,
                                cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  }
  return s;
}

double view_rms(const std::vector<cv::Point3f> &object, const std::vector<cv::Point2f> &image,
                const cv::Mat &rvec, const cv::Mat &tvec, const cv::Mat &k, const cv::Mat &d,
                LensModel lens) {
  std::vector<cv::Point2f> projected;
  if (lens == LensModel::Fisheye) {
    cv::fisheye::projectPoints(object, projected, rvec, tvec, k, d);
  } else {
    cv::projectPoints(object, rvec, tvec, k, d, projected);
  }
  double sse = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    const cv::Point2f e = projected[i] - image[i];
    sse += double(e.x) * e.x + double(e.y) * e.y;
  }
  return std::sqrt(sse / double(std::max<size_t>(1, image.size())));
}

/* Pose of a view with a known camera (for the report of rejected views). */
bool solve_pose(const std::vector<cv::Point3f> &object, const std::vector<cv::Point2f> &image,
                const cv::Mat &k, const cv::Mat &d, LensModel lens, cv::Mat *rvec, cv::Mat *tvec) {
  if (lens == LensModel::Fisheye) {
    std::vector<cv::Point2f> normalized;
    cv::fisheye::undistortPoints(image, normalized, k, d);
    return cv::solvePnP(object, normalized, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), *rvec, *tvec);
  }
  return cv::solvePnP(object, image, k, d, *rvec, *tvec);
}

CameraModel to_camera_model(const cv::Mat &k, const cv::Mat &d, cv::Size size, LensModel lens) {
  CameraModel m;
  m.width = size.width;
  m.height = size.height;
  m.fx = k.at<double>(0, 0);
  m.fy = k.at<double>(1, 1);
  m.cx = k.at<double>(0, 2);
  m.cy = k.at<double>(1, 2);
  m.lens = lens;
  m.dist.fill(0);
  const cv::Mat flat = d.reshape(1, 1);
  const int n = std::min<int>(int(flat.total()), 8);
  for (int i = 0; i < n; ++i) m.dist[size_t(i)] = flat.at<double>(0, i);
  m.num_coefficients = lens == LensModel::Fisheye ? 4 : std::max(5, n);
  if (lens == LensModel::Pinhole && n == 5) m.num_coefficients = 5;
  return m;
}

/* ---- small dense Levenberg-Marquardt with a numerical Jacobian ---- */

template <class Residuals>
int levenberg_marquardt(Eigen::VectorXd &x, const Eigen::VectorXd &step, Residuals &&residuals,
                        int max_iterations, Eigen::MatrixXd *normal_matrix, double *final_cost) {
  Eigen::VectorXd r;
  residuals(x, r);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  int it = 0;
  bool converged = false;
  Eigen::MatrixXd j(r.size(), x.size());
  auto jacobian = [&]() { /* central differences */
    for (int c = 0; c < x.size(); ++c) {
      Eigen::VectorXd xp = x, xm = x, rp, rm;
      xp(c) += step(c);
      xm(c) -= step(c);
      residuals(xp, rp);
      residuals(xm, rm);
      j.col(c) = (rp - rm) / (2 * step(c));
    }
  };
  for (; it < max_iterations && !converged; ++it) {
    jacobian();
    const Eigen::MatrixXd h = j.transpose() * j;
    const Eigen::VectorXd g = j.transpose() * r;
    bool accepted = false;
    for (int tries = 0; tries < 12 && !accepted; ++tries) {
      Eigen::MatrixXd damped = h;
      damped.diagonal() += lambda * h.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd dx = damped.ldlt().solve(-g);
      Eigen::VectorXd trial = x + dx, rt;
      residuals(trial, rt);
      const double trial_cost = rt.allFinite() ? rt.squaredNorm() : HUGE_VAL;
      if (trial_cost <= cost) {
        /* converged: steps far below the differentiation steps, or no relative gain left */
        const bool tiny = dx.cwiseAbs().cwiseQuotient(step).maxCoeff() < 1e-3 ||
                          cost - trial_cost <= 1e-12 * cost;
        x = trial;
        r = rt;
        cost = trial_cost;
        lambda = std::max(lambda / 10, 1e-12);
        accepted = true;
        converged = tiny;
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) break;
  }
  if (normal_matrix) {
    jacobian();
    *normal_matrix = j.transpose() * j;
  }
  if (final_cost) *final_cost = cost;
  return it;
}

ConeSensor sensor_from_parameters(const Eigen::VectorXd &p) {
  ConeSensor s;
  s.half_angle_deg = p(0);
  s.tx_mm = p(1);
  s.ty_mm = p(2);
  s.tz_mm = p(3);
  s.phi_deg = p(4);
  s.omega_deg = p(5);
  return s;
}

}  // namespace

/* ---- 1. camera ------------------------------------------------------------------------------ */

std::vector<cv::Point3f> BoardSpec::object_points() const {
  std::vector<cv::Point3f> points;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      points.emplace_back(float(c * square_mm), float(r * square_mm), 0.0f);
  return points;
}

std::optional<std::vector<cv::Point2f>> find_checkerboard(const cv::Mat &gray, const BoardSpec &board) {
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.cols, board.rows);
  if (!cv::findChessboardCorners(gray, pattern, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
    return std::nullopt;
  if (int(corners.size()) != board.cols * board.rows) return std::nullopt;
  /* refinement window: a third of the smallest corner spacing, so it never reaches the next
   * corner */
  double spacing = HUGE_VAL;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c + 1 < board.cols; ++c)
      spacing = std::min<double>(spacing, cv::norm(corners[size_t(r * board.cols + c + 1)] -
                                                   corners[size_t(r * board.cols + c)]));
  const int half = std::clamp(int(spacing / 3), 2, 11);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  return corners;
}

CameraCalibration calibrate_camera(const std::vector<CalibrationView> &views, const BoardSpec &board,
                                   cv::Size size, const CameraCalibrationOptions &opt) {
  CameraCalibration out;
  const std::vector<cv::Point3f> object = board.object_points();
  const size_t expected = object.size();
  std::vector<size_t> used;
  out.views.resize(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    ViewReport &v = out.views[i];
    v.name = views[i].name;
    v.found = views[i].corners.size() == expected;
    if (v.found) {
      used.push_back(i);
    } else {
      v.note = views[i].corners.empty() ? "board not found"
                                        : "wrong corner count " + std::to_string(views[i].corners.size());
    }
  }
  const int min_views = std::max(opt.min_views, 3);
  if (int(used.size()) < min_views)
    throw std::runtime_error("only " + std::to_string(used.size()) + " of " + std::to_string(views.size()) +
                             " views show the whole " + std::to_string(board.cols) + "x" +
                             std::to_string(board.rows) + " board; need at least " +
                             std::to_string(min_views));

  CameraSolution solution;
  for (;;) {
    std::vector<std::vector<cv::Point3f>> obj(used.size(), object);
    std::vector<std::vector<cv::Point2f>> img;
    for (size_t i : used) img.push_back(views[i].corners);
    try {
      solution = solve_camera(obj, img, size, opt.lens);
    } catch (const cv::Exception &e) {
      throw std::runtime_error(std::string("OpenCV calibration failed: ") + e.what());
    }
    std::vector<double> rms(used.size());
    for (size_t u = 0; u < used.size(); ++u)
      rms[u] = view_rms(object, img[u], solution.rvecs[u], solution.tvecs[u], solution.k, solution.d, opt.lens);
    const double med = median(rms);
    const size_t worst = size_t(std::max_element(rms.begin(), rms.end()) - rms.begin());
    const double limit = std::max(opt.reject_above_px, opt.reject_factor * med);
    if (rms[worst] > limit && int(used.size()) > min_views) {
      ViewReport &v = out.views[used[worst]];
      v.note = "rejected: reprojection RMS " + fixed(rms[worst], 3) + " px > " + fixed(limit, 3) +
               " px (max of " + fixed(opt.reject_above_px, 2) + " px and " + fixed(opt.reject_factor, 1) +
               " x median " + fixed(med, 3) + " px)";
      used.erase(used.begin() + long(worst));
      continue;
    }
    break;
  }

  out.camera = to_camera_model(solution.k, solution.d, size, opt.lens);
  out.used_views = int(used.size());
  out.rvecs.assign(views.size(), cv::Vec3d(0, 0, 0));
  out.tvecs.assign(views.size(), cv::Vec3d(0, 0, 0));
  double sse = 0;
  size_t count = 0;
  for (size_t u = 0; u < used.size(); ++u) {
    ViewReport &v = out.views[used[u]];
    v.used = true;
    v.rms_px = view_rms(object, views[used[u]].corners, solution.rvecs[u], solution.tvecs[u], solution.k,
                        solution.d, opt.lens);
    sse += v.rms_px * v.rms_px * double(expected);
    count += expected;
    out.rvecs[used[u]] = cv::Vec3d(solution.rvecs[u].reshape(1, 3));
    out.tvecs[used[u]] = cv::Vec3d(solution.tvecs[u].reshape(1, 3));
  }
  out.rms_px = std::sqrt(sse / double(std::max<size_t>(1, count)));
  /* rejected views: their error with the final camera (pose by PnP) */
  for (size_t i = 0; i < views.size(); ++i) {
    ViewReport &v = out.views[i];
    if (!v.found || v.used) continue;
    cv::Mat rvec, tvec;
    if (solve_pose(object, views[i].corners, solution.k, solution.d, opt.lens, &rvec, &tvec))
      v.rms_px = view_rms(object, views[i].corners, rvec, tvec, solution.k, solution.d, opt.lens);
  }
  return out;
}

std::string format_calibration_report(const CameraCalibration &c) {
  std::ostringstream s;
  const CameraModel &m = c.camera;
  s << "camera " << m.width << "x" << m.height << " (" << (m.lens == LensModel::Fisheye ? "fisheye" : "pinhole")
    << "): fx " << fixed(m.fx, 3) << " fy " << fixed(m.fy, 3) << " cx " << fixed(m.cx, 3) << " cy "
    << fixed(m.cy, 3) << "\n";
  s << "distortion:";
  const int n = m.lens == LensModel::Fisheye ? 4 : m.num_coefficients;
  for (int i = 0; i < n; ++i) s << " " << fixed(m.dist[size_t(i)], 6);
  s << "\n";
  s << "reprojection RMS " << fixed(c.rms_px, 4) << " px over " << c.used_views << " of " << c.views.size()
    << " views\n";
  for (const ViewReport &v : c.views) {
    s << "  " << (v.used ? "used    " : v.found ? "REJECTED" : "no board") << " " << v.name;
    if (v.found) s << "  rms " << fixed(v.rms_px, 4) << " px";
    if (!v.note.empty()) s << "  (" << v.note << ")";
    s << "\n";
  }
  return s.str();
}

/* ---- 2. ellipse ----------------------------------------------------------------------------- */

namespace {

/* Approximate geometric distance of p from the ellipse: radial distance along the ray from the
 * centre (exact for circles; second order in the eccentricity otherwise). */
double ellipse_distance(const EllipseFit &e, const Eigen::Vector2d &p) {
  const double a = e.angle_deg * kDeg;
  const Eigen::Vector2d q = p - e.center;
  const double x = q.x() * std::cos(a) + q.y() * std::sin(a), y = -q.x() * std::sin(a) + q.y() * std::cos(a);
  const double r = std::hypot(x, y);
  if (r == 0) return e.minor;
  const double c = x / r, s = y / r;
  const double boundary = 1.0 / std::sqrt(c * c / (e.major * e.major) + s * s / (e.minor * e.minor));
  return r - boundary;
}

EllipseFit direct_ellipse(const std::vector<Eigen::Vector2d> &pts) {
  EllipseFit e;
  e.points = int(pts.size());
  if (pts.size() < 6) return e;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto &p : pts) mean += p;
  mean /= double(pts.size());
  std::vector<cv::Point2f> centred;
  for (const auto &p : pts) centred.emplace_back(float(p.x() - mean.x()), float(p.y() - mean.y()));
  cv::RotatedRect box;
  try {
    box = cv::fitEllipseDirect(centred);
  } catch (const cv::Exception &) {
    return e;
  }
  if (!(box.size.width > 0) || !(box.size.height > 0)) return e;
  e.center = mean + Eigen::Vector2d(box.center.x, box.center.y);
  const double w = box.size.width / 2.0, h = box.size.height / 2.0;
  if (w >= h) {
    e.major = w;
    e.minor = h;
    e.angle_deg = box.angle;
  } else {
    e.major = h;
    e.minor = w;
    e.angle_deg = box.angle + 90;
  }
  e.angle_deg = std::fmod(e.angle_deg + 360.0, 180.0);
  e.valid = std::isfinite(e.major) && std::isfinite(e.minor);
  return e;
}

}  // namespace

EllipseFit fit_ellipse(const std::vector<Eigen::Vector2d> &points) {
  EllipseFit e = direct_ellipse(points);
  if (!e.valid) return e;
  std::vector<double> dist(points.size());
  for (size_t i = 0; i < points.size(); ++i) dist[i] = std::abs(ellipse_distance(e, points[i]));
  const double limit = std::max(4 * kMadToSigma * median(dist), 1e-6);
  std::vector<Eigen::Vector2d> kept;
  for (size_t i = 0; i < points.size(); ++i)
    if (dist[i] <= limit) kept.push_back(points[i]);
  if (kept.size() < points.size() && kept.size() >= 6) {
    const EllipseFit refit = direct_ellipse(kept);
    if (refit.valid) e = refit;
  }
  e.points = int(points.size());
  e.inliers = int(kept.size());
  double sse = 0;
  for (const auto &p : kept) sse += std::pow(ellipse_distance(e, p), 2);
  e.rms = std::sqrt(sse / double(std::max<size_t>(1, kept.size())));
  return e;
}

double tilt_from_ellipse_deg(const EllipseFit &e, double half_angle_deg) {
  if (!e.valid || !(e.major > 0)) return 0;
  const double ratio = std::min(1.0, e.minor / e.major);
  const double eccentricity = std::sqrt(1 - ratio * ratio);
  return std::asin(std::min(1.0, eccentricity * std::cos(half_angle_deg * kDeg))) / kDeg;
}

/* ---- 3. cone characterisation ------------------------------------------------------------- */

ConeCharacterization characterize_cone(const std::vector<RingObservation> &rings, const Intrinsics &k) {
  if (rings.size() < 2) throw std::runtime_error("cone characterisation needs rings at two or more distances");
  ConeCharacterization out;
  /* back-project every ring pixel onto its plane */
  std::vector<std::vector<Eigen::Vector3d>> points(rings.size());
  for (size_t r = 0; r < rings.size(); ++r) {
    const RingObservation &obs = rings[r];
    const Eigen::Vector3d n = obs.normal.normalized();
    for (const Eigen::Vector2d &u : obs.pixels) {
      const Eigen::Vector3d ray((u.x() - k.cx) / k.fx, (u.y() - k.cy) / k.fy, 1.0);
      const double denom = n.dot(ray);
      if (!(std::abs(denom) > 1e-9)) continue;
      const double s = obs.distance_mm / denom;
      if (s > 0) points[r].push_back(s * ray);
    }
    if (points[r].size() < 12)
      throw std::runtime_error("ring at " + fixed(obs.distance_mm, 1) + " mm has only " +
                               std::to_string(points[r].size()) + " points");
  }

  /* start (002 G.0.3): circle per ring in its plane, a line through the centres is the axis,
   * the radii extrapolate linearly to the apex */
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> radii;
  for (size_t r = 0; r < rings.size(); ++r) {
    const Eigen::Vector3d n = rings[r].normal.normalized();
    const Eigen::Vector3d e1 = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
                                   .cross(n)
                                   .normalized()
                                   .cross(n)
                                   .normalized();
    const Eigen::Vector3d e2 = n.cross(e1);
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d &p : points[r]) {
      const double x = p.dot(e1), y = p.dot(e2);
      const Eigen::Vector3d row(x, y, 1.0);
      ata += row * row.transpose();
      atb -= row * (x * x + y * y);
    }
    const Eigen::Vector3d s = ata.ldlt().solve(atb);
    const double cx = -s.x() / 2, cy = -s.y() / 2;
    const double radius = std::sqrt(std::max(cx * cx + cy * cy - s.z(), 0.0));
    centres.push_back(cx * e1 + cy * e2 + rings[r].distance_mm * n);
    radii.push_back(radius);
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto &c : centres) mean += c;
  mean /= double(centres.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto &c : centres) scatter += (c - mean) * (c - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Eigen::Vector3d axis = eig.eigenvectors().col(2);
  if (axis.z() < 0) axis = -axis;
  /* radius = tan(alpha) (s - s_apex) along the axis */
  double sm = 0, rm = 0;
  std::vector<double> s(centres.size());
  for (size_t r = 0; r < centres.size(); ++r) {
    s[r] = (centres[r] - mean).dot(axis);
    sm += s[r];
    rm += radii[r];
  }
  sm /= double(s.size());
  rm /= double(s.size());
  double sxy = 0, sxx = 0;
  for (size_t r = 0; r < s.size(); ++r) {
    sxy += (s[r] - sm) * (radii[r] - rm);
    sxx += (s[r] - sm) * (s[r] - sm);
  }
  if (!(sxx > 0)) throw std::runtime_error("the rings are all at the same distance");
  const double slope = sxy / sxx;
  if (!(slope > 0)) throw std::runtime_error("ring radii do not grow with distance: not a cone opening away from the camera");
  const double s_apex = sm - rm / slope;
  const Eigen::Vector3d apex = mean + (s_apex) * axis;

  Eigen::VectorXd p(6);
  p(0) = std::atan(slope) / kDeg;
  /* axis = R^T e_z = (-sin omega, sin phi cos omega, cos phi cos omega) */
  p(5) = -std::asin(std::clamp(axis.x(), -1.0, 1.0)) / kDeg;
  p(4) = std::atan2(axis.y(), axis.z()) / kDeg;
  {
    ConeSensor tmp = sensor_from_parameters(p);
    const Eigen::Vector3d t = -(tmp.rotation() * apex);
    p(1) = t.x();
    p(2) = t.y();
    p(3) = t.z();
  }

  std::vector<Eigen::Vector3d> all;
  for (const auto &ring : points) all.insert(all.end(), ring.begin(), ring.end());
  out.points = int(all.size());
  auto residuals = [&](const Eigen::VectorXd &q, Eigen::VectorXd &r) {
    const ConeSensor sensor = sensor_from_parameters(q);
    const Eigen::Matrix3d rot = sensor.rotation();
    const Eigen::Vector3d t = sensor.translation();
    const double ca = std::cos(q(0) * kDeg), sa = std::sin(q(0) * kDeg);
    r.resize(long(all.size()));
    for (size_t i = 0; i < all.size(); ++i) {
      const Eigen::Vector3d x = rot * all[i] + t;
      r(long(i)) = std::hypot(x.x(), x.y()) * ca - x.z() * sa; /* orthogonal distance to the cone */
    }
  };
  Eigen::VectorXd step(6);
  step << 1e-5, 1e-4, 1e-4, 1e-4, 1e-5, 1e-5;
  Eigen::MatrixXd normal;
  double cost = 0;
  out.iterations = levenberg_marquardt(p, step, residuals, 100, &normal, &cost);
  out.sensor = sensor_from_parameters(p);
  const double dof = std::max(1.0, double(all.size()) - 6);
  const double sigma2 = cost / dof;
  out.rms_mm = std::sqrt(cost / double(all.size()));
  const Eigen::MatrixXd cov = sigma2 * normal.ldlt().solve(Eigen::MatrixXd::Identity(6, 6));
  out.half_angle_sigma_deg = std::sqrt(std::max(cov(0, 0), 0.0));
  out.tx_sigma_mm = std::sqrt(std::max(cov(1, 1), 0.0));
  out.ty_sigma_mm = std::sqrt(std::max(cov(2, 2), 0.0));
  out.tz_sigma_mm = std::sqrt(std::max(cov(3, 3), 0.0));
  out.phi_sigma_deg = std::sqrt(std::max(cov(4, 4), 0.0));
  out.omega_sigma_deg = std::sqrt(std::max(cov(5, 5), 0.0));

  for (size_t r = 0; r < rings.size(); ++r) {
    RingSummary summary;
    summary.distance_mm = rings[r].distance_mm;
    summary.points = int(points[r].size());
    summary.center = centres[r];
    summary.radius_mm = radii[r];
    double sse = 0;
    const double ca = std::cos(out.sensor.half_angle_deg * kDeg), sa = std::sin(out.sensor.half_angle_deg * kDeg);
    for (const Eigen::Vector3d &x : points[r]) {
      const Eigen::Vector3d q = out.sensor.to_projector(x);
      sse += std::pow(std::hypot(q.x(), q.y()) * ca - q.z() * sa, 2);
    }
    summary.rms_mm = std::sqrt(sse / double(points[r].size()));
    out.rings.push_back(summary);
  }
  if (!(out.sensor.cone_residual(Eigen::Vector3d::Zero()) < 0))
    throw std::runtime_error("the fitted cone does not contain the camera centre (check the distances)");
  return out;
}

std::string format_characterization_report(const ConeCharacterization &c) {
  std::ostringstream s;
  const ConeSensor &x = c.sensor;
  s << "cone half angle " << fixed(x.half_angle_deg, 4) << " +- " << fixed(c.half_angle_sigma_deg, 4) << " deg\n";
  s << "base distance t_z " << fixed(x.tz_mm, 3) << " +- " << fixed(c.tz_sigma_mm, 3) << " mm\n";
  s << "apex offset t_x " << fixed(x.tx_mm, 3) << " +- " << fixed(c.tx_sigma_mm, 3) << " mm, t_y "
    << fixed(x.ty_mm, 3) << " +- " << fixed(c.ty_sigma_mm, 3) << " mm\n";
  s << "axis tilt phi " << fixed(x.phi_deg, 4) << " +- " << fixed(c.phi_sigma_deg, 4) << " deg, omega "
    << fixed(x.omega_deg, 4) << " +- " << fixed(c.omega_sigma_deg, 4) << " deg\n";
  s << "residual RMS " << fixed(c.rms_mm, 4) << " mm over " << c.points << " points, " << c.iterations
    << " iterations\n";
  for (const RingSummary &r : c.rings)
    s << "  plane " << fixed(r.distance_mm, 2) << " mm: " << r.points << " points, centre (" << fixed(r.center.x(), 3)
      << ", " << fixed(r.center.y(), 3) << ") mm, radius " << fixed(r.radius_mm, 3) << " mm, rms "
      << fixed(r.rms_mm, 4) << " mm\n";
  return s.str();
}

}  // namespace laser3d
