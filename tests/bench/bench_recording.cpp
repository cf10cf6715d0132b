/* Cost of pointcloudsink's snapshots (RecordingFile, gst-libs/laser3d/core/ply.h) over a long
 * recording, beside the baseline they replace: rewriting the whole file atomically at every
 * snapshot (what pointcloudsink did before: header + every point so far, temp + fsync + rename).
 *
 *   bench-recording [--minutes M] [--dir DIR]     (default 3 minutes, $TMPDIR)
 *
 * The recording is the pipe profiler's: 30 fps of 720-point rings, binary PLY with timestamps
 * (24 bytes a point), a snapshot every second (30 frames, 518 kB). Printed per minute of
 * recording: the caller's (streaming thread's) time per snapshot, the writer thread's time from
 * commit to the header counting the new points (write + fdatasync + header), and the full rewrite
 * of the file so far. Disk timings are this machine's; the ratio is the point: the append stays
 * flat while the rewrite grows with the file. */
#include <laser3d/core/atomic_file.h>
#include <laser3d/core/ply.h>

#include <glib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace laser3d;
using Clock = std::chrono::steady_clock;

namespace {

double us_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char **argv) {
  int minutes = 3;
  std::string dir = g_get_tmp_dir();
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--minutes") minutes = std::max(1, std::atoi(argv[i + 1]));
    else if (a == "--dir") dir = argv[i + 1];
  }
  constexpr int kFps = 30, kPoints = 720;
  PlyOptions options;
  options.timestamps = true;
  const std::string path = dir + "/bench-recording-" + std::to_string(getpid()) + ".ply";
  const std::string baseline_path = path + ".rewrite.ply";

  RecordingFile file(path);
  std::string error;
  if (!file.open(&error)) {
    std::fprintf(stderr, "bench-recording: %s\n", error.c_str());
    return 1;
  }
  file.set_header([options](uint64_t v, uint64_t f) { return ply_header(options, v, f); });

  std::vector<StampedPoint> everything; /* the baseline rewrites all of it */
  std::vector<StampedPoint> ring(kPoints);
  std::string bytes;
  std::printf("recording: %d fps x %d points, binary PLY + timestamps, a snapshot a second, %s\n",
              kFps, kPoints, dir.c_str());
  std::printf("%-8s %-10s %-26s %-28s %-28s %s\n", "minute", "file MB", "caller us/snapshot (med)",
              "writer ms/snapshot (med/max)", "full rewrite ms (1 sample)", "rewrite / writer");
  std::vector<double> caller_us, writer_ms;
  double writer_max = 0;
  for (int second = 1; second <= minutes * 60; ++second) {
    for (int f = 0; f < kFps; ++f) {
      const uint32_t frame = uint32_t((second - 1) * kFps + f);
      for (int i = 0; i < kPoints; ++i) {
        const double a = 2 * M_PI * i / kPoints;
        ring[size_t(i)] = {float(59 * std::cos(a)), float(59 * std::sin(a)), float(frame * 1.33),
                           200.0f, frame / double(kFps), frame, uint32_t(i), 0};
      }
      bytes.clear();
      append_ply_records(ring.data(), ring.size(), options, &bytes);
      file.append(bytes, ring.size());
      file.end_frame();
      everything.insert(everything.end(), ring.begin(), ring.end());
    }
    /* the caller's part of a snapshot: formatting is the sink's per-buffer work, not counted */
    const Clock::time_point c0 = Clock::now();
    if (!file.commit(&error)) {
      std::fprintf(stderr, "bench-recording: %s\n", error.c_str());
      return 1;
    }
    caller_us.push_back(us_since(c0));
    while (file.published_records() != everything.size()) g_usleep(100);
    const double w = us_since(c0) / 1e3;
    writer_ms.push_back(w);
    writer_max = std::max(writer_max, w);
    if (second % 60 == 0) {
      /* the baseline once a minute: the whole file rewritten atomically */
      const Clock::time_point r0 = Clock::now();
      const bool ok = write_file_atomically(
          baseline_path,
          [&](FILE *f) {
            std::string all = ply_header(options, everything.size(), uint64_t(second) * kFps);
            append_ply_records(everything.data(), everything.size(), options, &all);
            return std::fwrite(all.data(), 1, all.size(), f) == all.size();
          },
          &error);
      const double rewrite_ms = us_since(r0) / 1e3;
      if (!ok) {
        std::fprintf(stderr, "bench-recording: %s\n", error.c_str());
        return 1;
      }
      const double size_mb = double(everything.size()) * 24 / 1e6;
      std::printf("%-8d %-10.1f %-26.1f %8.2f / %-17.2f %-28.1f %.0fx\n", second / 60, size_mb,
                  median(caller_us), median(writer_ms), writer_max, rewrite_ms,
                  rewrite_ms / median(writer_ms));
      caller_us.clear();
      writer_ms.clear();
      writer_max = 0;
    }
  }
  if (!file.finish(&error)) {
    std::fprintf(stderr, "bench-recording: %s\n", error.c_str());
    return 1;
  }
  ::unlink(path.c_str());
  ::unlink(baseline_path.c_str());
  return 0;
}
