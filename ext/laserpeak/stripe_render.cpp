// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "stripe_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace laserpeak::synthetic {

double pixel_integrated_gaussian(int i, double centre, double sigma, double peak) {
  const double s = sigma * std::sqrt(2.0);
  return peak * sigma * std::sqrt(M_PI / 2.0) *
         (std::erf((i + 0.5 - centre) / s) - std::erf((i - 0.5 - centre) / s));
}

void add_stripe(std::vector<double> *line, double centre, double sigma, double peak) {
  /* Beyond 8 sigma the contribution is below 1e-13 of the peak. */
  const int from = std::max(0, int(std::floor(centre - 8 * sigma)));
  const int to = std::min(int(line->size()) - 1, int(std::ceil(centre + 8 * sigma)));
  for (int i = from; i <= to; ++i) (*line)[size_t(i)] += pixel_integrated_gaussian(i, centre, sigma, peak);
}

template <class Pixel>
void quantise(const std::vector<double> &line, double noise, double scale, std::mt19937 *rng,
              Pixel *out, ptrdiff_t step) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double top = std::numeric_limits<Pixel>::max();
  for (size_t i = 0; i < line.size(); ++i) {
    double v = line[i] * scale;
    if (noise > 0) v += noise * scale * gauss(*rng);
    out[ptrdiff_t(i) * step] = Pixel(std::clamp(std::round(v), 0.0, top));
  }
}

template void quantise<uint8_t>(const std::vector<double> &, double, double, std::mt19937 *,
                                uint8_t *, ptrdiff_t);
template void quantise<uint16_t>(const std::vector<double> &, double, double, std::mt19937 *,
                                 uint16_t *, ptrdiff_t);

}  // namespace laserpeak::synthetic
