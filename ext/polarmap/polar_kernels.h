// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap kernels: apply a precomputed remap table to the luma of one frame.
 *
 * This file depends on nothing but the C++ standard library, so it cross-compiles on its own
 * (aarch64, see docs/elements/polarmap.md) and the NEON/portable paths are tested under qemu.
 *
 * Fixed-point format (quantised once, by the LUT builder in polar_lut.cpp):
 *   Each output sample whose 2x2 footprint lies inside the source image has
 *     offset  uint32  byte offset, inside the luma plane, of the top-left luma sample of the
 *                     footprint: y0 * stride + x0 * step (step = 1 for GRAY8 / I420 / NV12
 *                     planes, 2 for YUY2 / UYVY / GRAY16_LE; for UYVY too the offset is 2 x0, the
 *                     chroma byte before Y(x0), and the kernel takes bytes 1 and 3)
 *     fx, fy  uint8   sub-pixel position in 1/256 px: the exact source position (x, y) is
 *                     rounded once to the 1/256 px grid, X = round(256 x), and split into
 *                     x0 = X >> 8, fx = X & 255 (same for y). Position error <= 1/512 px per axis.
 *   Bilinear weights are (256 - fx, fx) x (256 - fy, fy): 8-bit fractions, 9-bit weights, and
 *     out = (((a (256 - fx) + b fx) (256 - fy) + (c (256 - fx) + d fx) fy) + 2^15) >> 16,
 *   exact in 32-bit integers for 16-bit samples (max 65535 * 65536 + 2^15 < 2^32); rounding is
 *   the only arithmetic error (<= 0.5 output LSB).
 *   Nearest: offset of the nearest source sample (x, y rounded), no fractions.
 *   Bytes per output sample: 6 (bilinear) or 4 (nearest) for inside samples, 0 for outside
 *   ones, plus 12 bytes per run (a few thousand runs per 720 x 256 frame).
 *
 * The table is a sequence of runs: a run is `length` consecutive output samples of one output
 * row, either all inside (consuming `length` consecutive table entries) or all outside (filled
 * with the outside value). No per-sample branch is needed.
 *
 * Loads: the two horizontally adjacent luma samples of a footprint row are read with one
 * unaligned 16-bit load (GRAY8 planes) or one 32-bit load (YUY2 Y0 U Y1 V, UYVY U Y0 V Y1,
 * GRAY16 two samples), i.e. 2 loads per bilinear sample instead of 4. The portable kernel
 * gathers the words of a block into a buffer and blends it in a separate loop that the compiler
 * vectorises (SSE2 / NEON); on x86-64 CPUs with AVX2 a second copy compiled for AVX2 is chosen
 * at run time, and an AVX2-gather kernel is kept for comparison. On ARM (__ARM_NEON: AArch64,
 * ARMv7 -mfpu=neon) a NEON intrinsics kernel loads the words straight into vector lanes and
 * blends 8 samples in registers, with no buffer round trip (docs/benchmarks.md, "polarmap").
 * Every path gives the portable kernel's output bit for bit.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace polarmap {

/* How luma samples sit in the plane the kernel reads. GRAY8 is also the Y plane of I420/NV12. */
enum class LumaLayout : uint8_t { Gray8, Gray16, Yuy2, Uyvy };

/* Bytes from one luma sample to the next along a row. */
constexpr int luma_step(LumaLayout l) { return l == LumaLayout::Gray8 ? 1 : 2; }
/* Output sample size in bytes: 16-bit only for GRAY16_LE input. */
constexpr int output_bytes(LumaLayout l) { return l == LumaLayout::Gray16 ? 2 : 1; }

enum class Interpolation : int { Nearest = 0, Bilinear = 1 };

struct SourceLayout {
  int width = 0, height = 0; /* luma samples */
  LumaLayout luma = LumaLayout::Gray8;
  size_t stride = 0;         /* bytes from one luma row to the next */
  /* Bytes of the plane the kernel may touch: (height - 1) * stride + width * step. */
  size_t required_bytes() const {
    return height > 0 ? size_t(height - 1) * stride + size_t(width) * size_t(luma_step(luma)) : 0;
  }
};

struct Run {
  uint16_t row;       /* output row */
  uint16_t column;    /* first output column */
  uint16_t length;    /* samples */
  uint16_t inside;    /* 1: remapped from the table; 0: outside-value */
  uint32_t first;     /* first table entry (inside runs) */
};
static_assert(sizeof(Run) == 12, "run is 12 bytes");

struct RemapTable {
  SourceLayout source;
  int out_width = 0, out_height = 0;
  Interpolation interpolation = Interpolation::Bilinear;
  std::vector<Run> runs;
  std::vector<uint32_t> offset; /* one per inside sample, in run order */
  std::vector<uint8_t> fx, fy;  /* bilinear only; empty for nearest */

  size_t inside_samples() const { return offset.size(); }
  /* Bytes of table memory (what lives on the board). */
  size_t bytes() const {
    return runs.size() * sizeof(Run) + offset.size() * 4 + fx.size() + fy.size();
  }
  /* Splits the runs into `parts` contiguous ranges of about equal work; returns parts + 1
   * run indices (first = 0, last = runs.size()). */
  std::vector<size_t> split(int parts) const;
  /* The same table for another stride / luma layout of the same image size (offsets are
   * rewritten; geometry and fractions are unchanged). */
  RemapTable relayout(LumaLayout luma, size_t stride) const;
};

/* Remaps runs [run_begin, run_end) of one frame. `plane` is the luma plane (GRAY8 / I420 Y /
 * NV12 Y / packed YUY2 / UYVY / GRAY16_LE) with the table's stride; `out` is the output image
 * (uint8 samples, or uint16 for GRAY16) with `out_stride` bytes per row. `outside_value` is
 * clamped to 255 for 8-bit output. */
void remap(const RemapTable &table, const uint8_t *plane, uint8_t *out, size_t out_stride,
           uint16_t outside_value, size_t run_begin, size_t run_end);
inline void remap(const RemapTable &table, const uint8_t *plane, uint8_t *out,
                  size_t out_stride, uint16_t outside_value) {
  remap(table, plane, out, out_stride, outside_value, 0, table.runs.size());
}

/* Kernel selection (process-wide), for tests and benchmarks. Auto = the fastest measured on
 * this CPU: on x86-64 with AVX2 the portable code compiled for AVX2 (scalar pair loads, 8-lane
 * blend), on ARM with NEON the NEON intrinsics kernel (lane loads, 8-sample blend);
 * Avx2Gather = the AVX2 gather kernel; Portable = the baseline build (SSE2 on x86-64, NEON on
 * ARM, both auto-vectorised). A choice this CPU lacks (Avx2 on ARM) runs what Auto runs. */
enum class KernelChoice { Auto, Portable, Avx2, Avx2Gather };
void select_kernels(KernelChoice choice);
/* Which code path remap() uses now ("avx2", "avx2-gather", "sse2", "neon" (the intrinsics),
 * "neon-autovec" (Portable on ARM), "portable"). */
const char *kernel_path();

}  // namespace polarmap
