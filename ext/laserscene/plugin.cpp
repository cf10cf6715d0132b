// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The laserscene plugin: synthetic laser scenes for tests, demos and benchmarks. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstlaserscenesrc.h"
#include "gstrigscenesrc.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  return GST_ELEMENT_REGISTER(laserscenesrc, plugin) && GST_ELEMENT_REGISTER(rigscenesrc, plugin);
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, laserscene,
                  "gst-laser3d synthetic laser scenes with ground truth", plugin_init, VERSION,
                  GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
