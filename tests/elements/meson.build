# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# GstHarness element tests: tests/elements/test_<name>.cpp, built when every plugin it needs
# is (the plugins' feature options, e.g. -Dpolarmap=disabled leaves polarmap's tests out).
element_tests = {
  'documentation' : [],
  'states' : [],
  'pointcloudsink' : ['pointcloud'],
  'laserscenesrc' : ['laserscene'],
  'rigscenesrc' : ['laserscene'],
  'polarmap' : ['polarmap'],
  'laserpeak' : ['laserpeak'],
  'laserpeak_scene' : ['laserpeak', 'laserscene', 'polarmap'],
  'rtppolar' : ['rtppolar'],
  'conetriangulate' : ['triangulate', 'laserscene', 'polarmap', 'laserpeak'],
  'linetriangulate' : ['linescan', 'laserscene', 'laserpeak'],
  'profileplot' : ['profileplot'],
  'pipereport' : ['pipereport', 'triangulate', 'laserscene', 'polarmap', 'laserpeak'],
  'heightmap' : ['pointcloud'],
  'cloudmerge' : ['pointcloud'],
  'multiviewstereo' : ['polarmap', 'multiviewstereo'],
  'caps_errors' : ['polarmap', 'laserpeak', 'triangulate', 'linescan', 'pointcloud', 'rtppolar'],
}
# Element-private static libraries some element tests link (e.g. laserpeak's stripe renderer).
element_private_deps = []
foreach v : ['laserpeak_kernels_dep']
  if is_variable(v)
    element_private_deps += get_variable(v)
  endif
endforeach
foreach name, needs : element_tests
  src = 'test_' + name + '.cpp'
  enabled = true
  foreach p : needs
    enabled = enabled and enabled_plugins.contains(p)
  endforeach
  if enabled
    exe = executable('element-' + name, src,
      dependencies : [test_common_dep, opencv_dep, eigen_dep, gstrtp_dep, gstvideo_dep] + element_private_deps)
    env = test_env
    if name == 'documentation' and get_option('b_sanitize') != 'none'
      # Under meson test (only there), GCC 12's LeakSanitizer crashes at exit ("Tracer caught
      # signal 11") in the one process that instantiates every element of every plugin. Memory
      # errors are still checked here; each element's leaks are checked by its own test.
      env.set('ASAN_OPTIONS', 'detect_leaks=0:abort_on_error=1:detect_odr_violation=0')
    endif
    test(name, exe, env : env, suite : 'elements', timeout : 300,
         depends : plugin_targets, protocol : 'gtest')
  endif
endforeach
