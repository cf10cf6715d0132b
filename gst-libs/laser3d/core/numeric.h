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

/* The median of `values` (taken by value: the copy is reordered), as defined above. */
template <class T>
double median(std::vector<T> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + long(mid), values.end());
  const double upper = double(values[mid]);
  if (values.size() % 2 != 0) return upper;
  /* nth_element leaves the lower half before `mid`: its largest is the other middle value */
  const double lower = double(*std::max_element(values.begin(), values.begin() + long(mid)));
  return 0.5 * (upper + lower);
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
