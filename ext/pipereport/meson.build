# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# pipereport: the run report of the pipe profiler (needs OpenCV for the pictures).
pipereport_plugin = shared_library('gstpipereport',
  'plugin.cpp',
  'gstpipereport.cpp',
  'pipe_report.cpp',
  'report_output.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [laser3d_gst_dep, laser3d_calibration_dep, gstbase_dep, opencv_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += pipereport_plugin
