/* The laserscene plugin: synthetic laser scenes for tests, demos and benchmarks. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstlaserscenesrc.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  return GST_ELEMENT_REGISTER(laserscenesrc, plugin);
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, laserscene,
                  "gst-laser3d synthetic laser scenes with ground truth", plugin_init, VERSION,
                  GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
