# Test environment: our uninstalled plugins first, a private registry so an installed copy or a
# stale cache cannot interfere (GStreamer's tests/check/meson.build pattern). The system plugin
# path stays, because pipeline tests use core elements (appsrc, fakesink, rtpbin, ...).
test_env = environment()
test_env.set('GST_PLUGIN_PATH_1_0', plugin_dirs)
test_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'registry.bin')
test_env.set('GST_DEBUG', '*:1')
test_env.set('GST_STATE_IGNORE_ELEMENTS', '')
test_env.set('LASER3D_SOURCE_ROOT', meson.project_source_root())
test_env.set('LASER3D_BUILD_ROOT', meson.project_build_root())
test_env.prepend('PATH', meson.project_build_root() / 'tools')

test_deps = [laser3d_dep, gtest_dep, gstcheck_dep, gstbase_dep, gstvideo_dep, gstapp_dep]

subdir('common')
subdir('unit')
subdir('elements')
subdir('pipelines')
subdir('cross')
if get_option('benchmarks')
  subdir('bench')
endif
if get_option('fuzzing')
  subdir('fuzz')
endif
