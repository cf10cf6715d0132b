# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The laser3d library, layered by dependency (docs/architecture.md has the picture). Each
# layer is one shared library that links only the layers below it:
#
#   core/         records, profile geometry, errors, atomic files, PLY     (C++ standard library)
#   geometry/     camera, cone, line-laser and rig models, pipe fit, design (+ Eigen)
#   calibration/  calibration and model files, rig file, calibrations      (+ OpenCV)
#   simulation/   the synthetic scenes of laserscenesrc, the synthetic rig (+ OpenCV imgproc)
#   gst/          media types, metas, GStreamer helpers, serialisers       (+ GStreamer)
#
# gst/ is the only layer that knows GStreamer, and its shared library (liblaser3d-gst) is the
# one place that registers the metas, once per process. It links core and geometry only, so a
# plugin that needs the media types alone (rtppolar, and the fuzz build that compiles it with
# clang) links no OpenCV. The scene's structure serialiser needs the simulator: it is a static
# helper (laser3d_scene_structure_dep) linked by laserscenesrc, the tests and the tools.
#
# The headers are internal (no pkg-config file, no stated API): they are not installed.
lib_inc = include_directories('..')
lib_args = ['-DG_LOG_DOMAIN="laser3d"']

laser3d_core_lib = shared_library('laser3d-core',
  'core/atomic_file.cpp',
  'core/known_keys.cpp',
  'core/ply.cpp',
  'core/profile_geometry.cpp',
  'core/rig_protocol.cpp',
  cpp_args : lib_args,
  include_directories : lib_inc,
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
laser3d_core_dep = declare_dependency(link_with : laser3d_core_lib,
  include_directories : lib_inc)

# The pipe fit's per-point loops (geometry/pipe_fit_kernels.h) with the flags that let them
# vectorise: sqrt without errno, no traps, sums the vectoriser may reorder.
laser3d_pipe_fit_kernels_lib = static_library('laser3d-pipe-fit-kernels',
  'geometry/pipe_fit_kernels.cpp',
  cpp_args : lib_args + cxx.get_supported_arguments(['-O3', '-fno-math-errno', '-fno-trapping-math',
                                                     '-fassociative-math', '-fno-signed-zeros']),
  include_directories : lib_inc,
  pic : true,
)

laser3d_geometry_lib = shared_library('laser3d-geometry',
  'geometry/camera_model.cpp',
  'geometry/cone_design.cpp',
  'geometry/cone_model.cpp',
  'geometry/line_models.cpp',
  'geometry/pipe_fit.cpp',
  'geometry/rig_model.cpp',
  'geometry/stereo_design.cpp',
  cpp_args : lib_args,
  link_whole : laser3d_pipe_fit_kernels_lib,
  dependencies : [laser3d_core_dep, eigen_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
laser3d_geometry_dep = declare_dependency(link_with : laser3d_geometry_lib,
  dependencies : [laser3d_core_dep, eigen_dep])

laser3d_calibration_lib = shared_library('laser3d-calibration',
  'calibration/calib_file.cpp',
  'calibration/calibration.cpp',
  'calibration/false_colour.cpp',
  'calibration/line_calibration.cpp',
  'calibration/model_files.cpp',
  'calibration/rig_calibration.cpp',
  'calibration/rig_file.cpp',
  cpp_args : lib_args,
  dependencies : [laser3d_geometry_dep, opencv_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
laser3d_calibration_dep = declare_dependency(link_with : laser3d_calibration_lib,
  dependencies : [laser3d_geometry_dep, opencv_dep])

laser3d_simulation_lib = shared_library('laser3d-simulation',
  'simulation/calibration_slabs.cpp',
  'simulation/rig_scene.cpp',
  'simulation/scene.cpp',
  'simulation/scene_params.cpp',
  'simulation/scene_parameters.cpp',
  cpp_args : lib_args,
  dependencies : [laser3d_calibration_dep, opencv_dep, thread_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
laser3d_simulation_dep = declare_dependency(link_with : laser3d_simulation_lib,
  dependencies : [laser3d_calibration_dep])

laser3d_gst_lib = shared_library('laser3d-gst',
  'gst/gst_util.cpp',
  'gst/line_scan.cpp',
  'gst/media.cpp',
  'gst/meta.cpp',
  'gst/pipe_fit_structure.cpp',
  'gst/scan_travel.cpp',
  cpp_args : lib_args,
  dependencies : [laser3d_geometry_dep, gst_dep, gstbase_dep, gstvideo_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
laser3d_gst_dep = declare_dependency(link_with : laser3d_gst_lib,
  dependencies : [laser3d_geometry_dep, gst_dep, gstbase_dep, gstvideo_dep])

laser3d_scene_structure_lib = static_library('laser3d-scene-structure',
  'gst/scene_structure.cpp',
  cpp_args : lib_args,
  dependencies : [laser3d_gst_dep, laser3d_simulation_dep],
  pic : true,
)
laser3d_scene_structure_dep = declare_dependency(link_with : laser3d_scene_structure_lib,
  dependencies : [laser3d_gst_dep, laser3d_simulation_dep])

# Every layer (the tests and tools use most of them).
laser3d_dep = declare_dependency(
  dependencies : [laser3d_gst_dep, laser3d_calibration_dep, laser3d_simulation_dep,
                  laser3d_scene_structure_dep])
