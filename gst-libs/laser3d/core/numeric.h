// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: small numeric helpers that several layers need, written once.
 *
 * median(): the statistical median. For an odd count the middle value; for an even count the
 * mean of the two middle values (so a symmetric sample gives its centre); for no values NaN
 * (no value is not zero). NaN inputs are not supported (callers pass finite values).
 * Everything here is plain C++ (header only).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace laser3d {

inline constexpr double kDeg = M_PI / 180.0; /* radians per degree */
/* sigma of a normal distribution per median absolute deviation (robust scale = kMadToSigma MAD) */
inline constexpr double kMadToSigma = 1.4826;

/* The median of v[0..n), as defined above, reordering v in place (no copy: for the loops that
 * keep their own scratch buffers). */
template <class T>
double median_in_place(T *v, size_t n) {
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = n / 2;
  std::nth_element(v, v + mid, v + n);
  const double upper = double(v[mid]);
  if (n % 2 != 0) return upper;
  /* nth_element leaves the lower half before `mid`: its largest is the other middle value */
  return 0.5 * (upper + double(*std::max_element(v, v + mid)));
}

/* The median of `values` (taken by value: the copy is reordered), as defined above. */
template <class T>
double median(std::vector<T> values) {
  return median_in_place(values.data(), values.size());
}

/* An angle in degrees brought into [0, 360) (fmod; a tiny negative angle may round to 360). */
inline double wrap_deg(double a) {
  a = std::fmod(a, 360.0);
  if (a < 0) a += 360.0;
  return a;
}

/* `v` with `digits` decimals (fixed notation), for reports. */
inline std::string fixed(double v, int digits = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace laser3d
