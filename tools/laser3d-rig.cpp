// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-rig: the five-camera rig's capture side (001, docs/rig.md "Capture").
 *
 *   laser3d-rig host  [options]   network clock, capture commands, files, '+' preview, report
 *   laser3d-rig board [options]   one camera on the host's clock (v4l2src or the synthetic rig)
 */
#include "rig_roles.h"
#include "tool_args.h"

#include <laser3d/core/rig_protocol.h>

#include <gst/gst.h>

#include <cstdio>
#include <cstring>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fputs(
      "usage: laser3d-rig host [options]\n"
      "         --control-port N (5000) --clock-port N (5001) --file-port N (5002)\n"
      "         --preview-port N (5100: camera c's RTP on N + c, RTCP on N + 10 + c, receiver\n"
      "         reports to the board's N + 20 + c) --preview-size WxH (160x120)\n"
      "         --preview-latency-ms MS (50: the previews' jitter buffers)\n"
      "         --output DIR (captures) --captures N (0) --interval-ms MS (100) --lead-ms MS (150;\n"
      "         < 0: T already past, captured late)\n"
      "         --boards N (5: captures start once N boards are ready) --join-timeout S (60: or\n"
      "         then, with those that are) --start-after S (1: after they are ready)\n"
      "         --linger S (10: at most, after the last capture, for the files still due)\n"
      "         --duration S (previews only; 0 = until Ctrl-C)\n"
      "         --preview-png FILE (the '+' at the end) --display (autovideosink) --report FILE\n"
      "         --png (also camN.png beside each camN.pgm, encoded on the host)\n"
      "       laser3d-rig board --name NAME --camera 0..4 [options]\n"
      "         --host ADDRESS (127.0.0.1) --control-port N --clock-port N --file-port N\n"
      "         --preview-port N (5100 + camera: RTP to N, RTCP to N + 10, receiver reports on\n"
      "         N + 20) --preview-size WxH (160x120) --preview-rate HZ (10)\n"
      "         --device /dev/videoN (a real camera; default: the synthetic rig camera)\n"
      "         --controls 'exposure_time_absolute=100,gain=10,...' (v4l2src extra-controls)\n"
      "         --free-running (synthetic camera not triggered) --size WxH (640x480) --fps N (10)\n"
      "         --nearest-frame (free-running: the frame nearest T, not the one containing T)\n"
      "         --output DIR (keep a local copy) --velocity VX,VY,VZ (mm/s) --samples N (1)\n"
      "         --clock-tolerance-us US (1000: ready once the clock is within this of the host's)\n"
      "         --duration S (0 = until Ctrl-C)\n",
      out);
}

int host_main(int argc, char **argv) {
  rig::HostOptions o;
  tools::ArgParser args("laser3d-rig host", usage);
  args.integer("--control-port", &o.control_port)
      .integer("--clock-port", &o.clock_port)
      .integer("--file-port", &o.file_port)
      .integer("--preview-port", &o.preview_port)
      .text("--preview-size", [&o](const std::string &v) {
        const auto s = tools::parse_size(v);
        if (!s) throw tools::UsageError("--preview-size '" + v + "': expected WxH");
        o.preview_width = s->first;
        o.preview_height = s->second;
      })
      .integer("--preview-latency-ms", &o.preview_latency_ms)
      .text("--output", &o.output)
      .integer("--captures", &o.captures)
      .number("--interval-ms", &o.interval_ms)
      .number("--lead-ms", &o.lead_ms)
      .number("--start-after", &o.start_after_s)
      .integer("--boards", &o.expect_boards)
      .number("--join-timeout", &o.join_timeout_s)
      .number("--linger", &o.linger_s)
      .number("--duration", &o.duration_s)
      .text("--preview-png", &o.preview_png)
      .flag("--display", [&o] { o.display = true; })
      .flag("--png", [&o] { o.png = true; })
      .text("--report", &o.report);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (o.captures < 0 || o.interval_ms < 1 || o.lead_ms < -1000 || o.start_after_s < 0 ||
      o.expect_boards < 1 || o.expect_boards > kRigCameras || o.join_timeout_s <= 0 ||
      o.preview_latency_ms < 0 || o.preview_latency_ms > 10000)
    return args.usage_error("--captures >= 0, --interval-ms >= 1, --lead-ms >= -1000, --start-after >= 0, "
                            "--boards 1..5, --join-timeout > 0, --preview-latency-ms 0..10000");
  return rig::run_host(o);
}

int board_main(int argc, char **argv) {
  rig::BoardOptions o;
  tools::ArgParser args("laser3d-rig board", usage);
  auto size = [](const std::string &option, int *w, int *h) {
    return [option, w, h](const std::string &v) {
      const auto s = tools::parse_size(v);
      if (!s || s->first < 16 || s->second < 16 || s->first > 4096 || s->second > 4096)
        throw tools::UsageError(option + " '" + v + "': expected WxH, 16..4096");
      *w = s->first;
      *h = s->second;
    };
  };
  args.text("--name", &o.name)
      .integer("--camera", &o.camera)
      .text("--host", &o.host)
      .integer("--control-port", &o.control_port)
      .integer("--clock-port", &o.clock_port)
      .integer("--file-port", &o.file_port)
      .integer("--preview-port", &o.preview_port)
      .text("--preview-size", size("--preview-size", &o.preview_width, &o.preview_height))
      .number("--preview-rate", &o.preview_rate)
      .text("--device", &o.device)
      .text("--controls", &o.controls)
      .flag("--free-running", [&o] { o.trigger = false; })
      .flag("--nearest-frame", [&o] { o.nearest_frame = true; })
      .text("--size", size("--size", &o.width, &o.height))
      .integer("--fps", &o.fps)
      .text("--output", &o.output)
      .text("--velocity", [&o](const std::string &v) {
        const auto n = tools::parse_numbers(v, 3);
        if (!n) throw tools::UsageError("--velocity '" + v + "': expected VX,VY,VZ (mm/s)");
        for (int i = 0; i < 3; ++i) o.velocity[i] = (*n)[size_t(i)];
      })
      .integer("--samples", &o.samples)
      .number("--clock-tolerance-us", &o.clock_tolerance_us)
      .number("--duration", &o.duration_s);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (!valid_rig_board_name(o.name)) return args.usage_error("--name: 1-32 of [A-Za-z0-9_-]");
  if (o.camera < 0 || o.camera >= kRigCameras) return args.usage_error("--camera: 0..4");
  if (o.fps < 1 || o.fps > 1000 || o.preview_rate <= 0 || o.preview_rate > 1000 ||
      o.samples < 1 || o.samples > 8 || !(o.clock_tolerance_us >= 1 && o.clock_tolerance_us <= 1e6))
    return args.usage_error("--fps 1..1000, --preview-rate (0, 1000], --samples 1..8, "
                            "--clock-tolerance-us 1..1000000");
  return rig::run_board(o);
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  if (argc < 2 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "host") == 0) return host_main(argc - 1, argv + 1);
  if (std::strcmp(argv[1], "board") == 0) return board_main(argc - 1, argv + 1);
  std::fprintf(stderr, "laser3d-rig: unknown role '%s' (host or board)\n", argv[1]);
  return 2;
}
