/* Calibration-file errors name the file and the key; writes are atomic. */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>

#include <gtest/gtest.h>

#include <dirent.h>

#include "test_util.h"

using laser3d::CalibrationError;
using laser3d::CameraModel;
using Kind = laser3d::CalibrationError::Kind;

namespace {

const char *kGoodCamera =
    "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
    "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
    "   data: [ 375.5, 0., 319.5, 0., 375.5, 239.5, 0., 0., 1. ]\n"
    "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
    "   data: [ -0.3, 0.1, 0., 0., 0. ]\n";

void write(const std::string &path, const std::string &text) {
  FILE *f = fopen(path.c_str(), "w");
  ASSERT_TRUE(f);
  fputs(text.c_str(), f);
  fclose(f);
}

std::string replace(std::string text, const std::string &from, const std::string &to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/* Loads and returns the error; fails the test when loading succeeds. */
CalibrationError load_error(const std::string &path) {
  try {
    laser3d::load_camera_model(path);
  } catch (const CalibrationError &e) {
    return e;
  }
  ADD_FAILURE() << "loading " << path << " should fail";
  return CalibrationError(Kind::BadValue, "", "", "");
}

void expect_names(const CalibrationError &e, const std::string &file, const std::string &key) {
  const std::string what = e.what();
  EXPECT_EQ(e.file(), file);
  EXPECT_EQ(e.key(), key);
  EXPECT_NE(what.find(file), std::string::npos) << what;
  if (!key.empty()) {
    EXPECT_NE(what.find("'" + key + "'"), std::string::npos) << what;
  }
  EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
}

TEST(CalibFile, GoodFileLoads) {
  laser3d::test::TempDir dir;
  write(dir.file("cam.yaml"), kGoodCamera);
  const CameraModel m = laser3d::load_camera_model(dir.file("cam.yaml"));
  EXPECT_DOUBLE_EQ(m.fx, 375.5);
  EXPECT_DOUBLE_EQ(m.dist[0], -0.3);
}

TEST(CalibFile, MissingFile) {
  laser3d::test::TempDir dir;
  const auto e = load_error(dir.file("nope.yaml"));
  EXPECT_EQ(e.kind(), Kind::FileNotFound);
  expect_names(e, dir.file("nope.yaml"), "");
}

TEST(CalibFile, SyntaxError) {
  laser3d::test::TempDir dir;
  write(dir.file("bad.yaml"), "%YAML:1.0\n---\nimage_width: [ 640\n  image_height: }\n");
  const auto e = load_error(dir.file("bad.yaml"));
  EXPECT_EQ(e.kind(), Kind::Syntax);
  expect_names(e, dir.file("bad.yaml"), "");
}

TEST(CalibFile, MissingKey) {
  laser3d::test::TempDir dir;
  write(dir.file("cam.yaml"), replace(kGoodCamera, "image_height: 480\n", ""));
  const auto e = load_error(dir.file("cam.yaml"));
  EXPECT_EQ(e.kind(), Kind::MissingKey);
  expect_names(e, dir.file("cam.yaml"), "image_height");
}

TEST(CalibFile, WrongMatrixSize) {
  laser3d::test::TempDir dir;
  write(dir.file("cam.yaml"),
        replace(kGoodCamera, "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 375.5, 0., 319.5, 0., 375.5, 239.5, 0., 0., 1. ]",
                "   rows: 3\n   cols: 1\n   dt: d\n   data: [ 375.5, 0., 319.5 ]"));
  const auto e = load_error(dir.file("cam.yaml"));
  EXPECT_EQ(e.kind(), Kind::BadValue);
  expect_names(e, dir.file("cam.yaml"), "camera_matrix");
  EXPECT_NE(std::string(e.what()).find("3x3"), std::string::npos) << e.what();
}

TEST(CalibFile, WrongCoefficientCount) {
  laser3d::test::TempDir dir;
  write(dir.file("cam.yaml"), replace(kGoodCamera, "rows: 5\n   cols: 1\n   dt: d\n   data: [ -0.3, 0.1, 0., 0., 0. ]",
                                      "rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.3, 0.1, 0. ]"));
  const auto e = load_error(dir.file("cam.yaml"));
  expect_names(e, dir.file("cam.yaml"), "distortion_coefficients");
}

TEST(CalibFile, NonFiniteValue) {
  laser3d::test::TempDir dir;
  write(dir.file("cam.yaml"), replace(kGoodCamera, "data: [ -0.3,", "data: [ .nan,"));
  const auto e = load_error(dir.file("cam.yaml"));
  EXPECT_EQ(e.kind(), Kind::BadValue);
  expect_names(e, dir.file("cam.yaml"), "distortion_coefficients");
}

TEST(CalibFile, NonFiniteScalar) {
  laser3d::test::TempDir dir;
  write(dir.file("s.yaml"), "%YAML:1.0\n---\nbase_distance_tz_mm: .inf\n");
  laser3d::CalibReader r(dir.file("s.yaml"));
  try {
    r.real("base_distance_tz_mm");
    ADD_FAILURE() << "should throw";
  } catch (const CalibrationError &e) {
    expect_names(e, dir.file("s.yaml"), "base_distance_tz_mm");
  }
}

int count_entries(const std::string &dir) {
  int n = 0;
  DIR *d = opendir(dir.c_str());
  while (dirent *e = readdir(d)) n += e->d_name[0] != '.' || std::string(e->d_name).size() > 2;
  closedir(d);
  return n;
}

TEST(CalibFile, UncommittedWriterLeavesNothing) {
  laser3d::test::TempDir dir;
  write(dir.file("keep.yaml"), kGoodCamera);
  {
    laser3d::CalibWriter w(dir.file("keep.yaml"));
    w.fs() << "image_width" << 1;
    /* no commit: e.g. an exception while computing the calibration */
  }
  EXPECT_EQ(count_entries(dir.path()), 1) << "temporary file removed";
  EXPECT_EQ(laser3d::test::read_file(dir.file("keep.yaml")), kGoodCamera) << "old file intact";
}

TEST(CalibFile, AtomicGenericWriteKeepsOldFileOnFailure) {
  laser3d::test::TempDir dir;
  write(dir.file("out.txt"), "old");
  std::string error;
  EXPECT_FALSE(laser3d::write_file_atomically(
      dir.file("out.txt"), [](FILE *f) { return fputs("half", f) >= 0 && false; }, &error));
  EXPECT_EQ(laser3d::test::read_file(dir.file("out.txt")), "old");
  EXPECT_EQ(count_entries(dir.path()), 1);
  EXPECT_TRUE(laser3d::write_file_atomically(
      dir.file("out.txt"), [](FILE *f) { return fputs("new", f) >= 0; }, &error));
  EXPECT_EQ(laser3d::test::read_file(dir.file("out.txt")), "new");
  EXPECT_FALSE(laser3d::write_file_atomically(
      dir.file("no/such/dir/out.txt"), [](FILE *) { return true; }, &error));
  EXPECT_NE(error.find("no/such/dir"), std::string::npos) << error;
}

}  // namespace
