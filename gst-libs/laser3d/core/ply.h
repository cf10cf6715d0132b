// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: writing point clouds as PLY, XYZ and CSV text, and recording them to a file that
 * is valid on disk at every moment.
 *
 * PLY (http://paulbourke.net/dataformats/ply/) as read by CloudCompare, MeshLab and Open3D:
 *   element vertex N: float x, y, z (mm); float strength; [double timestamp (s)];
 *   [uint frame; uint index] -- binary_little_endian 1.0 by default, or ascii 1.0.
 */
#pragma once

#include "atomic_file.h"
#include "records.h"

#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace laser3d {

struct StampedPoint {
  float x, y, z, strength;
  double timestamp_s; /* buffer PTS in seconds (NaN if the buffer had none) */
  uint32_t frame;     /* buffer counter since start */
  uint32_t index;     /* sample index inside its buffer */
  uint32_t flags;
};

struct PlyOptions {
  bool binary = true;
  bool timestamps = false;
  bool indices = false;
  std::vector<std::string> comments;
};

/* The PLY header of `vertices` points from `frames` buffers ("comment frames N"). Both counts
 * are padded (a "comment pad" line absorbs the digits they do not use), so the header's length
 * depends on the options only: a recording rewrites it in place as it grows. */
std::string ply_header(const PlyOptions &options, uint64_t vertices, uint64_t frames);
/* Appends the PLY records of n points to out: packed little-endian, or one ASCII line each
 * (%.9g: a float32 round-trips exactly; %.17g for the double timestamp). */
void append_ply_records(const StampedPoint *points, size_t n, const PlyOptions &options,
                        std::string *out);

/* Text lines. XYZ: "x y z" per point (CloudCompare/MeshLab .xyz). CSV has a header line. */
enum class TextFormat { Xyz, Csv };
std::string cloud_text_header(TextFormat format);
void append_cloud_text(TextFormat format, const StampedPoint &p, std::string *out);
std::string profile_csv_header();
void append_profile_csv(uint32_t frame, double timestamp_s, uint32_t index, const ProfileSample &s,
                        std::string *out);

/* A file recorded while its data arrives, valid on disk at every moment.
 *
 * Layout: a header of fixed length, rewritten in place with the counts, then the records in the
 * order they came. The file is built under a temporary name beside `path`; the first commit
 * renames it over `path` (until then a previous file there is untouched). commit() hands the
 * records appended since the last one to a writer thread, which writes them, makes them durable
 * (fdatasync) and only then rewrites the header with their count: whatever stops the process
 * (SIGKILL, a crash, a power cut), the header never counts a record that is not on disk, so the
 * file reads as complete up to the last commit. Bytes after the counted records can remain after
 * such a stop (readers stop at the count; finish() trims them). The caller's thread only copies
 * bytes: it never waits for the disk except in finish().
 *
 * append/end_frame/commit/finish from one thread (a sink's streaming thread); published_*() from
 * any thread. */
class RecordingFile {
 public:
  /* header(records, frames): the bytes before the records, the same length for every count. */
  using Header = std::function<std::string(uint64_t records, uint64_t frames)>;

  explicit RecordingFile(std::string path);
  ~RecordingFile(); /* an unfinished recording that was never committed leaves no file */
  RecordingFile(const RecordingFile &) = delete;
  RecordingFile &operator=(const RecordingFile &) = delete;

  /* Creates the temporary file: an unwritable location is found here, before any data. */
  bool open(std::string *error);
  bool has_header() const { return bool(header_); }
  void set_header(Header header); /* once, before the first append */
  void append(const std::string &bytes, uint64_t records);
  void end_frame() { ++frames_; }
  /* Memory stays bounded whatever the caller's snapshot rule (an interval of 0, a sender whose
   * timestamps never advance): the caller commits when this says so, and commit() waits for
   * the writer while more than kMaxQueuedBytes are still on their way to the disk. */
  static constexpr size_t kCommitBytes = size_t(8) << 20;
  static constexpr size_t kMaxQueuedBytes = size_t(64) << 20;
  bool commit_needed() const { return pending_.size() >= kCommitBytes; }
  /* Hands over what was appended (waiting while the writer is kMaxQueuedBytes behind: the
   * disk's pace, never unbounded memory); false (and *error) when the writer failed before. */
  bool commit(std::string *error);
  /* The complete file at `path`: waits for the writer, exact size, fsync, rename if needed. */
  bool finish(std::string *error);
  bool finished() const { return finished_; }

  uint64_t appended_records() const { return records_; }
  uint64_t frames() const { return frames_; }
  uint64_t published_records() const; /* counted by the header on disk */
  unsigned commits() const;           /* header rewrites done (published snapshots) */

 private:
  void writer_loop();
  bool write_all(const std::string &bytes, uint64_t offset);
  bool publish(const std::string &chunk, uint64_t records, uint64_t frames, std::string *error);

  const std::string path_;
  TemporaryFile temp_;
  int fd_ = -1; /* temp_.fd() */
  Header header_;
  size_t header_size_ = 0;
  bool finished_ = false;

  /* caller's thread */
  std::string pending_;
  uint64_t records_ = 0, frames_ = 0;

  /* shared with the writer, under mutex_ */
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::string queued_;
  uint64_t queued_records_ = 0, queued_frames_ = 0;
  bool has_work_ = false, busy_ = false, quit_ = false;
  std::string error_;
  uint64_t published_records_ = 0;
  unsigned commits_ = 0;
  uint64_t data_bytes_ = 0; /* written after the header (writer thread, then finish) */
  std::thread writer_;
};

}  // namespace laser3d
