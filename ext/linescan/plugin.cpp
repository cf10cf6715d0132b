/* The laser3dlinescan plugin: the line-laser conveyor scanner of 000. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/meta.h>

#include "gstlinetriangulate.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  return GST_ELEMENT_REGISTER(linetriangulate, plugin);
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, laser3dlinescan,
                  "gst-laser3d line-laser scanner: profiles to metric point clouds (000)",
                  plugin_init, VERSION, GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
