/* gst-laser3d: the camera model every element and tool shares.
 *
 * Pinhole with OpenCV's 4/5/8-coefficient radial-tangential distortion
 * (k1 k2 p1 p2 [k3 [k4 k5 k6]]) or OpenCV's 4-coefficient fisheye (equidistant) model, in double
 * precision. Pixel convention is OpenCV's: the centre of pixel (col, row) is at (col, row).
 *
 * Files are the OpenCV calibration-sample format (cv::FileStorage YAML/XML, as OpenCV's
 * camera_calibration tutorial writes them): calibration/model_files.h reads and writes them.
 */
#pragma once

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>

namespace laser3d {

enum class LensModel { Pinhole, Fisheye };

class CameraModel {
 public:
  int width = 640, height = 480;       /* calibrated image size, px */
  double fx = 500, fy = 500;           /* focal lengths, px */
  double cx = 319.5, cy = 239.5;       /* principal point, px */
  LensModel lens = LensModel::Pinhole;
  /* Pinhole: k1 k2 p1 p2 k3 k4 k5 k6 (OpenCV order). Fisheye: k1 k2 k3 k4, rest 0. */
  std::array<double, 8> dist{};
  int num_coefficients = 5;            /* as read from / written to the file */

  /* An ideal (distortion-free) camera. */
  static CameraModel ideal(int width, int height, double f, double cx, double cy);
  /* The same camera at another stream resolution (binning or scaling of the whole sensor
   * area): focal lengths scale with the size ratio, and the principal point keeps its place
   * on the sensor, which in pixel-centre coordinates is (c + 0.5) * s - 0.5 (002 calibrates at
   * 1280x960 and runs at 640x480). Distortion coefficients are resolution independent. */
  CameraModel scaled_to(int new_width, int new_height) const;

  bool has_distortion() const;

  /* Normalised ideal image coordinates (X/Z, Y/Z) -> normalised distorted coordinates. */
  Eigen::Vector2d distort(const Eigen::Vector2d &ideal) const;
  /* Inverse of distort() by Newton iteration to machine precision; nullopt where the model
   * does not invert (outside its monotonic range). */
  std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d &distorted) const;

  /* Camera-frame point (mm or any unit, Z > 0) -> pixel, with distortion. */
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d &point) const;
  /* Pixel -> normalised ideal coordinates (undistorted), nullopt if not invertible. */
  std::optional<Eigen::Vector2d> pixel_to_normalized(const Eigen::Vector2d &pixel) const;
  /* Normalised distorted coordinates <-> pixels (the camera matrix alone). */
  Eigen::Vector2d normalized_to_pixel(const Eigen::Vector2d &distorted) const;
  Eigen::Vector2d pixel_to_distorted(const Eigen::Vector2d &pixel) const;
  /* Viewing ray (x, y, 1) of a pixel in the camera frame. */
  std::optional<Eigen::Vector3d> ray(const Eigen::Vector2d &pixel) const;
};

}  // namespace laser3d
