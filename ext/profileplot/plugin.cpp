/* The profileplot plugin: the host-side graph of profiles and point clouds. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstprofileplot.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(profileplot, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, profileplot,
                  "gst-laser3d live graphs of laser profiles and point clouds", plugin_init,
                  VERSION, GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
