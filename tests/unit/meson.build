# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Unit tests: one gtest program per area, tests/unit/test_<name>.cpp. The value lists the
# plugins whose private kernels the test links (empty: the laser3d library alone); the test is
# built when all of them are (their feature options). A listed source that is missing is a
# configure error.
unit_tests = {
  'numeric' : [],
  'media' : [],
  'calib_file' : [],
  'camera_model' : [],
  'ply' : [],
  'scene' : [],
  'scene_parameters' : [],
  'cone_geometry' : [],
  'cone_kernels' : ['triangulate'],
  'pipe_fit' : [],
  'design' : [],
  'line_models' : [],
  'line_calibration' : [],
  'calibration' : [],
  'polar_lut' : ['polarmap'],
  'peak_kernels' : ['laserpeak'],
  'rtp_format' : ['rtppolar'],
  'rig' : [],
  'rig_protocol' : [],
  'rig_calibration' : [],
  'plane_sweep' : ['polarmap', 'multiviewstereo'],
  'sweep_kernels' : ['polarmap', 'multiviewstereo'],
}
# Minutes each under qemu-user (the rig's calibration and plane-sweep accuracy runs): left out of
# the ARM test stage unless CROSS_ALL_TESTS=1 (cross/run.sh); x86_golden checks the same kernels
# and the rig chain on every architecture in seconds.
slow_under_qemu = ['rig', 'rig_calibration', 'plane_sweep']
foreach name, needs : unit_tests
  src = 'test_' + name + '.cpp'
  enabled = true
  foreach p : needs
    enabled = enabled and enabled_plugins.contains(p)
  endforeach
  if enabled
    deps = [test_common_dep, opencv_dep, eigen_dep]
    # Element-private kernels (static libraries declared by the plugin directories).
    foreach v : ['polarmap_kernels_dep', 'laserpeak_kernels_dep', 'rtppolar_format_dep',
                 'triangulate_kernels_dep', 'linescan_kernels_dep', 'multiviewstereo_kernels_dep']
      if is_variable(v)
        deps += get_variable(v)
      endif
    endforeach
    exe = executable('unit-' + name, src, dependencies : deps)
    test(name, exe, env : test_env, timeout : 300, protocol : 'gtest',
         suite : slow_under_qemu.contains(name) ? ['unit', 'slow-under-qemu'] : ['unit'])
  endif
endforeach
