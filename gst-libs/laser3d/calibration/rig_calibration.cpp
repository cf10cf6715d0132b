// SPDX-License-Identifier: LGPL-2.1-or-later
/* Rig calibration; the method is described in rig_calibration.h. */
#include "rig_calibration.h"

#include <laser3d/core/numeric.h>

#include <opencv2/calib3d.hpp>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace laser3d {

namespace {

/* A rotation vector and a translation: x' = R(r) x + t. */
struct Pose {
  Eigen::Vector3d r = Eigen::Vector3d::Zero(), t = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation() const {
    const double a = r.norm();
    return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, r / a).toRotationMatrix();
  }
  static Pose from(const Eigen::Matrix3d &rot, const Eigen::Vector3d &trans) {
    Pose p;
    const Eigen::AngleAxisd aa(rot);
    p.r = aa.axis() * aa.angle();
    p.t = trans;
    return p;
  }
};

/* Board -> camera c from the corners alone (the camera's own model undistorts them). */
bool board_pose(const CameraModel &camera, const std::vector<cv::Point3f> &object,
                const std::vector<cv::Point2f> &corners, Eigen::Matrix3d *rot, Eigen::Vector3d *trans) {
  std::vector<cv::Point2f> normalized;
  for (const cv::Point2f &c : corners) {
    const auto n = camera.pixel_to_normalized(Eigen::Vector2d(c.x, c.y));
    if (!n) return false;
    normalized.emplace_back(float(n->x()), float(n->y()));
  }
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, normalized, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec)) return false;
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) (*rot)(a, b) = r.at<double>(a, b);
    (*trans)(a) = tvec.at<double>(a);
  }
  return true;
}

cv::Mat camera_matrix(const CameraModel &c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

cv::Mat distortion(const CameraModel &c) {
  const int n = c.lens == LensModel::Fisheye ? 4 : c.num_coefficients;
  cv::Mat d(1, n, CV_64F);
  for (int i = 0; i < n; ++i) d.at<double>(i) = c.dist[size_t(i)];
  return d;
}

/* The intrinsic parameters of a camera that the joint refinement adjusts: fx, fy, cx, cy and
 * the distortion coefficients (5 pinhole, 4 fisheye). */
int intrinsic_count(const CameraModel &c) {
  return 4 + (c.lens == LensModel::Fisheye ? 4 : std::min(c.num_coefficients, 8));
}
double &intrinsic(CameraModel &c, int k) {
  switch (k) {
    case 0: return c.fx;
    case 1: return c.fy;
    case 2: return c.cx;
    case 3: return c.cy;
    default: return c.dist[size_t(k - 4)];
  }
}

/* The joint problem: camera poses 1..N-1, every camera's intrinsics (optional) and the board
 * poses of the used views. Parameter layout: [poses of cameras 1..N-1, 6 each][intrinsics of
 * cameras 0..N-1][boards, 6 each]. */
struct Joint {
  std::vector<CameraModel> cameras;
  const std::vector<std::vector<CalibrationView>> *views = nullptr;
  std::vector<cv::Point3f> object;
  bool refine_intrinsics = true;
  std::vector<int> used;         /* view indices */
  std::vector<Pose> camera_pose; /* [0] = identity, fixed */
  std::vector<Pose> board_pose;  /* per view index (only the used ones matter) */

  int camera_count() const { return int(cameras.size()); }
  int intrinsic_offset(int c) const {
    int o = 6 * (camera_count() - 1);
    if (!refine_intrinsics) return o;
    for (int i = 0; i < c; ++i) o += intrinsic_count(cameras[size_t(i)]);
    return o;
  }
  int board_offset(size_t u) const { return intrinsic_offset(camera_count()) + 6 * int(u); }
  int parameters() const { return board_offset(used.size()); }

  /* residuals of view v in camera c (2 per corner) */
  void residuals(const CameraModel &model, int c, int v, const Pose &cam, const Pose &board, double *out) const {
    const std::vector<cv::Point2f> &corners = (*views)[size_t(c)][size_t(v)].corners;
    const Eigen::Matrix3d rc = cam.rotation(), rb = board.rotation();
    const Eigen::Matrix3d r = rc * rb;
    const Eigen::Vector3d t = rc * board.t + cam.t;
    for (size_t i = 0; i < object.size(); ++i) {
      const Eigen::Vector3d p = r * Eigen::Vector3d(object[i].x, object[i].y, object[i].z) + t;
      const auto px = model.project(p);
      if (!px) {
        out[2 * i] = out[2 * i + 1] = 1e3; /* behind the camera: a large error, still finite */
        continue;
      }
      out[2 * i] = px->x() - corners[i].x;
      out[2 * i + 1] = px->y() - corners[i].y;
    }
  }
  void residuals(int c, int v, double *out) const {
    residuals(cameras[size_t(c)], c, v, camera_pose[size_t(c)], board_pose[size_t(v)], out);
  }

  bool seen(int c, int v) const { return !(*views)[size_t(c)][size_t(v)].corners.empty(); }

  double cost() const {
    double sse = 0;
    std::vector<double> r(2 * object.size());
    for (int v : used)
      for (int c = 0; c < camera_count(); ++c) {
        if (!seen(c, v)) continue;
        residuals(c, v, r.data());
        for (double e : r) sse += e * e;
      }
    return sse;
  }

  /* Normal equations J^T J, J^T r block by block (a residual block depends on its board, its
   * camera's pose and its camera's intrinsics), central-difference derivatives. */
  void normal_equations(Eigen::MatrixXd *h, Eigen::VectorXd *g, size_t *observations) const {
    const int P = parameters();
    h->setZero(P, P);
    g->setZero(P);
    *observations = 0;
    const size_t m = 2 * object.size();
    std::vector<double> r(m), rp(m), rm(m);
    for (size_t u = 0; u < used.size(); ++u) {
      const int v = used[u];
      for (int c = 0; c < camera_count(); ++c) {
        if (!seen(c, v)) continue;
        *observations += m;
        residuals(c, v, r.data());
        /* column groups: (offset in the parameter vector, count) */
        struct Group {
          int offset, count, kind; /* kind 0 board, 1 pose, 2 intrinsics */
        };
        std::vector<Group> groups{{board_offset(u), 6, 0}};
        if (c > 0) groups.push_back({6 * (c - 1), 6, 1});
        if (refine_intrinsics) groups.push_back({intrinsic_offset(c), intrinsic_count(cameras[size_t(c)]), 2});
        int columns = 0;
        for (const Group &gr : groups) columns += gr.count;
        Eigen::MatrixXd jb(m, columns);
        int col = 0;
        for (const Group &gr : groups)
          for (int k = 0; k < gr.count; ++k, ++col) {
            Pose bp = board_pose[size_t(v)], bm = bp, cp = camera_pose[size_t(c)], cm = cp;
            CameraModel mp = cameras[size_t(c)], mm = mp;
            double step;
            if (gr.kind == 2) {
              step = k < 4 ? 1e-3 : 1e-7; /* px; dimensionless coefficients */
              intrinsic(mp, k) += step;
              intrinsic(mm, k) -= step;
            } else {
              Pose &plus = gr.kind == 0 ? bp : cp, &minus = gr.kind == 0 ? bm : cm;
              step = k < 3 ? 1e-7 : 1e-5; /* rad, mm */
              if (k < 3) {
                plus.r(k) += step;
                minus.r(k) -= step;
              } else {
                plus.t(k - 3) += step;
                minus.t(k - 3) -= step;
              }
            }
            residuals(mp, c, v, cp, bp, rp.data());
            residuals(mm, c, v, cm, bm, rm.data());
            for (size_t i = 0; i < m; ++i) jb(long(i), col) = (rp[i] - rm[i]) / (2 * step);
          }
        const Eigen::Map<const Eigen::VectorXd> rv(r.data(), long(m));
        int ca = 0;
        for (const Group &a : groups) {
          const Eigen::MatrixXd ja = jb.middleCols(ca, a.count);
          g->segment(a.offset, a.count) += ja.transpose() * rv;
          int cb = 0;
          for (const Group &b : groups) {
            h->block(a.offset, b.offset, a.count, b.count) += ja.transpose() * jb.middleCols(cb, b.count);
            cb += b.count;
          }
          ca += a.count;
        }
      }
    }
  }

  void apply(const Eigen::VectorXd &delta, Joint *to) const {
    *to = *this;
    for (int c = 1; c < camera_count(); ++c) {
      to->camera_pose[size_t(c)].r += delta.segment(6 * (c - 1), 3);
      to->camera_pose[size_t(c)].t += delta.segment(6 * (c - 1) + 3, 3);
    }
    if (refine_intrinsics)
      for (int c = 0; c < camera_count(); ++c)
        for (int k = 0; k < intrinsic_count(cameras[size_t(c)]); ++k)
          intrinsic(to->cameras[size_t(c)], k) += delta(intrinsic_offset(c) + k);
    for (size_t u = 0; u < used.size(); ++u) {
      to->board_pose[size_t(used[u])].r += delta.segment(board_offset(u), 3);
      to->board_pose[size_t(used[u])].t += delta.segment(board_offset(u) + 3, 3);
    }
  }

  /* Levenberg-Marquardt; returns the iterations. */
  int refine(int max_iterations, Eigen::MatrixXd *final_h, size_t *observations) {
    double cost0 = cost(), lambda = 1e-3;
    int it = 0;
    Eigen::MatrixXd h;
    Eigen::VectorXd g;
    for (; it < max_iterations; ++it) {
      normal_equations(&h, &g, observations);
      bool accepted = false;
      double decrease = 0;
      while (lambda < 1e12) {
        Eigen::MatrixXd a = h;
        a.diagonal() += lambda * h.diagonal().cwiseMax(1e-12);
        const Eigen::VectorXd delta = a.ldlt().solve(-g);
        Joint trial;
        apply(delta, &trial);
        const double c = trial.cost();
        if (std::isfinite(c) && c < cost0) {
          decrease = (cost0 - c) / std::max(cost0, 1e-300);
          *this = trial;
          cost0 = c;
          lambda = std::max(lambda / 10, 1e-12);
          accepted = true;
          break;
        }
        lambda *= 10;
      }
      if (!accepted || decrease < 1e-12) break;
    }
    normal_equations(&h, &g, observations);
    *final_h = h;
    return it;
  }
};

using ViewsPerCamera = std::vector<std::vector<CalibrationView>>;

/* Camera c found the whole board in view v. */
bool board_found(const ViewsPerCamera &views, int c, size_t v, size_t corners) {
  return views[size_t(c)][v].corners.size() == corners;
}

/* 1. intrinsics, camera by camera: into out->cameras[c].intrinsics; returns the camera models. */
std::vector<CameraModel> calibrate_intrinsics(const ViewsPerCamera &views, const std::vector<cv::Size> &image_sizes,
                                              const RigCalibrationOptions &options, RigCalibration *out) {
  const int N = int(views.size());
  std::vector<CameraModel> models(static_cast<size_t>(N));
  for (int c = 0; c < N; ++c) {
    try {
      out->cameras[size_t(c)].intrinsics =
          calibrate_camera(views[size_t(c)], options.board, image_sizes[size_t(c)], options.camera);
    } catch (const std::exception &e) {
      throw std::runtime_error("camera " + std::to_string(c) + ": " + e.what());
    }
    models[size_t(c)] = out->cameras[size_t(c)].intrinsics.camera;
  }
  return models;
}

/* 2. camera c against the reference (cv::stereoCalibrate, intrinsics fixed) over the views where
 * both see the whole board; its RMS and view count into *report. */
Pose stereo_pose_to_reference(int c, const ViewsPerCamera &views, const std::vector<cv::Size> &image_sizes,
                              const std::vector<CameraModel> &models, const std::vector<cv::Point3f> &object,
                              const RigCalibrationOptions &options, RigCameraReport *report) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img0, imgc;
  for (size_t v = 0; v < views[0].size(); ++v)
    if (board_found(views, 0, v, object.size()) && board_found(views, c, v, object.size())) {
      obj.push_back(object);
      img0.push_back(views[0][v].corners);
      imgc.push_back(views[size_t(c)][v].corners);
    }
  if (int(obj.size()) < options.min_views)
    throw std::runtime_error("camera " + std::to_string(c) + " sees the whole board in only " +
                             std::to_string(obj.size()) + " views that the reference also sees; need at least " +
                             std::to_string(options.min_views));
  cv::Mat r, t, e, f;
  double rms = 0;
  try {
    if (options.camera.lens == LensModel::Fisheye) {
      cv::Matx33d k0 = cv::Matx33d(camera_matrix(models[0])), kc = cv::Matx33d(camera_matrix(models[size_t(c)]));
      cv::Vec4d d0, dc;
      for (int i = 0; i < 4; ++i) {
        d0[i] = models[0].dist[size_t(i)];
        dc[i] = models[size_t(c)].dist[size_t(i)];
      }
      rms = cv::fisheye::stereoCalibrate(obj, img0, imgc, k0, d0, kc, dc, image_sizes[0], r, t,
                                         cv::fisheye::CALIB_FIX_INTRINSIC,
                                         cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
    } else {
      cv::Mat k0 = camera_matrix(models[0]), kc = camera_matrix(models[size_t(c)]);
      cv::Mat d0 = distortion(models[0]), dc = distortion(models[size_t(c)]);
      rms = cv::stereoCalibrate(obj, img0, imgc, k0, d0, kc, dc, image_sizes[0], r, t, e, f, cv::CALIB_FIX_INTRINSIC,
                                cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
    }
  } catch (const cv::Exception &ex) {
    throw std::runtime_error("camera " + std::to_string(c) + ": OpenCV stereo calibration failed: " + ex.what());
  }
  Eigen::Matrix3d rot;
  Eigen::Vector3d trans;
  r.convertTo(r, CV_64F);
  t.convertTo(t, CV_64F);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) rot(a, b) = r.at<double>(a, b);
    trans(a) = t.at<double>(a);
  }
  report->stereo_rms_px = rms;
  report->stereo_views = int(obj.size());
  return Pose::from(rot, trans);
}

/* 3a. the starting point of the joint refinement: the board pose of every view that two cameras or
 * more see, from the first camera that saw it, through that camera's pose; the views' reports
 * (out->views) say why the others are left out. */
void initial_board_poses(const std::vector<CameraModel> &models, Joint *joint, RigCalibration *out) {
  const ViewsPerCamera &views = *joint->views;
  const int N = int(views.size());
  const size_t V = views[0].size();
  const std::vector<cv::Point3f> &object = joint->object;
  joint->board_pose.resize(V);
  out->views.resize(V);
  for (size_t v = 0; v < V; ++v) {
    RigViewReport &report = out->views[v];
    report.name = views[0][v].name;
    report.camera_rms_px.assign(size_t(N), std::numeric_limits<double>::quiet_NaN());
    for (int c = 0; c < N; ++c) report.cameras += board_found(views, c, v, object.size());
    if (report.cameras < 2) {
      report.note = report.cameras == 0 ? "board not found" : "board found by one camera only";
      continue;
    }
    /* initial board pose from the first camera that saw it, through that camera's pose */
    for (int c = 0; c < N; ++c) {
      if (!board_found(views, c, v, object.size())) continue;
      Eigen::Matrix3d rot;
      Eigen::Vector3d trans;
      if (!board_pose(models[size_t(c)], object, views[size_t(c)][v].corners, &rot, &trans)) continue;
      const Eigen::Matrix3d rc = joint->camera_pose[size_t(c)].rotation();
      joint->board_pose[v] = Pose::from(rc.transpose() * rot, rc.transpose() * (trans - joint->camera_pose[size_t(c)].t));
      joint->used.push_back(int(v));
      break;
    }
    if (joint->used.empty() || joint->used.back() != int(v)) report.note = "board pose could not be solved";
  }
}

/* 3b. the joint refinement, dropping the worst view and refining again while it is far off
 * (above both options.reject_above_px and reject_factor x the median view RMS); the final normal
 * matrix into *h, the residual count into *observations. */
void refine_rejecting_views(const RigCalibrationOptions &options, Joint *joint, RigCalibration *out,
                            Eigen::MatrixXd *h, size_t *observations) {
  const int N = joint->camera_count();
  const std::vector<cv::Point3f> &object = joint->object;
  std::vector<double> view_rms;
  for (;;) {
    out->iterations += joint->refine(options.max_iterations, h, observations);
    /* per view RMS over its cameras; drop the worst when it is far off */
    view_rms.assign(joint->used.size(), 0);
    std::vector<double> r(2 * object.size());
    for (size_t u = 0; u < joint->used.size(); ++u) {
      double sse = 0;
      size_t n = 0;
      for (int c = 0; c < N; ++c) {
        if (!joint->seen(c, joint->used[u])) continue;
        joint->residuals(c, joint->used[u], r.data());
        for (double e : r) sse += e * e;
        n += object.size();
      }
      view_rms[u] = std::sqrt(sse / double(std::max<size_t>(1, n)));
    }
    const double med = median(view_rms);
    const size_t worst = size_t(std::max_element(view_rms.begin(), view_rms.end()) - view_rms.begin());
    const double limit = std::max(options.reject_above_px, options.reject_factor * med);
    if (view_rms[worst] > limit && int(joint->used.size()) > options.min_views) {
      RigViewReport &report = out->views[size_t(joint->used[worst])];
      report.note = "rejected: reprojection RMS " + fixed(view_rms[worst], 3) + " px > " + fixed(limit, 3) +
                    " px (max of " + fixed(options.reject_above_px, 2) + " px and " + fixed(options.reject_factor, 1) +
                    " x median " + fixed(med, 3) + " px)";
      report.rms_px = view_rms[worst];
      joint->used.erase(joint->used.begin() + long(worst));
      continue;
    }
    break;
  }
}

/* 4. results: the rig, per camera and per view RMS, uncertainties (the covariance sigma^2 H^-1 of
 * the refined parameters, from the final normal matrix h). */
void report_results(const Joint &joint, const Eigen::MatrixXd &h, size_t observations,
                    const RigCalibrationOptions &options, RigCalibration *out) {
  const int N = joint.camera_count();
  const std::vector<cv::Point3f> &object = joint.object;
  std::vector<double> camera_sse(static_cast<size_t>(N), 0);
  std::vector<size_t> camera_n(static_cast<size_t>(N), 0);
  double sse_all = 0;
  std::vector<double> r(2 * object.size());
  for (int v : joint.used) {
    RigViewReport &report = out->views[size_t(v)];
    report.used = true;
    double sse = 0;
    size_t n = 0;
    for (int c = 0; c < N; ++c) {
      if (!joint.seen(c, v)) continue;
      joint.residuals(c, v, r.data());
      double s = 0;
      for (double e : r) s += e * e;
      report.camera_rms_px[size_t(c)] = std::sqrt(s / double(object.size()));
      camera_sse[size_t(c)] += s;
      camera_n[size_t(c)] += object.size();
      sse += s;
      n += object.size();
      ++out->cameras[size_t(c)].joint_views;
    }
    report.rms_px = std::sqrt(sse / double(std::max<size_t>(1, n)));
    sse_all += sse;
  }
  size_t corners = 0;
  for (size_t n : camera_n) corners += n;
  out->rms_px = std::sqrt(sse_all / double(std::max<size_t>(1, corners)));
  out->used_views = int(joint.used.size());
  const double dof = double(observations) - double(joint.parameters());
  const double sigma2 = dof > 0 ? sse_all / dof : 0;
  const Eigen::MatrixXd covariance = sigma2 * h.ldlt().solve(Eigen::MatrixXd::Identity(h.rows(), h.cols()));
  out->rig.calibration_rms_px = out->rms_px;
  out->rig.calibration_views = out->used_views;
  for (int c = 0; c < N; ++c) {
    RigCamera rc;
    rc.name = size_t(c) < options.names.size() ? options.names[size_t(c)]
                                               : (c == 0 ? std::string("reference") : "camera " + std::to_string(c));
    rc.camera = joint.cameras[size_t(c)];
    RigCameraReport &camera = out->cameras[size_t(c)];
    if (c > 0) {
      rc.rotation = joint.camera_pose[size_t(c)].rotation();
      rc.translation_mm = joint.camera_pose[size_t(c)].t;
      for (int a = 0; a < 3; ++a) {
        camera.rotation_sigma_deg(a) = std::sqrt(std::max(0.0, covariance(6 * (c - 1) + a, 6 * (c - 1) + a))) / kDeg;
        camera.translation_sigma_mm(a) = std::sqrt(std::max(0.0, covariance(6 * (c - 1) + 3 + a, 6 * (c - 1) + 3 + a)));
      }
    }
    if (options.refine_intrinsics) {
      const int o = joint.intrinsic_offset(c);
      camera.focal_sigma_px = std::sqrt(std::max(0.0, covariance(o, o)));
      camera.centre_sigma_px = std::sqrt(std::max({0.0, covariance(o + 2, o + 2), covariance(o + 3, o + 3)}));
    }
    camera.joint_rms_px = std::sqrt(camera_sse[size_t(c)] / double(std::max<size_t>(1, camera_n[size_t(c)])));
    rc.reprojection_rms_px = camera.joint_rms_px;
    out->rig.cameras.push_back(rc);
  }
  out->rig.validate();
}

}  // namespace

RigCalibration calibrate_rig(const std::vector<std::vector<CalibrationView>> &views,
                             const std::vector<cv::Size> &image_sizes, const RigCalibrationOptions &options) {
  const int N = int(views.size());
  if (N < 2) throw std::runtime_error("a rig calibration needs at least two cameras, got " + std::to_string(N));
  if (int(image_sizes.size()) != N) throw std::runtime_error("one image size per camera is needed");
  const size_t V = views[0].size();
  for (int c = 1; c < N; ++c)
    if (views[size_t(c)].size() != V)
      throw std::runtime_error("camera " + std::to_string(c) + " has " + std::to_string(views[size_t(c)].size()) +
                               " views, camera 0 has " + std::to_string(V) + ": every camera needs one image per instant");
  const std::vector<cv::Point3f> object = options.board.object_points();

  RigCalibration out;
  out.cameras.resize(size_t(N));
  /* 1. intrinsics, camera by camera */
  const std::vector<CameraModel> models = calibrate_intrinsics(views, image_sizes, options, &out);

  /* 2. every camera against the reference (cv::stereoCalibrate, intrinsics fixed) */
  std::vector<Pose> camera_pose(static_cast<size_t>(N));
  for (int c = 1; c < N; ++c)
    camera_pose[size_t(c)] =
        stereo_pose_to_reference(c, views, image_sizes, models, object, options, &out.cameras[size_t(c)]);

  /* 3. the joint refinement */
  Joint joint;
  joint.cameras = models;
  joint.refine_intrinsics = options.refine_intrinsics;
  joint.views = &views;
  joint.object = object;
  joint.camera_pose = camera_pose;
  initial_board_poses(models, &joint, &out);
  if (int(joint.used.size()) < options.min_views)
    throw std::runtime_error("only " + std::to_string(joint.used.size()) +
                             " views show the board to two cameras or more; need at least " +
                             std::to_string(options.min_views));
  Eigen::MatrixXd h;
  size_t observations = 0;
  refine_rejecting_views(options, &joint, &out, &h, &observations);

  /* 4. results: the rig, per camera and per view RMS, uncertainties */
  report_results(joint, h, observations, options, &out);
  return out;
}

std::string format_rig_report(const RigCalibration &cal, double nominal_baseline_mm) {
  std::ostringstream s;
  s << "rig calibration: " << cal.rig.size() << " cameras, " << cal.used_views << " views used, joint RMS "
    << fixed(cal.rms_px, 3) << " px (" << cal.iterations << " Levenberg-Marquardt iterations)\n";
  const std::vector<RigCheck> checks = check_rig(cal.rig, nominal_baseline_mm);
  for (int c = 0; c < cal.rig.size(); ++c) {
    const RigCamera &rc = cal.rig.cameras[size_t(c)];
    const RigCameraReport &r = cal.cameras[size_t(c)];
    s << "camera " << c << " (" << rc.name << "): f " << fixed(rc.camera.fx, 2) << " x " << fixed(rc.camera.fy, 2)
      << " px, c (" << fixed(rc.camera.cx, 2) << ", " << fixed(rc.camera.cy, 2) << "), "
      << (rc.camera.lens == LensModel::Fisheye ? "fisheye" : "pinhole") << "; intrinsics RMS "
      << fixed(r.intrinsics.rms_px, 3) << " px over " << r.intrinsics.used_views << " views";
    if (c > 0) s << "; stereo RMS " << fixed(r.stereo_rms_px, 3) << " px over " << r.stereo_views << " views";
    s << "; joint RMS " << fixed(r.joint_rms_px, 3) << " px over " << r.joint_views << " views";
    if (r.focal_sigma_px > 0)
      s << "; f +- " << fixed(r.focal_sigma_px, 3) << " px, c +- " << fixed(r.centre_sigma_px, 3) << " px";
    s << "\n";
    if (c == 0) continue;
    const RigCheck &k = checks[size_t(c - 1)];
    const Eigen::Vector3d &t = rc.translation_mm;
    const Eigen::Vector3d centre = rc.centre_mm();
    s << "    centre (" << fixed(centre.x(), 2) << ", " << fixed(centre.y(), 2) << ", " << fixed(centre.z(), 2)
      << ") mm, t = (" << fixed(t.x(), 3) << ", " << fixed(t.y(), 3) << ", " << fixed(t.z(), 3) << ") mm +- ("
      << fixed(r.translation_sigma_mm.x(), 3) << ", " << fixed(r.translation_sigma_mm.y(), 3) << ", "
      << fixed(r.translation_sigma_mm.z(), 3) << "), rotation "
      << fixed(k.angle_deg, 3) << " deg +- (" << fixed(r.rotation_sigma_deg.x(), 4) << ", "
      << fixed(r.rotation_sigma_deg.y(), 4) << ", " << fixed(r.rotation_sigma_deg.z(), 4) << ")\n";
    s << "    001 checks: rotation diagonal min " << fixed(k.min_diagonal, 5) << " (> 0.98), off-diagonal max "
      << fixed(k.max_off_diagonal, 4) << " (< 0.17): " << (k.rotation_ok ? "PASS" : "FAIL");
    if (nominal_baseline_mm > 0)
      s << "; baseline " << fixed(k.baseline_mm, 2) << " mm along " << "xyz"[k.main_axis] << ", off-axis "
        << fixed(k.off_axis_mm, 2) << " mm (nominal " << fixed(nominal_baseline_mm, 1) << " mm +- 10 %): "
        << (k.baseline_ok ? "PASS" : "FAIL");
    s << "\n";
  }
  s << "views:\n";
  for (const RigViewReport &v : cal.views) {
    s << "  " << v.name << ": " << v.cameras << " cameras";
    if (v.used) {
      s << ", RMS " << fixed(v.rms_px, 3) << " px (";
      for (size_t c = 0; c < v.camera_rms_px.size(); ++c)
        s << (c ? " " : "") << (std::isfinite(v.camera_rms_px[c]) ? fixed(v.camera_rms_px[c], 3) : std::string("-"));
      s << ")";
    }
    if (!v.note.empty()) s << ", " << v.note;
    s << "\n";
  }
  return s.str();
}

}  // namespace laser3d
