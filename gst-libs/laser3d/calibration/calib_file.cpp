// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "calib_file.h"

#include <laser3d/core/known_keys.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace laser3d {

namespace {

bool ends_with(const std::string &s, const char *suffix) {
  const size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

const char *type_name(int type) {
  switch (type) {
    case cv::FileNode::INT: return "an integer";
    case cv::FileNode::REAL: return "a number";
    case cv::FileNode::STRING: return "a string";
    case cv::FileNode::SEQ: return "a sequence";
    case cv::FileNode::MAP: return "a map";
    case cv::FileNode::NONE: return "nothing";
    default: return "an unsupported value";
  }
}

}  // namespace

std::string describe_opencv_error(const cv::Exception &e) {
  /* The parser's text is "<file>(<line>): <what>", in err or (4.6) in func: keep line and what. */
  for (const std::string *text : {&e.err, &e.func}) {
    const size_t open = text->rfind('(', text->find("): "));
    const size_t close = text->find("): ");
    if (close != std::string::npos && open != std::string::npos && open < close)
      return "line " + text->substr(open + 1, close - open - 1) + ": " + text->substr(close + 3);
  }
  return e.err;
}

cv::Mat read_image_file(const std::string &path, int imread_flags, std::string *error) {
  struct stat st;
  FILE *probe = nullptr;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    *error = path + ": not a regular file";
    return cv::Mat();
  }
  if (!(probe = std::fopen(path.c_str(), "rb"))) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return cv::Mat();
  }
  std::fclose(probe);
  cv::Mat image;
  try {
    image = cv::imread(path, imread_flags);
  } catch (const cv::Exception &e) {
    *error = path + ": " + describe_opencv_error(e);
    return cv::Mat();
  }
  if (image.empty()) *error = path + ": not an image OpenCV can decode (PNG, PGM, TIFF, ...)";
  return image;
}

CalibReader::CalibReader(const std::string &path) : path_(path) {
  if (path.empty())
    throw CalibrationError(CalibrationError::Kind::FileNotFound, path, "", "no file name given");
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    throw CalibrationError(CalibrationError::Kind::FileNotFound, path, "",
                           std::string("cannot open: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw CalibrationError(CalibrationError::Kind::FileNotFound, path, "", "not a regular file");
  try {
    if (!fs_.open(path, cv::FileStorage::READ))
      throw CalibrationError(CalibrationError::Kind::Syntax, path, "",
                             "not an OpenCV FileStorage YAML/XML file");
  } catch (const cv::Exception &e) {
    throw CalibrationError(CalibrationError::Kind::Syntax, path, "",
                           "malformed file: " + describe_opencv_error(e));
  }
  if (fs_.root().empty() || !fs_.root().isMap())
    throw CalibrationError(CalibrationError::Kind::Syntax, path, "",
                           "empty file or no top-level map of keys");
}

void CalibReader::fail(const std::string &key, const std::string &what) const {
  throw CalibrationError(CalibrationError::Kind::BadValue, path_, key, what);
}

cv::FileNode CalibReader::node(const std::string &key) const {
  cv::FileNode n = fs_[key];
  if (n.empty() || n.isNone())
    throw CalibrationError(CalibrationError::Kind::MissingKey, path_, key, "missing");
  return n;
}

bool CalibReader::has(const std::string &key) const {
  cv::FileNode n = fs_[key];
  return !n.empty() && !n.isNone();
}

std::vector<std::string> CalibReader::keys() const { return fs_.root().keys(); }

void CalibReader::only(const std::vector<std::string> &known) const {
  for (const std::string &k : keys())
    if (std::find(known.begin(), known.end(), k) == known.end())
      fail(k, unknown_key_message(k, known));
}

double CalibReader::real(const std::string &key) const {
  cv::FileNode n = node(key);
  if (!n.isReal() && !n.isInt())
    fail(key, std::string("expected a number, got ") + type_name(n.type()));
  const double v = n.real();
  if (!std::isfinite(v)) fail(key, "value is not finite");
  return v;
}

double CalibReader::real_or(const std::string &key, double fallback) const {
  return has(key) ? real(key) : fallback;
}

int CalibReader::integer(const std::string &key) const {
  cv::FileNode n = node(key);
  if (n.isInt()) return int(n);
  if (n.isReal() && std::isfinite(n.real()) && std::floor(n.real()) == n.real()) {
    /* range-checked before the conversion, which is undefined outside int */
    if (n.real() < double(INT_MIN) || n.real() > double(INT_MAX))
      fail(key, "integer " + std::to_string(n.real()) + " out of range [" +
                    std::to_string(INT_MIN) + ", " + std::to_string(INT_MAX) + "]");
    return int(n.real());
  }
  fail(key, std::string("expected an integer, got ") + type_name(n.type()));
}

int CalibReader::integer_or(const std::string &key, int fallback) const {
  return has(key) ? integer(key) : fallback;
}

std::string CalibReader::text(const std::string &key) const {
  cv::FileNode n = node(key);
  if (!n.isString()) fail(key, std::string("expected a string, got ") + type_name(n.type()));
  return n.string();
}

std::string CalibReader::text_or(const std::string &key, const std::string &fallback) const {
  return has(key) ? text(key) : fallback;
}

cv::Mat CalibReader::matrix(const std::string &key, int rows, int cols) const {
  cv::FileNode n = node(key);
  cv::Mat m;
  try {
    n >> m;
  } catch (const cv::Exception &e) {
    fail(key, "expected an opencv-matrix (rows, cols, dt, data), got " + std::string(type_name(n.type())));
  }
  if (m.empty()) fail(key, "expected an opencv-matrix (rows, cols, dt, data)");
  if (m.channels() != 1) fail(key, "expected a single-channel matrix");
  if (m.rows != rows || (cols > 0 && m.cols != cols)) {
    std::ostringstream what;
    what << "expected a " << rows << "x" << (cols > 0 ? std::to_string(cols) : "N")
         << " matrix, got " << m.rows << "x" << m.cols;
    fail(key, what.str());
  }
  cv::Mat d;
  m.convertTo(d, CV_64F);
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c)
      if (!std::isfinite(d.at<double>(r, c))) {
        std::ostringstream what;
        what << "element (" << r << ", " << c << ") is not finite";
        fail(key, what.str());
      }
  return d;
}

std::vector<double> CalibReader::vector(const std::string &key,
                                        const std::vector<int> &lengths) const {
  cv::FileNode n = node(key);
  cv::Mat m;
  if (n.isSeq()) {
    std::vector<double> values;
    for (const auto &item : n) {
      if (!item.isReal() && !item.isInt()) fail(key, "sequence holds a non-number");
      values.push_back(item.real());
    }
    m = cv::Mat(values, true).reshape(1, 1);
  } else {
    try {
      n >> m;
    } catch (const cv::Exception &e) {
      fail(key, "expected a 1xN or Nx1 opencv-matrix or a sequence of numbers, got " +
                    std::string(type_name(n.type())));
    }
  }
  if (m.empty() || m.channels() != 1 || (m.rows != 1 && m.cols != 1))
    fail(key, "expected a 1xN or Nx1 matrix or a sequence of numbers");
  const int length = int(m.total());
  bool allowed = lengths.empty();
  for (int l : lengths) allowed = allowed || l == length;
  if (!allowed) {
    std::ostringstream what;
    what << "expected ";
    for (size_t i = 0; i < lengths.size(); ++i)
      what << (i ? (i + 1 == lengths.size() ? " or " : ", ") : "") << lengths[i];
    what << " values, got " << length;
    fail(key, what.str());
  }
  cv::Mat d;
  m.convertTo(d, CV_64F);
  std::vector<double> out(d.begin<double>(), d.end<double>());
  for (size_t i = 0; i < out.size(); ++i)
    if (!std::isfinite(out[i])) fail(key, "value " + std::to_string(i) + " is not finite");
  return out;
}

/* The atomic writer's errors start with the path, as CalibrationError's message does already. */
static std::string without_path(const std::string &error, const std::string &path) {
  const std::string prefix = path + ": ";
  return error.compare(0, prefix.size(), prefix) == 0 ? error.substr(prefix.size()) : error;
}

CalibWriter::CalibWriter(const std::string &path) : path_(path) {
  std::string target, error;
  if (!resolve_write_target(path, &target, &error))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", without_path(error, path));
  const int format = ends_with(path, ".xml") ? cv::FileStorage::FORMAT_XML
                                             : cv::FileStorage::FORMAT_YAML;
  try {
    if (!fs_.open(path, cv::FileStorage::WRITE | cv::FileStorage::MEMORY | format))
      throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "",
                             "cannot start the file in memory");
  } catch (const cv::Exception &e) {
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", e.err);
  }
}

CalibWriter::~CalibWriter() {
  if (!committed_ && fs_.isOpened()) fs_.release();
}

void CalibWriter::comment(const std::string &text) { fs_.writeComment(text, false); }

void CalibWriter::commit() {
  std::string text;
  try {
    text = fs_.releaseAndGetString();
  } catch (const cv::Exception &e) {
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path_, "", e.err);
  }
  std::string error;
  if (!write_file_atomically(
          path_, [&](FILE *f) { return std::fwrite(text.data(), 1, text.size(), f) == text.size(); },
          &error))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path_, "", without_path(error, path_));
  committed_ = true;
}

}  // namespace laser3d
