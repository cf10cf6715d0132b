# conetriangulate (plugin laser3dtriangulate). The per-frame kernel is a static library so the
# unit tests and the pipeline benchmark link it directly (triangulate_kernels_dep).
# -fno-math-errno -fno-trapping-math: sqrt only sees non-negative arguments and no code relies
# on floating-point traps; with them GCC vectorises the branch-free loops (SSE2/AVX, NEON).
triangulate_kernels_lib = static_library('triangulate-kernels',
  'cone_kernels.cpp',
  cpp_args : cxx.get_supported_arguments(['-O3', '-fno-math-errno', '-fno-trapping-math']),
  include_directories : [config_inc],
  dependencies : [laser3d_geometry_dep],
  pic : true,
)
triangulate_kernels_dep = declare_dependency(
  link_with : triangulate_kernels_lib,
  include_directories : include_directories('.'),
  dependencies : [laser3d_geometry_dep],
)

triangulate_plugin = shared_library('gstlaser3dtriangulate',
  'plugin.cpp',
  'gstconetriangulate.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [triangulate_kernels_dep, laser3d_gst_dep, laser3d_calibration_dep, gstbase_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += triangulate_plugin
