# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# libFuzzer targets (clang only: CC=clang CXX=clang++ -Dfuzzing=true; tests/fuzz/run.sh does
# it). The element sources are compiled in and registered statically, so coverage reaches them.
if not enabled_plugins.contains('rtppolar')
  error('-Dfuzzing=true needs the rtppolar plugin (-Drtppolar=enabled)')
endif
foreach name : ['rtppolardepay', 'rtppolar_roundtrip', 'caps_text', 'depacketizer']
  executable('fuzz-' + name, 'fuzz_' + name + '.cpp', rtppolar_element_sources,
    include_directories : [config_inc],
    cpp_args : ['-DHAVE_CONFIG_H'],
    dependencies : [rtppolar_format_dep, gstcheck_dep, gstbase_dep, gstrtp_dep],
    link_args : ['-fsanitize=fuzzer'],
    build_by_default : true)
endforeach
# The rig's control messages: the core library's parser alone (no GStreamer).
executable('fuzz-rig_command', 'fuzz_rig_command.cpp',
  dependencies : [laser3d_core_dep],
  link_args : ['-fsanitize=fuzzer'],
  build_by_default : true)
# Writes the seed corpus (tests/fuzz/corpus) from real payloader output.
executable('fuzz-make-corpus', 'make_corpus.cpp', rtppolar_element_sources,
  include_directories : [config_inc],
  cpp_args : ['-DHAVE_CONFIG_H'],
  dependencies : [rtppolar_format_dep, gstcheck_dep, gstbase_dep, gstrtp_dep],
  build_by_default : false)
