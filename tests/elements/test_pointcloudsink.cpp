// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* pointcloudsink: the PLY it writes is parsed by an independent reader written here (not the
 * writer's code) and every value is checked; snapshots, CSV/XYZ, refusals. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include "test_util.h"

using namespace laser3d;
using laser3d::test::TempDir;

namespace {

struct PlyVertex {
  float x, y, z, strength;
  double timestamp = 0;
  uint32_t frame = 0, index = 0;
};

struct PlyFile {
  std::string format;
  size_t declared = 0;
  std::vector<std::string> properties; /* "type name" */
  std::vector<PlyVertex> vertices;
};

/* Minimal independent PLY reader for the subset the sink writes. */
PlyFile parse_ply(const std::string &data) {
  PlyFile ply;
  std::istringstream in(data);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      words >> ply.format;
    } else if (word == "element") {
      std::string name;
      words >> name >> ply.declared;
      EXPECT_EQ(name, "vertex");
    } else if (word == "property") {
      std::string type, name;
      words >> type >> name;
      ply.properties.push_back(type + " " + name);
    }
  }
  const size_t body = size_t(in.tellg());
  for (size_t i = 0; i < ply.declared; ++i) {
    PlyVertex v{};
    if (ply.format == "ascii") {
      for (const auto &p : ply.properties) {
        const std::string name = p.substr(p.find(' ') + 1);
        double value;
        in >> value;
        if (name == "x") v.x = float(value);
        if (name == "y") v.y = float(value);
        if (name == "z") v.z = float(value);
        if (name == "strength") v.strength = float(value);
        if (name == "timestamp") v.timestamp = value;
        if (name == "frame") v.frame = uint32_t(value);
        if (name == "index") v.index = uint32_t(value);
      }
    } else {
      static size_t offset;
      if (i == 0) offset = body;
      for (const auto &p : ply.properties) {
        const std::string type = p.substr(0, p.find(' ')), name = p.substr(p.find(' ') + 1);
        const size_t size = type == "double" ? 8 : 4;
        EXPECT_LE(offset + size, data.size());
        if (offset + size > data.size()) return ply;
        if (type == "float") {
          float f;
          std::memcpy(&f, data.data() + offset, 4);
          if (name == "x") v.x = f;
          if (name == "y") v.y = f;
          if (name == "z") v.z = f;
          if (name == "strength") v.strength = f;
        } else if (type == "double") {
          std::memcpy(&v.timestamp, data.data() + offset, 8);
        } else {
          uint32_t u;
          std::memcpy(&u, data.data() + offset, 4);
          if (name == "frame") v.frame = u;
          if (name == "index") v.index = u;
        }
        offset += size;
      }
      if (i + 1 == ply.declared) {
        EXPECT_EQ(offset, data.size()) << "no trailing bytes";
      }
    }
    ply.vertices.push_back(v);
  }
  return ply;
}

/* Cloud of n points; point i = (i, 2i, -i) + frame*1000, every third point NaN. */
GstBuffer *make_cloud(int n, int frame, GstClockTime pts) {
  GstBuffer *b = new_cloud_buffer(n);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < n; ++i) {
      if (i % 3 == 2) continue;
      v[size_t(i)] = CloudPoint{float(i) + frame * 1000.0f, 2.0f * i + 0.25f, -float(i),
                                float(10 + i), 0};
    }
  }
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 10;
  return b;
}

/* The sink makes its snapshots durable on a writer thread: wait (bounded) until the file on disk
 * counts `points`. */
bool wait_points_written(GstHarness *h, guint64 points) {
  GstElement *sink = laser3d::test::harness_element(h, "pointcloudsink");
  for (int i = 0; i < 10000; ++i) {
    guint64 written = 0;
    g_object_get(sink, "points-written", &written, nullptr);
    if (written == points) return true;
    g_usleep(1000);
  }
  return false;
}

test::HarnessPtr make_sink(const std::string &props, int points = 7) {
  test::HarnessPtr h = gst_harness_new_parse(("pointcloudsink " + props).c_str());
  CloudInfo info;
  info.organized = true;
  info.points = points;
  CapsPtr caps(info.to_caps());
  gst_harness_set_src_caps(h, caps.release());
  return h;
}

TEST(PointCloudSink, BinaryPlyEveryValue) {
  TempDir dir;
  const std::string path = dir.file("out.ply");
  test::HarnessPtr h = make_sink("location=" + path + " timestamps=true indices=true");
  for (int f = 0; f < 3; ++f)
    ASSERT_EQ(gst_harness_push(h, make_cloud(7, f, f * GST_SECOND / 10)), GST_FLOW_OK);
  EXPECT_FALSE(laser3d::test::file_exists(path)) << "nothing before EOS";
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  const PlyFile ply = parse_ply(laser3d::test::read_file(path));
  EXPECT_EQ(ply.format, "binary_little_endian");
  ASSERT_EQ(ply.declared, 15u) << "3 frames x 5 finite points";
  EXPECT_EQ(ply.properties,
            (std::vector<std::string>{"float x", "float y", "float z", "float strength",
                                      "double timestamp", "uint frame", "uint index"}));
  size_t k = 0;
  for (int f = 0; f < 3; ++f)
    for (int i = 0; i < 7; ++i) {
      if (i % 3 == 2) continue;
      const PlyVertex &v = ply.vertices[k++];
      EXPECT_EQ(v.x, float(i) + f * 1000.0f);
      EXPECT_EQ(v.y, 2.0f * i + 0.25f);
      EXPECT_EQ(v.z, -float(i));
      EXPECT_EQ(v.strength, float(10 + i));
      EXPECT_DOUBLE_EQ(v.timestamp, f * 0.1);
      EXPECT_EQ(v.frame, uint32_t(f));
      EXPECT_EQ(v.index, uint32_t(i));
    }
  guint64 written = 0;
  g_object_get(laser3d::test::harness_element(h, "pointcloudsink"), "points-written", &written, nullptr);
  EXPECT_EQ(written, 15u);
  h.reset();
}

TEST(PointCloudSink, AsciiPlyRoundTripsFloats) {
  TempDir dir;
  const std::string path = dir.file("a.ply");
  test::HarnessPtr h = make_sink("location=" + path + " format=ply-ascii");
  GstBuffer *b = new_cloud_buffer(7);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < 7; ++i)
      v[size_t(i)] = CloudPoint{1.0f / 3.0f + i, -123.456789f, 1e-7f * i, 0.1f, 0};
  }
  ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
  gst_harness_push_event(h, gst_event_new_eos());
  const PlyFile ply = parse_ply(laser3d::test::read_file(path));
  EXPECT_EQ(ply.format, "ascii");
  ASSERT_EQ(ply.vertices.size(), 7u);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(ply.vertices[size_t(i)].x, 1.0f / 3.0f + i) << "bit-exact float through ASCII";
    EXPECT_EQ(ply.vertices[size_t(i)].y, -123.456789f);
    EXPECT_EQ(ply.vertices[size_t(i)].z, 1e-7f * i);
  }
  h.reset();
}

TEST(PointCloudSink, SnapshotsAreCompleteFiles) {
  TempDir dir;
  const std::string path = dir.file("snap.ply");
  test::HarnessPtr h = make_sink("location=" + path + " snapshot-frames=2 snapshot-interval=0");
  gst_harness_push(h, make_cloud(7, 0, 0));
  EXPECT_FALSE(laser3d::test::file_exists(path)) << "nothing at location before a snapshot";
  gst_harness_push(h, make_cloud(7, 1, GST_SECOND / 10));
  ASSERT_TRUE(wait_points_written(h, 10)) << "snapshot after 2 frames";
  PlyFile ply = parse_ply(laser3d::test::read_file(path));
  EXPECT_EQ(ply.vertices.size(), 10u);
  EXPECT_FLOAT_EQ(ply.vertices[9].x, 1006.0f) << "frame 1's last point";
  gst_harness_push(h, make_cloud(7, 2, 2 * GST_SECOND / 10));
  EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), 10u)
      << "the file on disk is the last complete snapshot";
  gst_harness_push(h, make_cloud(7, 3, 3 * GST_SECOND / 10));
  ASSERT_TRUE(wait_points_written(h, 20));
  EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), 20u);
  guint files = 0;
  g_object_get(laser3d::test::harness_element(h, "pointcloudsink"), "files-written", &files, nullptr);
  EXPECT_EQ(files, 2u);
  h.reset();
  /* stopping without EOS finishes the file: nothing new arrived, so it stays at 20 */
  EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), 20u);
}

TEST(PointCloudSink, StopWithoutEosWritesWhatArrived) {
  TempDir dir;
  const std::string path = dir.file("stop.ply");
  test::HarnessPtr h = make_sink("location=" + path + " snapshot-frames=2 snapshot-interval=0");
  for (int f = 0; f < 3; ++f) gst_harness_push(h, make_cloud(7, f, f * GST_SECOND / 10));
  h.reset();
  const PlyFile ply = parse_ply(laser3d::test::read_file(path));
  EXPECT_EQ(ply.vertices.size(), 15u) << "the third frame, after the last snapshot, too";
  EXPECT_FLOAT_EQ(ply.vertices[14].x, 2006.0f);
}

TEST(PointCloudSink, NothingReceivedLeavesTheLocationUntouched) {
  TempDir dir;
  const std::string path = dir.file("old.ply");
  {
    FILE *f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("previous", f);
    std::fclose(f);
  }
  test::HarnessPtr h = make_sink("location=" + path);
  h.reset();
  EXPECT_EQ(laser3d::test::read_file(path), "previous");
}

TEST(PointCloudSink, SnapshotByStreamTime) {
  TempDir dir;
  const std::string path = dir.file("t.ply");
  test::HarnessPtr h = make_sink("location=" + path + " snapshot-interval=0.25");
  for (int f = 0; f < 3; ++f) gst_harness_push(h, make_cloud(7, f, f * GST_SECOND / 10));
  EXPECT_FALSE(laser3d::test::file_exists(path)) << "0.2 s of stream time < 0.25 s";
  gst_harness_push(h, make_cloud(7, 3, 3 * GST_SECOND / 10));
  ASSERT_TRUE(wait_points_written(h, 20));
  EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), 20u);
  h.reset();
}

TEST(PointCloudSink, SnapshotEverySecondByDefault) {
  TempDir dir;
  const std::string path = dir.file("d.ply");
  test::HarnessPtr h = make_sink("location=" + path);
  double interval = 0;
  g_object_get(laser3d::test::harness_element(h, "pointcloudsink"), "snapshot-interval", &interval,
               nullptr);
  EXPECT_EQ(interval, 1.0);
  for (int f = 0; f < 10; ++f) gst_harness_push(h, make_cloud(7, f, f * GST_SECOND / 10));
  EXPECT_FALSE(laser3d::test::file_exists(path)) << "0.9 s of stream time";
  gst_harness_push(h, make_cloud(7, 10, GST_SECOND));
  ASSERT_TRUE(wait_points_written(h, 55)) << "11 frames of 5 points after 1 s";
  const std::string data = laser3d::test::read_file(path);
  EXPECT_EQ(parse_ply(data).vertices.size(), 55u);
  EXPECT_NE(data.find("comment frames 11\n"), std::string::npos);
  h.reset();
}

/* Waits (bounded: 30 s) until the file on disk counts at least `points`; the count reached. */
guint64 wait_points_at_least(GstHarness *h, guint64 points) {
  GstElement *sink = laser3d::test::harness_element(h, "pointcloudsink");
  guint64 written = 0;
  for (int i = 0; i < 6000; ++i) {
    g_object_get(sink, "points-written", &written, nullptr);
    if (written >= points) break;
    g_usleep(5000);
  }
  return written;
}

/* Issue 18 item 6: with snapshots only at EOS (interval 0), or a sender whose timestamps never
 * advance, the recording used to stay in memory until EOS (the whole run). It must stay below
 * RecordingFile's 8 MiB commit size (16-byte records) plus one buffer. */
TEST(PointCloudSink, MemoryIsBoundedWhateverTheSnapshotRule) {
  constexpr int kPoints = 65536;                 /* 2/3 of them finite: 43691 records */
  constexpr uint64_t kRecords = 43691, kFrames = 40; /* 28 MB of binary PLY */
  constexpr uint64_t kBound = (uint64_t(8) << 20) / 16 + kRecords;
  for (const char *rule : {"snapshot-interval=0", "snapshot-interval=1"}) {
    SCOPED_TRACE(rule);
    TempDir dir;
    const std::string path = dir.file("long.ply");
    test::HarnessPtr h = make_sink("location=" + path + " " + rule, kPoints);
    for (uint64_t f = 0; f < kFrames; ++f) /* one PTS for every buffer under the 1 s rule */
      ASSERT_EQ(gst_harness_push(h, make_cloud(kPoints, int(f), 0)), GST_FLOW_OK);
    /* what is not on disk before EOS is what the sink holds in memory */
    const uint64_t appended = kRecords * kFrames;
    EXPECT_GE(wait_points_at_least(h, appended - kBound), appended - kBound)
        << "points kept in memory before EOS";
    ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
    EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), kRecords * kFrames);
    h.reset();
  }
}

TEST(PointCloudSink, CsvOfProfiles) {
  TempDir dir;
  const std::string path = dir.file("p.csv");
  test::HarnessPtr h = gst_harness_new_parse(("pointcloudsink format=csv location=" + path).c_str());
  ProfileInfo info;
  info.samples = 4;
  info.geometry = ProfileGeometry::Columns;
  info.image_width = 4;
  info.image_height = 100;
  gst_harness_set_src_caps(h, info.to_caps());
  GstBuffer *b = new_profile_buffer(4);
  {
    ProfileView v(b, GST_MAP_WRITE);
    v[0] = {12.25f, 200.0f, 3.5f, 0};
    v[2] = {13.5f, 150.0f, 3.0f, kFlagInterpolated};
  }
  GST_BUFFER_PTS(b) = GST_SECOND;
  gst_harness_push(h, b);
  gst_harness_push_event(h, gst_event_new_eos());
  EXPECT_EQ(laser3d::test::read_file(path),
            "frame,timestamp_s,index,position_px,strength,width_px,flags\n"
            "0,1.000000000,0,12.25,200,3.5,0\n"
            "0,1.000000000,2,13.5,150,3,1\n");
  h.reset();
}

TEST(PointCloudSink, XyzText) {
  TempDir dir;
  const std::string path = dir.file("c.xyz");
  test::HarnessPtr h = make_sink("format=xyz location=" + path);
  gst_harness_push(h, make_cloud(7, 0, 0));
  gst_harness_push_event(h, gst_event_new_eos());
  const std::string text = laser3d::test::read_file(path);
  EXPECT_EQ(text.substr(0, text.find('\n')), "0 0.25 -0");
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 5);
  h.reset();
}

TEST(PointCloudSink, ProfilesNeedCsv) {
  auto r = laser3d::test::run_pipeline(
      "appsrc caps=\"application/x-laser-profile,version=(int)1,samples=(int)4,"
      "geometry=(string)rows,width=(int)10,height=(int)4\" name=src ! pointcloudsink location=/tmp/x.ply",
      10, [](GstElement *p) {
        laser3d::test::appsrc_push(p, "src", new_profile_buffer(4));
        laser3d::test::appsrc_eos(p, "src");
      });
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("format=csv"), std::string::npos) << r.error_text;
}

TEST(PointCloudSink, NoLocationIsAClearError) {
  auto r = laser3d::test::run_pipeline("appsrc ! pointcloudsink", 10);
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("no location"), std::string::npos) << r.error_text;
}

TEST(PointCloudSink, UnwritableLocationIsAClearError) {
  auto r = laser3d::test::run_pipeline(
      "appsrc caps=\"application/x-point-cloud,version=(int)1,organized=(boolean)false\" name=src ! "
      "pointcloudsink location=/nonexistent-dir/x.ply",
      10, [](GstElement *p) {
        laser3d::test::appsrc_push(p, "src", new_cloud_buffer(2));
        laser3d::test::appsrc_eos(p, "src");
      });
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("/nonexistent-dir/x.ply"), std::string::npos) << r.error_text;
}

/* Issue 15 item 2 (with issue 18 item 2): the location is checked at READY->PAUSED, like
 * filesink; one error, naming the location the user gave; anything but a regular file (or a
 * new name in an existing folder) is refused and left as it is (core/atomic_file.h). */
TEST(PointCloudSink, LocationCheckedAtStartNamingItAndRefusingNonRegularFiles) {
  TempDir dir;
  ASSERT_EQ(::mkdir(dir.file("folder").c_str(), 0755), 0);
  ASSERT_EQ(::mkfifo(dir.file("fifo").c_str(), 0644), 0);
  ASSERT_EQ(::symlink("/dev/full", dir.file("full-link").c_str()), 0);
  std::vector<std::pair<std::string, std::string>> cases = {
      {dir.file("no-such-folder/scan.ply"), "cannot create it"},
      {dir.file("folder"), "is a directory, not a regular file"},
      {dir.file("fifo"), "is a FIFO, not a regular file"},
      {dir.file("full-link"), "is a character device (via symlink to /dev/full)"},
  };
  /* the kernel's full device as a node of its own, where we may make one (root) */
  if (::mknod(dir.file("full").c_str(), S_IFCHR | 0600, makedev(1, 7)) == 0)
    cases.push_back({dir.file("full"), "is a character device, not a regular file"});
  for (const auto &[location, reason] : cases) {
    struct stat before {};
    const bool existed = ::lstat(location.c_str(), &before) == 0;
    GstElement *sink = gst_element_factory_make("pointcloudsink", nullptr);
    g_object_set(sink, "location", location.c_str(), nullptr);
    GstBus *bus = gst_bus_new();
    gst_element_set_bus(sink, bus);
    EXPECT_EQ(gst_element_set_state(sink, GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE) << location;
    /* ours first and once; GstBaseSink adds its generic "Failed to start" fallback after it */
    int ours = 0, first = 1;
    while (GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
      GError *err = nullptr;
      gst_message_parse_error(msg, &err, nullptr);
      const std::string text = err->message;
      if (text.rfind("pointcloudsink: ", 0) == 0) {
        ++ours;
        EXPECT_TRUE(first) << "the first error is the one naming the location";
        EXPECT_EQ(text.rfind("pointcloudsink: " + location + ": ", 0), 0u)
            << "names the location as given: " << text;
        EXPECT_NE(text.find(reason), std::string::npos) << text;
      } else {
        EXPECT_TRUE(g_error_matches(err, GST_CORE_ERROR, GST_CORE_ERROR_STATE_CHANGE)) << text;
      }
      first = 0;
      g_error_free(err);
      gst_message_unref(msg);
    }
    EXPECT_EQ(ours, 1) << location << ": one error, not two";
    gst_element_set_state(sink, GST_STATE_NULL);
    gst_element_set_bus(sink, nullptr);
    gst_object_unref(bus);
    gst_object_unref(sink);
    struct stat after {};
    if (existed) {
      ASSERT_EQ(::lstat(location.c_str(), &after), 0);
      EXPECT_EQ(after.st_mode, before.st_mode) << location << " left as it was";
      EXPECT_EQ(after.st_rdev, before.st_rdev);
    }
  }
  struct stat full {};
  ASSERT_EQ(::stat("/dev/full", &full), 0);
  EXPECT_TRUE(S_ISCHR(full.st_mode));
  ::rmdir(dir.file("folder").c_str());
}

TEST(PointCloudSink, SymlinkLocationIsFollowed) {
  TempDir dir;
  std::FILE *old = std::fopen(dir.file("real.ply").c_str(), "w");
  ASSERT_TRUE(old);
  std::fputs("old", old);
  std::fclose(old);
  ASSERT_EQ(::symlink("real.ply", dir.file("scan.ply").c_str()), 0);
  {
    test::HarnessPtr h = make_sink("location=" + dir.file("scan.ply"));
    ASSERT_EQ(gst_harness_push(h, make_cloud(7, 0, 0)), GST_FLOW_OK);
    ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  }
  struct stat link {};
  ASSERT_EQ(::lstat(dir.file("scan.ply").c_str(), &link), 0);
  EXPECT_TRUE(S_ISLNK(link.st_mode)) << "the symlink stays a symlink";
  const PlyFile ply = parse_ply(test::read_file(dir.file("real.ply")));
  EXPECT_EQ(ply.declared, 5u); /* 7 points, every third NaN: 5 written */
}

TEST(PointCloudSink, TruncatedBufferIsAnError) {
  TempDir dir;
  test::HarnessPtr h = make_sink("location=" + dir.file("t.ply"));
  GstBuffer *b = gst_buffer_new_allocate(nullptr, 41, nullptr);
  EXPECT_EQ(gst_harness_push(h, b), GST_FLOW_ERROR);
  h.reset();
}

}  // namespace
