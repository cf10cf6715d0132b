# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# rtppolar: X-LASER3D RTP payloader/depayloader. gstreamer-rtp-1.0 is looked up at the top level
# (required by -Drtppolar=enabled, not looked up when disabled); auto without it skips the plugin.
if not gstrtp_dep.found()
  subdir_done()
endif
# The wire format (header pack/parse, validation, frame reassembly) is a static library so the
# unit test, the fuzz targets and the benchmark run exactly the element's code.
rtppolar_format_lib = static_library('rtppolar-format',
  'polar_rtp_format.cpp',
  'caps_text.cpp',
  include_directories : [config_inc],
  dependencies : [laser3d_gst_dep, gstrtp_dep],
  pic : true,
)
rtppolar_format_dep = declare_dependency(
  link_with : rtppolar_format_lib,
  include_directories : include_directories('.'),
  dependencies : [laser3d_gst_dep, gstrtp_dep],
)

# The element sources, also compiled into the fuzz targets (tests/fuzz), which register the
# elements statically instead of loading the plugin.
rtppolar_element_sources = files('gstrtppolarpay.cpp', 'gstrtppolardepay.cpp')

rtppolar_plugin = shared_library('gstrtppolar',
  'plugin.cpp',
  rtppolar_element_sources,
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [rtppolar_format_dep, gstbase_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += rtppolar_plugin
