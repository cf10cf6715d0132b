# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Same answers as x86-64 (issue 12): tests/cross/test_x86_golden.cpp compares the kernels'
# outputs (bit-identical) and the pipe, line and rig chains' profiles, clouds and depth maps
# (within tolerances)
# with tests/cross/x86-golden.txt, written by the x86-64 build. It runs natively (the file is
# current) and under qemu-user in the arm64 / armhf cross builds (cross/run.sh), where the whole
# unit and element suites run too.
golden_enabled = true
foreach p : ['polarmap', 'laserpeak', 'triangulate', 'linescan']
  golden_enabled = golden_enabled and enabled_plugins.contains(p)
endforeach
if golden_enabled
  golden_deps = [test_common_dep, opencv_dep, eigen_dep, get_variable('polarmap_kernels_dep'),
                 get_variable('laserpeak_kernels_dep')]
  golden_args = []
  # multiviewstereo's kernels and rig chain, when that plugin is built
  if is_variable('multiviewstereo_kernels_dep')
    golden_deps += get_variable('multiviewstereo_kernels_dep')
    golden_args += '-DLASER3D_GOLDEN_MULTIVIEWSTEREO=1'
  endif
  golden_exe = executable('cross-x86-golden', 'test_x86_golden.cpp', cpp_args : golden_args,
    dependencies : golden_deps)
  test('x86_golden', golden_exe, env : test_env, suite : 'cross', timeout : 300,
       depends : plugin_targets, protocol : 'gtest')
endif
