/* PLY headers and RecordingFile (gst-libs/laser3d/core/ply.h): the header keeps its length whatever
 * the counts (it is rewritten in place), a recording is complete on disk after every commit and
 * after a SIGKILL holds exactly what was committed, a location is untouched until the first
 * commit, and an unwritable location is refused at open(). The element test
 * (tests/elements/test_pointcloudsink.cpp) parses the files with an independent reader. */
#include <laser3d/core/ply.h>

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "test_util.h"

using namespace laser3d;
using laser3d::test::TempDir;

namespace {

PlyOptions options_with(bool binary, bool timestamps, bool indices) {
  PlyOptions o;
  o.binary = binary;
  o.timestamps = timestamps;
  o.indices = indices;
  return o;
}

/* "element vertex N" and the header's length, read back from a file's bytes. */
struct Counted {
  uint64_t vertices = 0, frames = 0;
  size_t header_bytes = 0;
};
Counted read_counts(const std::string &data) {
  Counted c;
  const size_t end = data.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  c.header_bytes = end + std::strlen("end_header\n");
  const size_t v = data.find("element vertex ");
  const size_t f = data.find("comment frames ");
  c.vertices = std::stoull(data.substr(v + 15));
  c.frames = std::stoull(data.substr(f + 15));
  return c;
}

StampedPoint point(uint32_t frame, uint32_t index) {
  return {float(frame) + 0.5f, float(index), -1.0f, 7.0f, frame * 0.1, frame, index, 0};
}

/* One frame of n points appended as binary records (16 bytes each). */
void append_frame(RecordingFile &file, uint32_t frame, size_t n) {
  std::string bytes;
  std::vector<StampedPoint> points;
  for (size_t i = 0; i < n; ++i) points.push_back(point(frame, uint32_t(i)));
  append_ply_records(points.data(), points.size(), options_with(true, false, false), &bytes);
  ASSERT_EQ(bytes.size(), n * 16);
  file.append(bytes, n);
  file.end_frame();
}

size_t files_in(const std::string &directory) {
  size_t n = 0;
  if (GDir *d = g_dir_open(directory.c_str(), 0, nullptr)) {
    while (g_dir_read_name(d)) ++n;
    g_dir_close(d);
  }
  return n;
}

bool wait_published(const RecordingFile &file, uint64_t records) {
  for (int i = 0; i < 10000 && file.published_records() != records; ++i) g_usleep(1000);
  return file.published_records() == records;
}

}  // namespace

TEST(PlyHeader, LengthDoesNotDependOnTheCounts) {
  const uint64_t big = std::numeric_limits<uint64_t>::max();
  for (bool binary : {true, false})
    for (bool ts : {true, false})
      for (bool idx : {true, false}) {
        const PlyOptions o = options_with(binary, ts, idx);
        const size_t n = ply_header(o, 0, 0).size();
        EXPECT_EQ(ply_header(o, 12345, 7).size(), n);
        EXPECT_EQ(ply_header(o, big, big).size(), n);
        EXPECT_EQ(ply_header(o, big, 0).size(), n);
      }
  const std::string h = ply_header(options_with(true, true, true), 21600, 30);
  EXPECT_NE(h.find("\nelement vertex 21600\n"), std::string::npos);
  EXPECT_NE(h.find("\ncomment frames 30\n"), std::string::npos);
  EXPECT_NE(h.find("property double timestamp\nproperty uint frame\nproperty uint index\n"
                   "comment pad"),
            std::string::npos)
      << "the pad comes after the last property (rply reads element properties up to the next "
         "keyword)";
  EXPECT_EQ(h.substr(h.size() - 11), "end_header\n");
}

TEST(RecordingFile, CompleteAfterEveryCommitAndExactAtFinish) {
  TempDir dir;
  const std::string path = dir.file("rec.ply");
  RecordingFile file(path);
  std::string error;
  ASSERT_TRUE(file.open(&error)) << error;
  const PlyOptions o = options_with(true, false, false);
  file.set_header([o](uint64_t v, uint64_t f) { return ply_header(o, v, f); });
  append_frame(file, 0, 100);
  EXPECT_FALSE(laser3d::test::file_exists(path)) << "not visible before the first commit";
  ASSERT_TRUE(file.commit(&error)) << error;
  ASSERT_TRUE(wait_published(file, 100));
  std::string data = laser3d::test::read_file(path);
  Counted c = read_counts(data);
  EXPECT_EQ(c.vertices, 100u);
  EXPECT_EQ(c.frames, 1u);
  EXPECT_EQ(data.size(), c.header_bytes + 100 * 16);
  float x;
  std::memcpy(&x, data.data() + c.header_bytes + 99 * 16, 4);
  EXPECT_EQ(x, 0.5f);

  append_frame(file, 1, 50);
  append_frame(file, 2, 50);
  EXPECT_EQ(read_counts(laser3d::test::read_file(path)).vertices, 100u)
      << "appended without a commit: still the last snapshot";
  ASSERT_TRUE(file.commit(&error));
  ASSERT_TRUE(wait_published(file, 200));
  append_frame(file, 3, 10); /* after the last commit: finish() writes it */
  ASSERT_TRUE(file.finish(&error)) << error;
  data = laser3d::test::read_file(path);
  c = read_counts(data);
  EXPECT_EQ(c.vertices, 210u);
  EXPECT_EQ(c.frames, 4u);
  EXPECT_EQ(data.size(), c.header_bytes + 210 * 16) << "no byte after the last record";
  std::memcpy(&x, data.data() + c.header_bytes + 209 * 16, 4);
  EXPECT_EQ(x, 3.5f);
  EXPECT_EQ(file.commits(), 3u);
}

TEST(RecordingFile, PreviousFileUntouchedUntilTheFirstCommit) {
  TempDir dir;
  const std::string path = dir.file("keep.ply");
  {
    FILE *f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("previous", f);
    std::fclose(f);
  }
  {
    RecordingFile file(path);
    std::string error;
    ASSERT_TRUE(file.open(&error));
    const PlyOptions o = options_with(false, false, false);
    file.set_header([o](uint64_t v, uint64_t f) { return ply_header(o, v, f); });
    append_frame(file, 0, 3);
    /* destroyed without a commit (a stop before any snapshot that the caller abandons) */
  }
  EXPECT_EQ(laser3d::test::read_file(path), "previous");
  EXPECT_EQ(files_in(dir.path()), 1u) << "no temporary file left";
}

TEST(RecordingFile, KilledRecordingHoldsWhatWasCommitted) {
  TempDir dir;
  const std::string path = dir.file("killed.ply");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    /* a recording process: 5 frames committed, 3 more appended, then SIGKILL */
    RecordingFile file(path);
    std::string error;
    if (!file.open(&error)) _exit(2);
    const PlyOptions o = options_with(true, false, false);
    file.set_header([o](uint64_t v, uint64_t f) { return ply_header(o, v, f); });
    for (uint32_t f = 0; f < 5; ++f) append_frame(file, f, 720);
    if (!file.commit(&error) || !wait_published(file, 5 * 720)) _exit(3);
    for (uint32_t f = 5; f < 8; ++f) append_frame(file, f, 720);
    raise(SIGKILL);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child status " << status;
  const std::string data = laser3d::test::read_file(path);
  const Counted c = read_counts(data);
  EXPECT_EQ(c.vertices, 5u * 720);
  EXPECT_EQ(c.frames, 5u);
  EXPECT_EQ(data.size(), c.header_bytes + 5 * 720 * 16);
  float x;
  std::memcpy(&x, data.data() + c.header_bytes + (5 * 720 - 1) * 16, 4);
  EXPECT_EQ(x, 4.5f) << "the last committed frame is whole";
}

TEST(RecordingFile, UnwritableLocationIsRefusedAtOpen) {
  RecordingFile file("/nonexistent-dir/x.ply");
  std::string error;
  EXPECT_FALSE(file.open(&error));
  EXPECT_NE(error.find("/nonexistent-dir/x.ply"), std::string::npos) << error;
  EXPECT_NE(error.find("No such file or directory"), std::string::npos) << error;
}
