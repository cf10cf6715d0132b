# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
laserscene_plugin = shared_library('gstlaserscene',
  'plugin.cpp',
  'gstlaserscenesrc.cpp',
  'gstrigscenesrc.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [laser3d_scene_structure_dep, gstbase_dep, gstvideo_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += laserscene_plugin
