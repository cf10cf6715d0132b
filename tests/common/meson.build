# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
test_common_lib = static_library('laser3d-test-common',
  'test_util.cpp',
  include_directories : [config_inc],
  dependencies : [laser3d_dep, gtest_dep, gstcheck_dep, gstapp_dep],
)
test_common_dep = declare_dependency(
  link_with : test_common_lib,
  include_directories : include_directories('.'),
  dependencies : [laser3d_dep, gtest_dep, gstcheck_dep, gstapp_dep],
)
