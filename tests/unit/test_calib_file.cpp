// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Calibration-file errors name the file and the key; writes are atomic. */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/core/atomic_file.h>
#include <laser3d/calibration/rig_file.h>
#include <laser3d/core/known_keys.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/simulation/rig_scene.h>
#include <laser3d/simulation/scene.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <dirent.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <sstream>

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

TEST(CalibFile, SyntaxErrorNamesTheLineNotOpenCvsParser) {
  laser3d::test::TempDir dir;
  write(dir.file("bad.yaml"), "%YAML:1.0\n---\nimage_width: 640\nimage_height 480\n");
  const std::string what = load_error(dir.file("bad.yaml")).what();
  /* OpenCV 4.6 reports "parseKey" as its message and the text as the function name */
  EXPECT_NE(what.find("line 4: Missing ':'"), std::string::npos) << what;
  EXPECT_EQ(what.find("parse"), std::string::npos) << what;
}

TEST(CalibFile, MatrixOfTheWrongKindNamesNoOpenCvInternals) {
  laser3d::test::TempDir dir;
  write(dir.file("cam.yaml"), replace(kGoodCamera, "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                                                   "   data: [ 375.5, 0., 319.5, 0., 375.5, 239.5, 0., 0., 1. ]",
                                      "camera_matrix: 375.5"));
  const auto e = load_error(dir.file("cam.yaml"));
  expect_names(e, dir.file("cam.yaml"), "camera_matrix");
  const std::string what = e.what();
  EXPECT_NE(what.find("expected an opencv-matrix (rows, cols, dt, data), got a number"), std::string::npos) << what;
  EXPECT_EQ(what.find("isMap"), std::string::npos) << what;
}

TEST(CalibFile, UnreadableImageIsOneLineWithoutOpenCvsWarning) {
  laser3d::test::TempDir dir;
  write(dir.file("text.png"), "not a picture\n");
  std::string error;
  testing::internal::CaptureStderr();
  const cv::Mat missing = laser3d::read_image_file(dir.file("nope.png"), cv::IMREAD_UNCHANGED, &error);
  const std::string missing_error = error;
  const cv::Mat text = laser3d::read_image_file(dir.file("text.png"), cv::IMREAD_UNCHANGED, &error);
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_TRUE(missing.empty());
  EXPECT_EQ(missing_error, dir.file("nope.png") + ": cannot open: No such file or directory");
  EXPECT_TRUE(text.empty());
  EXPECT_EQ(error, dir.file("text.png") + ": not an image OpenCV can decode (PNG, PGM, TIFF, ...)");
  EXPECT_EQ(printed, "") << "OpenCV printed: " << printed;
}

TEST(KnownKeys, NearestByEditDistance) {
  EXPECT_EQ(laser3d::edit_distance("", ""), 0u);
  EXPECT_EQ(laser3d::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(laser3d::edit_distance("axis_tilt_phi", "axis_tilt_phi_deg"), 4u);
  EXPECT_EQ(laser3d::nearest_known_key("axis_tilt_phi", {"axis_tilt_omega_deg", "axis_tilt_phi_deg"}),
            "axis_tilt_phi_deg");
  EXPECT_EQ(laser3d::nearest_known_key("x", {}), "");
  EXPECT_EQ(laser3d::unknown_key_message("widht", {"height", "width"}),
            "unknown key (nearest known key: 'width')");
}

/* Every file kind refuses a misspelt key, naming the file, the key and the nearest known key:
 * a valid file of the kind (written by the project's own writer) plus one misspelt line. */
struct FileKind {
  const char *name;
  std::function<void(const std::string &)> save;
  std::function<void(const std::string &)> load;
  const char *typo, *nearest;
};

std::string read_text(const std::string &path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

const std::vector<FileKind> &file_kinds() {
  using namespace laser3d;
  static const std::vector<FileKind> kinds = {
      {"camera", [](const std::string &p) { save_model_file(pirate_camera(), p); },
       [](const std::string &p) { load_camera_model(p); }, "distortion_coefficient", "distortion_coefficients"},
      {"cone sensor", [](const std::string &p) { save_model_file(ConeSensor::pirate_prototype(), p); },
       [](const std::string &p) { load_cone_sensor(p); }, "axis_tilt_phi", "axis_tilt_phi_deg"},
      {"line polynomial", [](const std::string &p) { save_model_file(LinePolynomialModel{}, p); },
       [](const std::string &p) { load_line_polynomial(p); }, "line_orgin_x_mm", "line_origin_x_mm"},
      {"line polynomial (via the line model)", [](const std::string &p) { save_model_file(LinePolynomialModel{}, p); },
       [](const std::string &p) { load_line_model(p, ""); }, "reference_slop", "reference_slope"},
      {"laser plane", [](const std::string &p) { save_model_file(LaserPlaneModel{}, p); },
       [](const std::string &p) { load_laser_plane(p); }, "laser_plane_distance", "laser_plane_distance_mm"},
      {"height map grid",
       [](const std::string &p) {
         HeightMapGrid g;
         g.width = 4;
         g.height = 3;
         save_height_map_grid(g, p, "map.png");
       },
       [](const std::string &p) { load_height_map_grid(p); }, "pixel_size", "pixel_size_mm"},
      {"rig", [](const std::string &p) { save_model_file(synthetic_plus_rig(), p); },
       [](const std::string &p) { load_rig(p); }, "camera_1_translation", "camera_1_translation_mm"},
      {"scene", [](const std::string &p) { write(p, "%YAML:1.0\n---\nscene: pipe\n"); },
       [](const std::string &p) {
         SceneParams s;
         s.load_scene_file(p);
       },
       "pipe-radiuss", "pipe-radius"},
  };
  return kinds;
}

TEST(CalibFile, EveryFileKindRefusesAnUnknownKeyNamingTheNearest) {
  laser3d::test::TempDir dir;
  for (const FileKind &kind : file_kinds()) {
    SCOPED_TRACE(kind.name);
    const std::string path = dir.file("file.yaml");
    kind.save(path);
    write(path, read_text(path) + kind.typo + ": 3.0\n");
    try {
      kind.load(path);
      ADD_FAILURE() << kind.name << ": a file with '" << kind.typo << "' loaded";
    } catch (const CalibrationError &e) {
      expect_names(e, path, kind.typo);
      const std::string nearest = std::string("unknown key (nearest known key: '") + kind.nearest + "')";
      EXPECT_NE(std::string(e.what()).find(nearest), std::string::npos) << e.what();
    }
  }
}

TEST(CalibFile, CameraFileAcceptsOpenCvSampleKeysAndPlaneFileAnEmbeddedCamera) {
  laser3d::test::TempDir dir;
  /* what OpenCV's calibration sample writes beside the intrinsics is known, not an error */
  write(dir.file("cam.yaml"), std::string(kGoodCamera) + "calibration_time: \"Thu Dec 17\"\nnr_of_frames: 20\n"
                              "avg_reprojection_error: 0.21\nboard_width: 9\nboard_height: 6\n");
  EXPECT_DOUBLE_EQ(laser3d::load_camera_model(dir.file("cam.yaml")).fx, 375.5);
  /* a plane file may embed the camera: its keys beside the plane's */
  laser3d::LaserPlaneModel plane;
  plane.normal = Eigen::Vector3d(0, 0.6, 0.8);
  plane.distance_mm = 250;
  laser3d::save_model_file(plane, dir.file("plane.yaml"));
  const std::string camera_keys = std::string(kGoodCamera).substr(std::string("%YAML:1.0\n---\n").size());
  write(dir.file("plane.yaml"), read_text(dir.file("plane.yaml")) + camera_keys);
  const laser3d::LaserPlaneModel loaded = laser3d::load_laser_plane(dir.file("plane.yaml"));
  ASSERT_TRUE(loaded.camera.has_value());
  EXPECT_DOUBLE_EQ(loaded.camera->fx, 375.5);
  EXPECT_DOUBLE_EQ(loaded.distance_mm, 250);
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

/* issue 18: int(n.real()) was undefined above INT_MAX */
TEST(CalibFile, IntegerOutOfIntRangeIsAnError) {
  laser3d::test::TempDir dir;
  write(dir.file("s.yaml"), "%YAML:1.0\n---\nbig: 3.0e9\nsmall: -3.0e9\nlargest: 2147483647.\n");
  laser3d::CalibReader r(dir.file("s.yaml"));
  EXPECT_EQ(r.integer("largest"), 2147483647);
  for (const char *key : {"big", "small"}) {
    try {
      r.integer(key);
      ADD_FAILURE() << key << " should throw";
    } catch (const CalibrationError &e) {
      expect_names(e, dir.file("s.yaml"), key);
      EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
    }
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

/* ---- issue 18 item 2 / issue 15 item 2: the one rule of every atomic writer (atomic_file.h) */

mode_t mode_of(const std::string &path) {
  struct stat st;
  EXPECT_EQ(::lstat(path.c_str(), &st), 0) << path;
  return st.st_mode;
}

bool put(const std::string &path, const std::string &text, std::string *error) {
  return laser3d::write_file_atomically(
      path, [&](FILE *f) { return std::fputs(text.c_str(), f) >= 0; }, error);
}

TEST(AtomicFile, PlantedSymlinkAndFifoAtTheTemporaryNameAreNeverOpened) {
  laser3d::test::TempDir dir;
  write(dir.file("victim"), "secret");
  write(dir.file("out.txt"), "old");
  /* the attacker guessed the first two names: a symlink to the victim, then a FIFO (opening a
   * FIFO for writing would block; writing through the symlink would clobber the victim) */
  ASSERT_EQ(::symlink(dir.file("victim").c_str(), dir.file(".out.txt.guess1").c_str()), 0);
  ASSERT_EQ(::mkfifo(dir.file(".out.txt.guess2").c_str(), 0666), 0);
  int draws = 0;
  laser3d::TemporaryFile temp(dir.file("out.txt"), [&] { return "guess" + std::to_string(++draws); });
  std::string error;
  ASSERT_TRUE(temp.open(&error)) << error;
  EXPECT_EQ(draws, 3);
  EXPECT_EQ(temp.temp(), dir.file(".out.txt.guess3"));
  ASSERT_EQ(::write(temp.fd(), "new", 3), 3);
  ASSERT_TRUE(temp.commit(&error)) << error;
  EXPECT_EQ(laser3d::test::read_file(dir.file("out.txt")), "new");
  EXPECT_EQ(laser3d::test::read_file(dir.file("victim")), "secret");
  EXPECT_TRUE(S_ISLNK(mode_of(dir.file(".out.txt.guess1"))));
  EXPECT_TRUE(S_ISFIFO(mode_of(dir.file(".out.txt.guess2"))));
  /* every name taken: a clear error after a bounded number of draws, nothing written */
  laser3d::TemporaryFile blocked(dir.file("out.txt"), [] { return std::string("guess1"); });
  EXPECT_FALSE(blocked.open(&error));
  EXPECT_NE(error.find("out.txt: cannot create a file in"), std::string::npos) << error;
  EXPECT_NE(error.find("File exists"), std::string::npos) << error;
  EXPECT_EQ(laser3d::test::read_file(dir.file("victim")), "secret");
  /* the default names are random: 12 characters, a new one every time */
  laser3d::TemporaryFile a(dir.file("out.txt")), b(dir.file("out.txt"));
  ASSERT_TRUE(a.open(&error) && b.open(&error)) << error;
  EXPECT_EQ(a.temp().size(), dir.file(".out.txt.").size() + 12);
  EXPECT_NE(a.temp(), b.temp());
}

TEST(AtomicFile, SymlinksAtTheTargetAreFollowed) {
  laser3d::test::TempDir dir;
  write(dir.file("real.txt"), "old");
  ASSERT_EQ(::symlink("real.txt", dir.file("link.txt").c_str()), 0); /* relative */
  ASSERT_EQ(::symlink(dir.file("link.txt").c_str(), dir.file("link2.txt").c_str()), 0);
  std::string error;
  ASSERT_TRUE(put(dir.file("link2.txt"), "new", &error)) << error;
  EXPECT_TRUE(S_ISLNK(mode_of(dir.file("link.txt"))));
  EXPECT_TRUE(S_ISLNK(mode_of(dir.file("link2.txt"))));
  EXPECT_EQ(laser3d::test::read_file(dir.file("real.txt")), "new");
  /* a dangling symlink: the file it names is created */
  ASSERT_EQ(::symlink("later.txt", dir.file("dangling.txt").c_str()), 0);
  ASSERT_TRUE(put(dir.file("dangling.txt"), "made", &error)) << error;
  EXPECT_TRUE(S_ISLNK(mode_of(dir.file("dangling.txt"))));
  EXPECT_EQ(laser3d::test::read_file(dir.file("later.txt")), "made");
  /* a loop is an error, not a hang */
  ASSERT_EQ(::symlink("loop.txt", dir.file("loop.txt").c_str()), 0);
  EXPECT_FALSE(put(dir.file("loop.txt"), "x", &error));
  EXPECT_NE(error.find("symbolic links"), std::string::npos) << error;
}

TEST(AtomicFile, NonRegularTargetsAreRefusedAndLeftAsTheyAre) {
  laser3d::test::TempDir dir;
  std::vector<std::pair<std::string, std::string>> targets; /* path, expected words */
  ASSERT_EQ(::mkfifo(dir.file("fifo").c_str(), 0644), 0);
  targets.push_back({dir.file("fifo"), "is a FIFO, not a regular file"});
  ASSERT_EQ(::mkdir(dir.file("folder").c_str(), 0755), 0);
  targets.push_back({dir.file("folder"), "is a directory, not a regular file"});
  const int sock = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", dir.file("sock").c_str());
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr *>(&addr), sizeof addr), 0);
  targets.push_back({dir.file("sock"), "is a socket"});
  /* the kernel's full device, as in issue 15 (needs root to make the node; a symlink to
   * /dev/full otherwise, which must be refused just the same) */
  if (::mknod(dir.file("full").c_str(), S_IFCHR | 0600, makedev(1, 7)) == 0)
    targets.push_back({dir.file("full"), "is a character device, not a regular file"});
  ASSERT_EQ(::symlink("/dev/full", dir.file("to-full").c_str()), 0);
  targets.push_back({dir.file("to-full"), "is a character device (via symlink to /dev/full)"});
  for (const auto &[path, words] : targets) {
    const mode_t before = mode_of(path);
    std::string error;
    EXPECT_FALSE(put(path, "data", &error)) << path;
    EXPECT_EQ(error.rfind(path + ": ", 0), 0u) << error; /* names the path the user gave */
    EXPECT_NE(error.find(words), std::string::npos) << error;
    EXPECT_EQ(mode_of(path), before) << path << " left as it was";
    EXPECT_THROW(laser3d::CalibWriter w(path), laser3d::CalibrationError) << path;
  }
  EXPECT_TRUE(S_ISCHR(mode_of("/dev/full")));
  ::close(sock);
  ::rmdir(dir.file("folder").c_str());
  EXPECT_EQ(count_entries(dir.path()), int(targets.size()) - 1) << "no temporary file left";
}

TEST(AtomicFile, ReplacedFilesKeepTheirPermissionsNewOnesFollowTheUmask) {
  laser3d::test::TempDir dir;
  write(dir.file("private.yaml"), "old");
  ASSERT_EQ(::chmod(dir.file("private.yaml").c_str(), 0600), 0);
  std::string error;
  ASSERT_TRUE(put(dir.file("private.yaml"), "new", &error)) << error;
  EXPECT_EQ(mode_of(dir.file("private.yaml")) & 07777, 0600u);
  {
    laser3d::CalibWriter w(dir.file("private.yaml"));
    w.fs() << "image_width" << 640;
    w.commit();
  }
  EXPECT_EQ(mode_of(dir.file("private.yaml")) & 07777, 0600u);
  const mode_t mask = ::umask(027);
  ASSERT_TRUE(put(dir.file("fresh.txt"), "x", &error)) << error;
  ::umask(mask);
  EXPECT_EQ(mode_of(dir.file("fresh.txt")) & 07777, 0640u);
}

TEST(AtomicFile, ErrorsNameTheLocationTheUserGave) {
  laser3d::test::TempDir dir;
  std::string error;
  EXPECT_FALSE(put(dir.file("missing/out.ply"), "x", &error));
  EXPECT_EQ(error, dir.file("missing/out.ply") + ": cannot create it: " + dir.file("missing") +
                       ": No such file or directory");
  write(dir.file("plain"), "x");
  EXPECT_FALSE(put(dir.file("plain/out.ply"), "x", &error));
  EXPECT_NE(error.find("Not a directory"), std::string::npos) << error;
  try {
    laser3d::CalibWriter w(dir.file("missing/camera.yaml"));
    ADD_FAILURE() << "no error";
  } catch (const laser3d::CalibrationError &e) {
    EXPECT_NE(std::string(e.what()).find(dir.file("missing/camera.yaml")), std::string::npos)
        << e.what();
    EXPECT_EQ(std::string(e.what()).find(dir.file("missing/camera.yaml") + ": " +
                                         dir.file("missing/camera.yaml")),
              std::string::npos)
        << "named once: " << e.what();
  }
}

}  // namespace
