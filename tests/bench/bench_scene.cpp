/* Render cost of the synthetic scenes (laser3d::Scene, laserscenesrc) at 640x480.
 *
 *   bench-scene [frames]              the table (run inside `meson devenv -C <build>` so the
 *                                     uninstalled laserscenesrc is found)
 *   bench-scene --callgrind SCENE N   renders N frames of SCENE only (pipe, conveyor,
 *                                     plane-rings, plane-board, or opencv-pipe: the baseline
 *                                     below), for
 *     valgrind --tool=callgrind --toggle-collect='laser3d::Scene::render*' bench-scene --callgrind pipe 5
 *
 * Baselines in the same run: a straightforward OpenCV renderer of the same stripe curve
 * (cv::polylines anti-aliased at 1/16 px + cv::GaussianBlur + cv::randn: what one would write
 * first; its stripe centre is only as good as the line rasteriser), and GStreamer's
 * videotestsrc pattern=snow (random pixels) through the same pipeline as laserscenesrc. */
#include <laser3d/simulation/scene.h>

#include <gst/gst.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

using namespace laser3d;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kWidth = 640, kHeight = 480;

struct Case {
  const char *name;
  SceneParams params;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  out.push_back({"pipe", SceneParams::defaults(SceneKind::Pipe)});
  SceneParams conveyor = SceneParams::defaults(SceneKind::Conveyor);
  out.push_back({"conveyor", conveyor});
  out.push_back({"plane-rings", SceneParams::defaults(SceneKind::Plane)});
  SceneParams board = SceneParams::defaults(SceneKind::Plane);
  board.plane.laser = PlaneLaser::None;
  board.plane.board.cols = 9;
  board.plane.board.rows = 6;
  board.image.ambient = 160;
  board.plane.poses = {PlanePose{450, 25, -10, 15, 10}};
  out.push_back({"plane-board", board});
  return out;
}

/* Best of `repeats` runs of fn(frames), in ms per frame (the machine is shared: the minimum is
 * the least disturbed run). */
double best_ms_per_frame(int frames, int repeats, const std::function<void(int)> &fn) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    fn(frames);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    best = std::min(best, ms / frames);
  }
  return best;
}

/* Steady-state wall time per frame of a gst-launch description run to EOS (num-buffers
 * inside, the sink named "sink"): from the buffer after `warmup` to the last one, so filling
 * a frame cache or negotiating is not counted. */
double pipeline_ms_per_frame(const std::string &description, int warmup) {
  GError *error = nullptr;
  GstElement *pipeline = gst_parse_launch(description.c_str(), &error);
  if (!pipeline || error) {
    std::fprintf(stderr, "cannot build '%s': %s\n", description.c_str(), error ? error->message : "?");
    if (error) g_error_free(error);
    return -1;
  }
  struct Arrivals {
    int count = 0, warmup = 0;
    Clock::time_point first, last;
  } arrivals;
  arrivals.warmup = warmup;
  GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
  GstPad *pad = gst_element_get_static_pad(sink, "sink");
  gst_pad_add_probe(
      pad, GST_PAD_PROBE_TYPE_BUFFER,
      [](GstPad *, GstPadProbeInfo *, gpointer data) {
        auto *a = static_cast<Arrivals *>(data);
        if (a->count == a->warmup) a->first = Clock::now();
        a->last = Clock::now();
        ++a->count;
        return GST_PAD_PROBE_OK;
      },
      &arrivals, nullptr);
  gst_object_unref(pad);
  gst_object_unref(sink);
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstBus *bus = gst_element_get_bus(pipeline);
  GstMessage *msg = gst_bus_timed_pop_filtered(bus, GST_CLOCK_TIME_NONE,
                                               GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  const bool ok = msg && GST_MESSAGE_TYPE(msg) == GST_MESSAGE_EOS;
  if (msg) gst_message_unref(msg);
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  if (!ok || arrivals.count <= warmup + 1) {
    std::fprintf(stderr, "'%s' failed (is laserscenesrc on GST_PLUGIN_PATH?)\n", description.c_str());
    return -1;
  }
  return std::chrono::duration<double, std::milli>(arrivals.last - arrivals.first).count() /
         (arrivals.count - 1 - warmup);
}

double best_pipeline(const std::string &description, int warmup, int repeats) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) best = std::min(best, pipeline_ms_per_frame(description, warmup));
  return best;
}

/* The straightforward renderer of the same curve: anti-aliased polyline, Gaussian blur to the
 * stripe width, noise. */
__attribute__((noinline)) void opencv_render(const FrameTruth &truth, const ImageModel &im, uint64_t frame, cv::Mat &out) {
  cv::Mat canvas(kHeight, kWidth, CV_32F, cv::Scalar(0));
  for (const StripeCurve &c : truth.curves) {
    std::vector<cv::Point> pts;
    for (const StripePoint &p : c.points)
      pts.emplace_back(int(std::lround(p.pixel.x() * 16)), int(std::lround(p.pixel.y() * 16)));
    cv::polylines(canvas, pts, c.closed, cv::Scalar(1), 1, cv::LINE_AA, 4);
  }
  cv::GaussianBlur(canvas, canvas, cv::Size(0, 0), im.stripe_sigma_px);
  canvas *= im.peak_level * 0.8 * im.stripe_sigma_px * 2.5066; /* keep the stripe's level */
  cv::Mat noise(kHeight, kWidth, CV_32F);
  cv::theRNG().state = frame + 1;
  cv::randn(noise, im.ambient, im.noise_sigma);
  canvas += noise;
  canvas.convertTo(out, CV_8U);
}

int callgrind_mode(const std::string &which, int frames) {
  if (which == "opencv-pipe") {
    /* the baseline renderer (its truth computation is outside the toggled function) */
    const SceneParams pipe = SceneParams::defaults(SceneKind::Pipe);
    const Scene scene(pipe, kWidth, kHeight);
    cv::Mat out;
    for (int i = 0; i < frames; ++i) opencv_render(scene.truth(uint64_t(i), i / 30.0), pipe.image, uint64_t(i), out);
    return 0;
  }
  for (const Case &c : cases()) {
    if (which != c.name) continue;
    const Scene scene(c.params, kWidth, kHeight);
    std::vector<float> luma(size_t(kWidth) * kHeight);
    for (int i = 0; i < frames; ++i) scene.render(uint64_t(i), i / 30.0, luma.data(), kWidth);
    return 0;
  }
  std::fprintf(stderr, "unknown scene '%s'\n", which.c_str());
  return 2;
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  if (argc >= 2 && std::strcmp(argv[1], "--callgrind") == 0)
    return callgrind_mode(argc >= 3 ? argv[2] : "pipe", argc >= 4 ? std::atoi(argv[3]) : 5);
  const int frames = argc >= 2 ? std::max(5, std::atoi(argv[1])) : 40;
  const int repeats = 3;

  std::printf("laser3d::Scene at %dx%d, best of %d runs of %d frames, ms per frame\n", kWidth,
              kHeight, repeats, frames);
  std::printf("%-12s %10s %10s %10s %12s\n", "scene", "construct", "truth", "render", "render+GRAY8");
  std::vector<uint8_t> gray(size_t(kWidth) * kHeight);
  for (const Case &c : cases()) {
    const auto t0 = Clock::now();
    const Scene scene(c.params, kWidth, kHeight);
    const double construct = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    std::vector<float> luma(size_t(kWidth) * kHeight);
    scene.render(0, 0, luma.data(), kWidth); /* first render builds the per-pixel ray grid */
    const double truth = best_ms_per_frame(frames, repeats, [&](int n) {
      for (int i = 0; i < n; ++i) (void)scene.truth(uint64_t(i), i / 30.0);
    });
    const double render = best_ms_per_frame(frames, repeats, [&](int n) {
      for (int i = 0; i < n; ++i) scene.render(uint64_t(i), i / 30.0, luma.data(), kWidth);
    });
    const double both = best_ms_per_frame(frames, repeats, [&](int n) {
      for (int i = 0; i < n; ++i) {
        scene.render(uint64_t(i), i / 30.0, luma.data(), kWidth);
        quantize_luma(luma.data(), kWidth, kWidth, kHeight, SceneFormat::Gray8, gray.data(), kWidth);
      }
    });
    std::printf("%-12s %10.2f %10.3f %10.2f %12.2f\n", c.name, construct, truth, render, both);
  }

  /* baseline 1: the straightforward OpenCV renderer of the same pipe curve */
  const SceneParams pipe = SceneParams::defaults(SceneKind::Pipe);
  const Scene scene(pipe, kWidth, kHeight);
  std::vector<float> luma(size_t(kWidth) * kHeight);
  const double ours = best_ms_per_frame(frames, repeats, [&](int n) {
    for (int i = 0; i < n; ++i) {
      scene.render(uint64_t(i), i / 30.0, luma.data(), kWidth);
      quantize_luma(luma.data(), kWidth, kWidth, kHeight, SceneFormat::Gray8, gray.data(), kWidth);
    }
  });
  cv::Mat out;
  const double opencv = best_ms_per_frame(frames, repeats, [&](int n) {
    for (int i = 0; i < n; ++i) opencv_render(scene.truth(uint64_t(i), i / 30.0), pipe.image, uint64_t(i), out);
  });
  std::printf("\npipe frame incl. truth: ours %.2f ms, straightforward OpenCV renderer %.2f ms, ratio %.2f\n",
              ours, opencv, ours / opencv);

  /* baseline 2: the element against videotestsrc through the same pipeline (steady state
   * after 40 frames: a 30-frame cache is full by then) */
  const int total = frames * 4 + 40;
  const std::string n = " num-buffers=" + std::to_string(total);
  const std::string caps = " ! video/x-raw,format=GRAY8,width=640,height=480,framerate=30/1 ! fakesink name=sink";
  const std::string yuy2 = " ! video/x-raw,format=YUY2,width=640,height=480,framerate=30/1 ! fakesink name=sink";
  const double snow = best_pipeline("videotestsrc pattern=snow" + n + caps, 40, repeats);
  const double black = best_pipeline("videotestsrc pattern=black" + n + caps, 40, repeats);
  std::printf("\nthrough GStreamer (steady state over %d frames, fakesink), ms per frame:\n", total - 40);
  std::printf("%-46s %8s %14s\n", "source (GRAY8 unless said)", "ms", "x snow");
  std::printf("%-46s %8.3f %14s\n", "videotestsrc pattern=snow", snow, "1.00");
  std::printf("%-46s %8.3f %14.2f\n", "videotestsrc pattern=black", black, black / snow);
  for (const char *scene_name : {"pipe", "conveyor"}) {
    const std::string base = std::string("laserscenesrc scene=") + scene_name + n;
    const double render = best_pipeline(base + caps, 40, repeats);
    const double cached = best_pipeline(base + " cache-frames=30" + caps, 40, repeats);
    const double cached_yuy2 = best_pipeline(base + " cache-frames=30" + yuy2, 40, repeats);
    const double quiet = best_pipeline(base + " cache-frames=30 truth-messages=false" + caps, 40, repeats);
    std::printf("%-46s %8.3f %14.2f\n", (std::string("laserscenesrc scene=") + scene_name).c_str(), render, render / snow);
    std::printf("%-46s %8.3f %14.2f\n", "  cache-frames=30", cached, cached / snow);
    std::printf("%-46s %8.3f %14.2f\n", "  cache-frames=30 (YUY2)", cached_yuy2, cached_yuy2 / snow);
    std::printf("%-46s %8.3f %14.2f\n", "  cache-frames=30 truth-messages=false", quiet, quiet / snow);
  }
  gst_deinit();
  return 0;
}
