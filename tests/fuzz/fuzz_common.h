// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Shared set-up of the rtppolar fuzz targets (GStreamer's ci/fuzzing pattern): GStreamer is
 * initialised once without scanning any plugin, criticals abort, and the two elements are
 * registered statically from the sources compiled into the target. */
#pragma once

#include <gst/gst.h>

#include <cstdio>
#include <cstdlib>

#include "gstrtppolardepay.h"
#include "gstrtppolarpay.h"

namespace laser3d::fuzz {

inline void fail(const char *what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

inline void init_gstreamer() {
  g_setenv("GST_REGISTRY_DISABLE", "yes", TRUE);
  g_setenv("GST_PLUGIN_SYSTEM_PATH_1_0", "", TRUE);
  g_setenv("GST_PLUGIN_PATH_1_0", "", TRUE);
  g_setenv("GST_DEBUG", "*:0", TRUE);
  /* A critical is a bug we want to see as a crash: abort() (libFuzzer then saves the input;
   * G_BREAKPOINT's SIGTRAP would lose it). */
  g_log_set_default_handler(
      [](const gchar *domain, GLogLevelFlags level, const gchar *message, gpointer) {
        if (level & (G_LOG_LEVEL_CRITICAL | G_LOG_LEVEL_ERROR)) {
          std::fprintf(stderr, "%s-CRITICAL: %s\n", domain ? domain : "", message);
          std::abort();
        }
      },
      nullptr);
  gst_init(nullptr, nullptr);
  if (!GST_ELEMENT_REGISTER(rtppolarpay, nullptr) || !GST_ELEMENT_REGISTER(rtppolardepay, nullptr))
    fail("cannot register the elements");
}

}  // namespace laser3d::fuzz
