/* gst-laser3d: the one error type of every file the library reads or writes.
 *
 * Its message names the file and the key, e.g.
 *   camera.yaml: key 'camera_matrix': expected a 3x3 matrix, got 3x1
 * Plain C++: the readers (calibration/calib_file.h) throw it, the elements turn it into one
 * GST_ELEMENT_ERROR with LASER3D_POST_CALIBRATION_ERROR (gst/gst_util.h).
 */
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace laser3d {

class CalibrationError : public std::runtime_error {
 public:
  enum class Kind { FileNotFound, Syntax, MissingKey, BadValue, WriteFailed };
  CalibrationError(Kind kind, std::string file, std::string key, const std::string &what)
      : std::runtime_error(describe(file, key, what)),
        kind_(kind),
        file_(std::move(file)),
        key_(std::move(key)) {}
  Kind kind() const { return kind_; }
  const std::string &file() const { return file_; }
  const std::string &key() const { return key_; }

 private:
  static std::string describe(const std::string &file, const std::string &key,
                              const std::string &what) {
    std::string text = file.empty() ? std::string("(no file)") : file;
    if (!key.empty()) text += ": key '" + key + "'";
    return text + ": " + what;
  }
  Kind kind_;
  std::string file_, key_;
};

}  // namespace laser3d
