# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Benchmark programs (not tests): each prints our figure beside a baseline measured in the same
# run, as a ratio. `tests/bench/run.sh` runs them all and the callgrind counts; docs/benchmarks.md.
bench_programs = {
  'scene' : ['laserscene'],
  'polarmap' : ['polarmap'],
  'laserpeak' : ['laserpeak'],
  'rtppolar' : ['rtppolar'],
  'pipeline' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate'],
  'linescan' : ['laserscene', 'laserpeak', 'linescan'],
  'recording' : [],
  'multiviewstereo' : ['polarmap', 'multiviewstereo'],
}
bench_executables = {}
foreach name, needs : bench_programs
  src = 'bench_' + name + '.cpp'
  enabled = true
  foreach p : needs
    enabled = enabled and enabled_plugins.contains(p)
  endforeach
  if enabled
    deps = [laser3d_dep, opencv_dep, eigen_dep, gstapp_dep, thread_dep, gstcheck_dep]
    foreach v : ['polarmap_kernels_dep', 'laserpeak_kernels_dep', 'rtppolar_format_dep',
                 'triangulate_kernels_dep', 'linescan_kernels_dep', 'multiviewstereo_kernels_dep']
      if is_variable(v)
        deps += get_variable(v)
      endif
    endforeach
    bench_executables += {name : executable('bench-' + name, src, dependencies : deps,
                                            include_directories : include_directories('.'))}
  endif
endforeach

# The instruction counts docs/benchmarks.md quotes, enforced within 10 % (callgrind_counts.py):
# the release build's counts on x86-64 (AVX2 + FMA: skipped elsewhere), not a sanitizer or an
# unoptimised build's. valgrind is one of setup.sh's test packages.
if host_machine.cpu_family() == 'x86_64' and get_option('b_sanitize') == 'none' and \
   get_option('optimization') == '3'
  counted = []
  foreach b : ['polarmap', 'laserpeak', 'pipeline', 'linescan']
    if b in bench_executables
      counted += bench_executables[b]
    endif
  endforeach
  if counted.length() == 4
    test('callgrind_counts', find_program('python3'),
         args : [files('callgrind_counts.py'), meson.project_build_root(),
                 '--docs', meson.project_source_root() / 'docs' / 'benchmarks.md'],
         env : test_env, suite : 'bench', depends : counted + plugin_targets, timeout : 300)
  endif
endif
