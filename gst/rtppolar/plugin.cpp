/* The rtppolar plugin: X-LASER3D RTP payloader and depayloader for laser profiles and point
 * clouds (docs/rtp-payload.md, docs/streaming.md). */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif
#include <laser3d/gst/meta.h>

#include "gstrtppolardepay.h"
#include "gstrtppolarpay.h"

static gboolean plugin_init(GstPlugin *plugin) {
  laser3d::register_metas();
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER(rtppolarpay, plugin);
  ok |= GST_ELEMENT_REGISTER(rtppolardepay, plugin);
  return ok;
}

GST_PLUGIN_DEFINE(GST_VERSION_MAJOR, GST_VERSION_MINOR, rtppolar,
                  "gst-laser3d RTP payloading of laser profiles and point clouds", plugin_init,
                  VERSION, GST_LICENSE, GST_PACKAGE_NAME, GST_PACKAGE_ORIGIN)
