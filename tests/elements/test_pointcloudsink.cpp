/* pointcloudsink: the PLY it writes is parsed by an independent reader written here (not the
 * writer's code) and every value is checked; snapshots, CSV/XYZ, refusals. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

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

GstHarness *make_sink(const std::string &props) {
  GstHarness *h = gst_harness_new_parse(("pointcloudsink " + props).c_str());
  CloudInfo info;
  info.organized = true;
  info.points = 7;
  CapsPtr caps(info.to_caps());
  gst_harness_set_src_caps(h, caps.release());
  return h;
}

TEST(PointCloudSink, BinaryPlyEveryValue) {
  TempDir dir;
  const std::string path = dir.file("out.ply");
  GstHarness *h = make_sink("location=" + path + " timestamps=true indices=true");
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
  gst_harness_teardown(h);
}

TEST(PointCloudSink, AsciiPlyRoundTripsFloats) {
  TempDir dir;
  const std::string path = dir.file("a.ply");
  GstHarness *h = make_sink("location=" + path + " format=ply-ascii");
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
  gst_harness_teardown(h);
}

TEST(PointCloudSink, SnapshotsAreCompleteFiles) {
  TempDir dir;
  const std::string path = dir.file("snap.ply");
  GstHarness *h = make_sink("location=" + path + " snapshot-frames=2 snapshot-interval=0");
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
  gst_harness_teardown(h);
  /* stopping without EOS finishes the file: nothing new arrived, so it stays at 20 */
  EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), 20u);
}

TEST(PointCloudSink, StopWithoutEosWritesWhatArrived) {
  TempDir dir;
  const std::string path = dir.file("stop.ply");
  GstHarness *h = make_sink("location=" + path + " snapshot-frames=2 snapshot-interval=0");
  for (int f = 0; f < 3; ++f) gst_harness_push(h, make_cloud(7, f, f * GST_SECOND / 10));
  gst_harness_teardown(h);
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
  GstHarness *h = make_sink("location=" + path);
  gst_harness_teardown(h);
  EXPECT_EQ(laser3d::test::read_file(path), "previous");
}

TEST(PointCloudSink, SnapshotByStreamTime) {
  TempDir dir;
  const std::string path = dir.file("t.ply");
  GstHarness *h = make_sink("location=" + path + " snapshot-interval=0.25");
  for (int f = 0; f < 3; ++f) gst_harness_push(h, make_cloud(7, f, f * GST_SECOND / 10));
  EXPECT_FALSE(laser3d::test::file_exists(path)) << "0.2 s of stream time < 0.25 s";
  gst_harness_push(h, make_cloud(7, 3, 3 * GST_SECOND / 10));
  ASSERT_TRUE(wait_points_written(h, 20));
  EXPECT_EQ(parse_ply(laser3d::test::read_file(path)).vertices.size(), 20u);
  gst_harness_teardown(h);
}

TEST(PointCloudSink, SnapshotEverySecondByDefault) {
  TempDir dir;
  const std::string path = dir.file("d.ply");
  GstHarness *h = make_sink("location=" + path);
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
  gst_harness_teardown(h);
}

TEST(PointCloudSink, CsvOfProfiles) {
  TempDir dir;
  const std::string path = dir.file("p.csv");
  GstHarness *h = gst_harness_new_parse(("pointcloudsink format=csv location=" + path).c_str());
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
  gst_harness_teardown(h);
}

TEST(PointCloudSink, XyzText) {
  TempDir dir;
  const std::string path = dir.file("c.xyz");
  GstHarness *h = make_sink("format=xyz location=" + path);
  gst_harness_push(h, make_cloud(7, 0, 0));
  gst_harness_push_event(h, gst_event_new_eos());
  const std::string text = laser3d::test::read_file(path);
  EXPECT_EQ(text.substr(0, text.find('\n')), "0 0.25 -0");
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 5);
  gst_harness_teardown(h);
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

TEST(PointCloudSink, TruncatedBufferIsAnError) {
  TempDir dir;
  GstHarness *h = make_sink("location=" + dir.file("t.ply"));
  GstBuffer *b = gst_buffer_new_allocate(nullptr, 41, nullptr);
  EXPECT_EQ(gst_harness_push(h, b), GST_FLOW_ERROR);
  gst_harness_teardown(h);
}

}  // namespace
