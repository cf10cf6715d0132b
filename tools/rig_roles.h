// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-rig's two roles (docs/rig.md "Capture"): a board (one camera on the host's network
 * clock) and the host (clock provider, capture commands, file collection, '+' preview). */
#pragma once

#include <string>

namespace laser3d::rig {

struct BoardOptions {
  std::string name;          /* board name, [A-Za-z0-9_-]{1,32} */
  int camera = 0;            /* 0..4: its place in the '+' */
  std::string host = "127.0.0.1";
  int control_port = 5000;   /* host's UDP command port */
  int clock_port = 5001;     /* host's GstNetTimeProvider */
  int file_port = 5002;      /* host's TCP file port */
  int preview_port = 0;      /* host's preview RTP port for this camera: 0 = 5100 + camera */
  std::string device;        /* V4L2 device; empty = the synthetic rig camera */
  std::string controls;      /* v4l2src extra-controls for a real camera */
  bool trigger = true;       /* synthetic source: triggered (true) or free-running */
  bool nearest_frame = false; /* free-running: the frame nearest T, not the one containing T */
  int width = 640, height = 480, fps = 10;
  int preview_width = 160, preview_height = 120;
  double preview_rate = 10;
  std::string output;        /* local copy of every capture (empty: not kept) */
  double velocity[3] = {0, 0, 0};
  int samples = 1;
  double duration_s = 0;     /* 0: until SIGINT/SIGTERM */
  double clock_tolerance_us = 1000; /* ready once the net clock is this close to the host's */
};

struct HostOptions {
  int control_port = 5000, clock_port = 5001, file_port = 5002, preview_port = 5100;
  std::string output = "captures";
  int captures = 0;          /* captures to command; 0: none (previews only) */
  double interval_ms = 100;  /* between captures */
  double lead_ms = 150;      /* T = now + lead */
  double start_after_s = 1;  /* first capture this long after expect_boards are ready */
  double join_timeout_s = 60; /* ... or after this with the boards that are (a warning) */
  double linger_s = 10;      /* after the last capture: wait this long at most for files */
  int expect_boards = 5;
  std::string preview_png;   /* write the '+' here (headless) */
  bool display = false;      /* autovideosink */
  std::string report;        /* JSON report file */
  bool png = false;          /* also write camN.png (lossless, on the host) beside camN.pgm */
  double duration_s = 0;     /* previews only: run this long (0: until signal) */
  int preview_width = 160, preview_height = 120;
  int preview_latency_ms = 50; /* the previews' jitter buffers */
};

int run_board(const BoardOptions &options);
int run_host(const HostOptions &options);

}  // namespace laser3d::rig
