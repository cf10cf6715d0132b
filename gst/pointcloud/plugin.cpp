/* The pointcloud plugin: elements that consume point clouds and profiles. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstcloudmerge.h"
#include "gstheightmap.h"
#include "gstpointcloudsink.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(pointcloudsink, plugin);
  ok |= GST_ELEMENT_REGISTER(heightmap, plugin);
  ok |= GST_ELEMENT_REGISTER(cloudmerge, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, laser3dcloud,
                  "gst-laser3d point cloud sinks and converters", plugin_init, VERSION, GST_LICENSE,
                  GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
