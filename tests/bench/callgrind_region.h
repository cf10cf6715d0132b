// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The benchmarks' counted region under callgrind. Run with `valgrind --tool=callgrind
 * --instr-atstart=no --collect-atstart=no --toggle-collect=FUNCTION`, a program's set-up
 * (plugin loading, scene rendering, LUT building) runs uninstrumented, several times faster,
 * and instrumentation starts just before the counted function is entered: the count inside it
 * is the same as with instrumentation from the start (the program does the same work), which
 * is what tests/bench/callgrind_counts.py relies on to keep the suite's cost in seconds.
 * Without valgrind's header (or outside valgrind) this is a no-op. */
#pragma once

#include <sstream>
#include <string>
#include <vector>

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define LASER3D_HAVE_CALLGRIND_H 1
#endif
#endif

/* "a,b,c" -> {"a", "b", "c"}: the variants one run counts, each in its own call of the counted
 * function (callgrind --dump-after=FUNCTION writes one dump per call). */
inline std::vector<std::string> bench_split_list(const std::string &list) {
  std::vector<std::string> names;
  std::istringstream in(list);
  for (std::string name; std::getline(in, name, ',');)
    if (!name.empty()) names.push_back(name);
  return names;
}

inline void bench_start_counting() {
#ifdef LASER3D_HAVE_CALLGRIND_H
  CALLGRIND_START_INSTRUMENTATION;
#endif
}
