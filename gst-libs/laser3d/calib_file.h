/* gst-laser3d: reading and writing calibration files (OpenCV FileStorage YAML/XML).
 *
 * Every failure is one CalibrationError whose message names the file and the key, e.g.
 *   camera.yaml: key 'camera_matrix': expected a 3x3 matrix, got 3x1
 * Elements turn it into GST_ELEMENT_ERROR with LASER3D_POST_CALIBRATION_ERROR (gst_util.h).
 */
#pragma once

#include <opencv2/core/persistence.hpp>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace laser3d {

class CalibrationError : public std::runtime_error {
 public:
  enum class Kind { FileNotFound, Syntax, MissingKey, BadValue, WriteFailed };
  CalibrationError(Kind kind, std::string file, std::string key, const std::string &what);
  Kind kind() const { return kind_; }
  const std::string &file() const { return file_; }
  const std::string &key() const { return key_; }

 private:
  Kind kind_;
  std::string file_, key_;
};

/* Read access with precise errors. Keys are top-level FileStorage nodes. */
class CalibReader {
 public:
  explicit CalibReader(const std::string &path); /* throws FileNotFound / Syntax */
  const std::string &path() const { return path_; }
  bool has(const std::string &key) const;
  /* The file's top-level keys, in file order (for formats that refuse unknown keys). */
  std::vector<std::string> keys() const;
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

/* Writes a FileStorage atomically: content goes to a temporary file in the same directory,
 * which replaces `path` by rename() only when commit() succeeds. Destroying an uncommitted
 * writer removes the temporary file, so `path` is never half-written. */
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
  std::string path_, temp_;
  cv::FileStorage fs_;
  bool committed_ = false;
};

/* Generic atomic file writer (PLY, CSV, reports): write(FILE*) fills a temporary file in the
 * same directory; it is flushed, fsync()ed and renamed over `path`. Returns false and sets
 * *error on failure, leaving any previous `path` untouched. */
bool write_file_atomically(const std::string &path, const std::function<bool(FILE *)> &write,
                           std::string *error);

}  // namespace laser3d
