# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
project('gst-laser3d', 'cpp', 'c',
  version : '0.1.0',
  license : 'LGPL-2.1-or-later',
  meson_version : '>= 1.0.0',
  default_options : [
    'cpp_std=c++17',
    'warning_level=2',          # -Wall -Wextra
    'buildtype=release',        # the kernels are written to be vectorised at -O3
    'b_ndebug=false',
  ])

gst_req = '>= 1.22.0'
gst_dep = dependency('gstreamer-1.0', version : gst_req)
gstbase_dep = dependency('gstreamer-base-1.0', version : gst_req)
gstvideo_dep = dependency('gstreamer-video-1.0', version : gst_req)
# rtppolar's own dependency (not looked up when the plugin is disabled).
gstrtp_dep = dependency('gstreamer-rtp-1.0', version : gst_req, required : get_option('rtppolar'))
gstnet_dep = dependency('gstreamer-net-1.0', version : gst_req)
gstapp_dep = dependency('gstreamer-app-1.0', version : gst_req)
gstcheck_dep = dependency('gstreamer-check-1.0', version : gst_req, required : get_option('tests'))
opencv_dep = dependency('opencv4', version : '>= 4.5')
eigen_dep = dependency('eigen3', version : '>= 3.3')
thread_dep = dependency('threads')
gtest_dep = dependency('gtest', main : false, required : get_option('tests'))

cxx = meson.get_compiler('cpp')
add_project_arguments(
  cxx.get_supported_arguments([
    '-Wshadow=local',
    '-Wnon-virtual-dtor',
    '-Wno-missing-field-initializers',   # GObject/GStreamer static tables
    '-fno-strict-aliasing',
  ]),
  '-DGST_USE_UNSTABLE_API',
  language : 'cpp')
add_project_arguments('-DGST_USE_UNSTABLE_API', language : 'c')

plugins_install_dir = get_option('libdir') / 'gstreamer-1.0'

cdata = configuration_data()
cdata.set_quoted('PACKAGE', 'gst-laser3d')
cdata.set_quoted('PACKAGE_NAME', 'gst-laser3d')
cdata.set_quoted('VERSION', meson.project_version())
cdata.set_quoted('GST_LICENSE', 'LGPL')
cdata.set_quoted('GST_PACKAGE_NAME', 'gst-laser3d')
cdata.set_quoted('GST_PACKAGE_ORIGIN', 'https://github.com/gst-laser3d/gst-laser3d')
configure_file(output : 'config.h', configuration : cdata)
config_inc = include_directories('.')

# Every plugin appends its build directory here so tests and `meson devenv`
# find the uninstalled elements.
plugin_dirs = []
plugin_targets = []
# The plugins this configuration builds (their option names): tests that need a plugin are
# defined only when it is here.
enabled_plugins = []

# Installed data (issue 15 item 7): the scripts with their calibration files, SDP and systemd
# files under $datadir/gst-laser3d/pipelines (the scripts find calib/ beside themselves), the
# documentation under $datadir/doc/gst-laser3d. Tagged runtime / doc: cross/package.sh installs
# `--tags runtime` (no headers, no pkg-config file: the library has no stated API).
pkgdata_dir = get_option('datadir') / 'gst-laser3d'
install_data(files('pipelines/common.sh'), install_dir : pkgdata_dir / 'pipelines',
  install_tag : 'runtime')
install_data(
  files('pipelines/calibrate-camera.sh', 'pipelines/calibrate-cone.sh',
        'pipelines/calibrate-line-laser.sh', 'pipelines/calibrate-rig.sh',
        'pipelines/conveyor-scan.sh', 'pipelines/host-view.sh', 'pipelines/mirror-alignment.sh',
        'pipelines/mushroom-bottle-scan.sh', 'pipelines/pipe-inspection.sh', 'pipelines/pipe-profile-demo.sh',
        'pipelines/rig-reconstruct.sh', 'pipelines/robot-pipe-profiler.sh'),
  install_dir : pkgdata_dir / 'pipelines', install_mode : 'rwxr-xr-x', install_tag : 'runtime')
foreach d : ['calib', 'scenes', 'sdp', 'systemd']
  install_subdir('pipelines' / d, install_dir : pkgdata_dir / 'pipelines', install_tag : 'runtime')
endforeach
install_subdir('docs', install_dir : get_option('datadir') / 'doc' / 'gst-laser3d',
  strip_directory : true, install_tag : 'doc')
install_data('README.md', install_dir : get_option('datadir') / 'doc' / 'gst-laser3d',
  install_tag : 'doc')

subdir('gst-libs/laser3d')
subdir('gst')
subdir('ext')
subdir('tools')
if get_option('tests').allowed()
  subdir('tests')
endif

devenv = environment()
devenv.prepend('GST_PLUGIN_PATH_1_0', plugin_dirs)
devenv.prepend('PATH', meson.current_build_dir() / 'tools')
meson.add_devenv(devenv)

summary({
  'plugins' : enabled_plugins,
  'tests' : get_option('tests').allowed(),
  'benchmarks' : get_option('benchmarks'),
  'fuzzing' : get_option('fuzzing'),
}, section : 'gst-laser3d')
