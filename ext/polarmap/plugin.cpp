/* The polarmap plugin: the fused undistortion + polar unwrap of 002's pipe profiler. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstpolarmap.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  return GST_ELEMENT_REGISTER(polarmap, plugin);
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, polarmap,
                  "gst-laser3d fused undistortion, rectification and polar unwrap", plugin_init,
                  VERSION, GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
