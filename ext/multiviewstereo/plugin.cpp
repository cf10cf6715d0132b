// SPDX-License-Identifier: LGPL-2.1-or-later
/* The multiviewstereo plugin: multi-baseline stereo of 001's five-camera rig. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gstmultiviewstereo.h"

static gboolean plugin_init(GstPlugin *plugin) { return GST_ELEMENT_REGISTER(multiviewstereo, plugin); }

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, multiviewstereo,
                  "gst-laser3d multi-baseline stereo over N synchronised views", plugin_init, VERSION, GST_LICENSE,
                  GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
