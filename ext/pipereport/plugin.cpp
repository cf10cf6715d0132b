// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The pipereport plugin: the whole-run pipe inspection report. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstpipereport.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(pipereport, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, pipereport,
                  "gst-laser3d pipe inspection reports along the pipe", plugin_init, VERSION,
                  GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
