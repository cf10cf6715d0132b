/* The laserpeak plugin: laser stripe detection. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstlaserpeak.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(laserpeak, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, laserpeak,
                  "gst-laser3d sub-pixel laser stripe detection", plugin_init, VERSION,
                  GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
