# Unit tests: one gtest program per area, tests/unit/test_<name>.cpp. The value lists the
# plugins whose private kernels the test links (empty: the laser3d library alone).
fs = import('fs')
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
}
foreach name, needs : unit_tests
  src = 'test_' + name + '.cpp'
  enabled = fs.exists(src)
  foreach p : needs
    enabled = enabled and get_option('plugins').contains(p)
  endforeach
  if enabled
    deps = [test_common_dep, opencv_dep, eigen_dep]
    # Element-private kernels (static libraries declared by the plugin directories).
    foreach v : ['polarmap_kernels_dep', 'laserpeak_kernels_dep', 'rtppolar_format_dep',
                 'triangulate_kernels_dep', 'linescan_kernels_dep']
      if is_variable(v)
        deps += get_variable(v)
      endif
    endforeach
    exe = executable('unit-' + name, src, dependencies : deps,
      cpp_args : ['-DLASER3D_TEST_DATA="' + meson.project_source_root() / 'tests' / 'data' + '"'])
    test(name, exe, env : test_env, suite : 'unit', timeout : 300, protocol : 'gtest')
  endif
endforeach
