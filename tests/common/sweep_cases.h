// SPDX-License-Identifier: LGPL-2.1-or-later
/* The inputs of multiviewstereo's sweep kernels (ext/multiviewstereo/sweep_kernels.h) that
 * tests/unit/test_sweep_kernels.cpp checks against scalar references and
 * tests/cross/test_x86_golden.cpp against x86-64's results. Each test brings its own numbers:
 * `value()` for the images, `fraction()` for the bilinear weights (both return floats). */
#pragma once

#include "sweep_kernels.h"

#include <cstdint>
#include <vector>

namespace laser3d::test {

/* One view warped onto one plane over an extended tile of rows x cols: source rows 10.. with a
 * weight per row, four column runs whose offsets change (as a scaled view produces them). */
struct WarpCase {
  static constexpr int rows = 24, cols = 72, source_width = 160, source_height = 60;
  std::vector<float> source, reference, row_frac, col_frac, terms;
  std::vector<int32_t> row_index;
  std::vector<multiviewstereo::ColumnRun> runs{{0, 19, 30}, {19, 45, 31}, {45, 70, 32}, {70, cols, 34}};

  template <class Value, class Fraction>
  WarpCase(Value value, Fraction fraction)
      : source(size_t(source_width) * source_height),
        reference(size_t(rows) * (cols + multiviewstereo::kPad)),
        row_frac(rows),
        col_frac(cols + multiviewstereo::kPad, 0.f),
        terms(size_t(rows) * terms_stride(), 0.f),
        row_index(rows) {
    for (float &v : source) v = value();
    for (float &v : reference) v = value();
    for (int i = 0; i < rows; ++i) {
      row_index[size_t(i)] = 10 + i;
      row_frac[size_t(i)] = fraction();
    }
    for (int c = 0; c < cols; ++c) col_frac[size_t(c)] = fraction();
  }
  static size_t terms_stride() { return size_t(cols + 2 * multiviewstereo::kPad); }
  static size_t reference_stride() { return size_t(cols + multiviewstereo::kPad); }

  /* The job that writes `terms` (rows x cols, stride terms_stride()). */
  multiviewstereo::WarpJob job() {
    multiviewstereo::WarpJob j;
    j.rows = rows;
    j.cols = cols;
    j.source = source.data();
    j.source_stride = size_t(source_width);
    j.row_index = row_index.data();
    j.row_frac = row_frac.data();
    j.col_frac = col_frac.data();
    j.runs = runs.data();
    j.run_count = int(runs.size());
    j.reference = reference.data();
    j.reference_stride = reference_stride();
    j.terms = terms.data();
    j.terms_stride = terms_stride();
    return j;
  }
};

}  // namespace laser3d::test
