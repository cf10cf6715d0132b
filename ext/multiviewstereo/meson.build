# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# multiviewstereo: the multi-baseline plane sweep over N synchronised views (001).
# The kernel (plane_sweep, view_remap, rig_stereo) is a static library without GStreamer, on
# the geometry layer (and OpenCV's box filters for the per-frame statistics), that the element,
# the unit tests, the benchmark and the x86-64 golden test link (multiviewstereo_kernels_dep). The hot
# loops are compiled twice: the baseline target and, on x86-64, AVX2 + FMA (chosen at run
# time). The view LUTs are applied with polarmap's fixed-point remap kernels.
if not is_variable('polarmap_kernels_dep')
  if get_option('multiviewstereo').enabled()
    error('multiviewstereo needs the polarmap plugin\'s remap kernels: enable polarmap to build it')
  endif
  warning('multiviewstereo needs the polarmap plugin\'s remap kernels: enable polarmap to build it')
  subdir_done()
endif
mvs_avx2_args = host_machine.cpu_family() == 'x86_64' ? ['-mavx2', '-mfma'] : []
multiviewstereo_avx2_lib = static_library('multiviewstereo-avx2', 'sweep_kernels_avx2.cpp',
  cpp_args : mvs_avx2_args, pic : true)
multiviewstereo_kernels_lib = static_library('multiviewstereo-kernels',
  'plane_sweep.cpp',
  'rig_stereo.cpp',
  'sweep_kernels_portable.cpp',
  'view_remap.cpp',
  link_with : multiviewstereo_avx2_lib,
  include_directories : [config_inc],
  dependencies : [laser3d_geometry_dep, polarmap_kernels_dep, opencv_dep, eigen_dep, thread_dep],
  pic : true,
)
multiviewstereo_kernels_dep = declare_dependency(
  link_with : multiviewstereo_kernels_lib,
  include_directories : include_directories('.'),
  dependencies : [laser3d_geometry_dep, polarmap_kernels_dep, opencv_dep, eigen_dep, thread_dep],
)

multiviewstereo_plugin = shared_library('gstmultiviewstereo',
  'plugin.cpp',
  'gstmultiviewstereo.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [multiviewstereo_kernels_dep, laser3d_gst_dep, laser3d_calibration_dep, gstbase_dep,
                  gstvideo_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += multiviewstereo_plugin
