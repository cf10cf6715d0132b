// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Synthetic laser stripes with known sub-pixel centres, for the kernel tests, the element tests
 * and the accuracy/speed benchmark (one renderer, so every figure refers to the same stripes).
 *
 * A stripe cross-section is a Gaussian of peak `peak` (DN) and standard deviation `sigma` (px)
 * centred at `centre`, integrated over each pixel (pixel i covers [i - 0.5, i + 0.5], OpenCV's
 * convention that the centre of pixel i is at i):
 *   P_i = peak * sigma * sqrt(pi/2) * (erf((i + 0.5 - c) / (sigma sqrt 2)) - erf((i - 0.5 - c) / (sigma sqrt 2)))
 * plus a background, Gaussian noise (seeded), rounding and clipping to the pixel range. 16-bit
 * renderings use the same scene scaled by `scale` (256: a 16-bit camera seeing the 8-bit scene).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

namespace laserpeak::synthetic {

/* Mean of peak * exp(-(x - centre)^2 / (2 sigma^2)) over pixel i. */
double pixel_integrated_gaussian(int i, double centre, double sigma, double peak);

/* Adds one stripe to a line of expected values. */
void add_stripe(std::vector<double> *line, double centre, double sigma, double peak);

/* Quantises expected values (times scale, plus N(0, noise * scale)) into pixels at
 * out[i * step], rounding and clipping to [0, max of Pixel]. */
template <class Pixel>
void quantise(const std::vector<double> &line, double noise, double scale, std::mt19937 *rng,
              Pixel *out, ptrdiff_t step);

}  // namespace laserpeak::synthetic
