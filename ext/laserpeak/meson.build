# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# laserpeak: sub-pixel laser stripe detection. In ext/ because the element reads
# background-file with OpenCV imgcodecs. The detection kernels are a static library of their
# own, free of GStreamer and OpenCV, so the unit test and the benchmark link exactly the code
# the element runs.
laserpeak_kernels = static_library('laserpeak-kernels',
  'peak_detect.cpp',
  'peak_edges.cpp',
  'peak_frame.cpp',
  'stripe_render.cpp',
  include_directories : [config_inc],
  dependencies : [laser3d_core_dep],
  pic : true,
)
laserpeak_kernels_dep = declare_dependency(
  link_with : laserpeak_kernels,
  include_directories : include_directories('.'),
  dependencies : [laser3d_core_dep],
)

laserpeak_plugin = shared_library('gstlaserpeak',
  'plugin.cpp',
  'gstlaserpeak.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [laserpeak_kernels_dep, laser3d_gst_dep, gstbase_dep, gstvideo_dep, opencv_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += laserpeak_plugin
