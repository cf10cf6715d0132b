/* The laser3dtriangulate plugin: triangulation of polar cone-laser profiles (002). */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstconetriangulate.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(conetriangulate, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, laser3dtriangulate,
                  "gst-laser3d cone-laser triangulation and pipe fit (002)", plugin_init, VERSION,
                  GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
