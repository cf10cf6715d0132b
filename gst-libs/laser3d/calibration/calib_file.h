// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: reading and writing calibration files (OpenCV FileStorage YAML/XML).
 *
 * Every failure is one CalibrationError whose message names the file and the key, e.g.
 *   camera.yaml: key 'camera_matrix': expected a 3x3 matrix, got 3x1
 * (core/calib_error.h). Elements turn it into GST_ELEMENT_ERROR with
 * LASER3D_POST_CALIBRATION_ERROR (gst/gst_util.h).
 */
#pragma once

#include <laser3d/core/atomic_file.h>
#include <laser3d/core/calib_error.h>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace laser3d {

/* Read access with precise errors. Keys are top-level FileStorage nodes. */
class CalibReader {
 public:
  explicit CalibReader(const std::string &path); /* throws FileNotFound / Syntax */
  const std::string &path() const { return path_; }
  bool has(const std::string &key) const;
  /* The file's top-level keys, in file order (for formats that refuse unknown keys). */
  std::vector<std::string> keys() const;
  /* Refuses a top-level key not in `known`, naming the nearest known one (core/known_keys.h). */
  void only(const std::vector<std::string> &known) const;
  double real(const std::string &key) const;                 /* finite number */
  double real_or(const std::string &key, double fallback) const;
  int integer(const std::string &key) const;
  int integer_or(const std::string &key, int fallback) const;
  std::string text(const std::string &key) const;
  std::string text_or(const std::string &key, const std::string &fallback) const;
  /* A matrix of exactly rows x cols (cols == 0: any), all finite, as doubles. */
  cv::Mat matrix(const std::string &key, int rows, int cols) const;
  /* A vector (1xN or Nx1) whose length is one of `lengths`. */
  std::vector<double> vector(const std::string &key, const std::vector<int> &lengths) const;
  [[noreturn]] void fail(const std::string &key, const std::string &what) const;

 private:
  cv::FileNode node(const std::string &key) const; /* throws MissingKey */
  std::string path_;
  cv::FileStorage fs_;
};

/* An OpenCV FileStorage exception as one line for a user: "line 4: Missing ':'" for a parse
 * error (OpenCV 4.6 passes its parser's message as the function name), else its condition. */
std::string describe_opencv_error(const cv::Exception &e);

/* cv::imread without OpenCV's "[ WARN:0@0.016] ... findDecoder" on stderr: the file is opened
 * first. Empty on failure, *error = "<path>: cannot open: <reason>" or "<path>: not an image
 * OpenCV can decode (PNG, PGM, TIFF, ...)". */
cv::Mat read_image_file(const std::string &path, int imread_flags, std::string *error);

/* Writes a FileStorage atomically: the content is built in memory and commit() writes it with
 * write_file_atomically (core/atomic_file.h: its rule on symlinks, non-regular targets, random
 * O_EXCL|O_NOFOLLOW temporary names and kept permissions), so OpenCV never opens a file by name
 * and `path` is never half-written. The target is checked on construction. */
class CalibWriter {
 public:
  explicit CalibWriter(const std::string &path); /* throws WriteFailed */
  ~CalibWriter();
  CalibWriter(const CalibWriter &) = delete;
  CalibWriter &operator=(const CalibWriter &) = delete;
  cv::FileStorage &fs() { return fs_; }
  void comment(const std::string &text);
  void commit(); /* throws WriteFailed */

 private:
  std::string path_;
  cv::FileStorage fs_;
  bool committed_ = false;
};

}  // namespace laser3d
