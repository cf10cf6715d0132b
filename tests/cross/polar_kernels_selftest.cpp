/* Cross-architecture self-test of the polarmap kernels (no GStreamer, no OpenCV): random remap
 * tables over random frames in every luma layout, compared with the fixed-point formula of
 * polar_kernels.h evaluated here independently, sample by sample. Built for aarch64 and armhf
 * (Cortex-A8 NEON) by tests/cross/run.sh and run under qemu-user; also built natively. */
#include "polar_kernels.h"

#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

using namespace polarmap;

namespace {

int failures = 0;

uint32_t luma_at(const std::vector<uint8_t> &plane, LumaLayout l, size_t byte_offset) {
  switch (l) {
    case LumaLayout::Gray8:
    case LumaLayout::Yuy2: return plane[byte_offset];
    case LumaLayout::Uyvy: return plane[byte_offset + 1];
    case LumaLayout::Gray16: return uint32_t(plane[byte_offset]) | uint32_t(plane[byte_offset + 1]) << 8;
  }
  return 0;
}

void check_layout(LumaLayout layout, Interpolation interp, std::mt19937 &rng) {
  const int width = 37 + int(rng() % 200), height = 11 + int(rng() % 150);
  const int step = luma_step(layout);
  const size_t stride = size_t(width) * size_t(step) + (rng() % 3) * 8;
  std::vector<uint8_t> plane(stride * size_t(height));
  for (auto &b : plane) b = uint8_t(rng());

  RemapTable t;
  t.source = {width, height, layout, stride};
  t.out_width = 1 + int(rng() % 300);
  t.out_height = 1 + int(rng() % 40);
  t.interpolation = interp;
  const int max_x = interp == Interpolation::Bilinear ? width - 2 : width - 1;
  const int max_y = interp == Interpolation::Bilinear ? height - 2 : height - 1;
  for (int row = 0; row < t.out_height; ++row) {
    int column = 0;
    while (column < t.out_width) {
      const int length = std::min(t.out_width - column, 1 + int(rng() % 90));
      Run run{uint16_t(row), uint16_t(column), uint16_t(length), uint16_t(rng() % 4 != 0),
              uint32_t(t.offset.size())};
      if (run.inside) {
        for (int i = 0; i < length; ++i) {
          const uint32_t x = uint32_t(rng() % uint32_t(max_x + 1)), y = uint32_t(rng() % uint32_t(max_y + 1));
          t.offset.push_back(uint32_t(y * stride + x * uint32_t(step)));
          if (interp == Interpolation::Bilinear) {
            t.fx.push_back(uint8_t(rng()));
            t.fy.push_back(uint8_t(rng()));
          }
        }
      }
      t.runs.push_back(run);
      column += length;
    }
  }
  const int out_bytes = output_bytes(layout);
  const size_t out_stride = size_t(t.out_width) * size_t(out_bytes) + 5;
  std::vector<uint8_t> out(out_stride * size_t(t.out_height), 0xAB);
  const uint16_t outside = layout == LumaLayout::Gray16 ? 4321 : 17;
  remap(t, plane.data(), out.data(), out_stride, outside);

  for (const Run &run : t.runs) {
    for (int i = 0; i < run.length; ++i) {
      uint32_t expected = outside;
      if (run.inside) {
        const size_t e = run.first + size_t(i);
        const size_t o = t.offset[e];
        if (interp == Interpolation::Nearest) {
          expected = luma_at(plane, layout, o);
        } else {
          const uint32_t fx = t.fx[e], fy = t.fy[e];
          const uint32_t a = luma_at(plane, layout, o), b = luma_at(plane, layout, o + size_t(step));
          const uint32_t c = luma_at(plane, layout, o + stride),
                         d = luma_at(plane, layout, o + stride + size_t(step));
          expected = (((a * (256 - fx) + b * fx) * (256 - fy) + (c * (256 - fx) + d * fx) * fy) +
                      (1u << 15)) >> 16;
        }
      }
      const size_t at = size_t(run.row) * out_stride + size_t(run.column + i) * size_t(out_bytes);
      const uint32_t got = out_bytes == 2 ? uint32_t(out[at]) | uint32_t(out[at + 1]) << 8 : out[at];
      if (got != expected) {
        if (failures < 10)
          std::printf("FAIL layout %d interp %d row %d col %d: got %u expected %u\n", int(layout),
                      int(interp), run.row, run.column + i, got, expected);
        ++failures;
      }
    }
  }
  /* padding bytes after each output row are untouched */
  for (int row = 0; row < t.out_height; ++row)
    for (size_t b = size_t(t.out_width) * size_t(out_bytes); b < out_stride; ++b)
      if (out[size_t(row) * out_stride + b] != 0xAB) {
        if (failures < 10) std::printf("FAIL: wrote into row padding\n");
        ++failures;
      }
}

}  // namespace

int main() {
  std::mt19937 rng(20261214);
  for (int round = 0; round < 40; ++round)
    for (LumaLayout l : {LumaLayout::Gray8, LumaLayout::Gray16, LumaLayout::Yuy2, LumaLayout::Uyvy})
      for (Interpolation i : {Interpolation::Nearest, Interpolation::Bilinear}) check_layout(l, i, rng);
  std::printf("polarmap kernels (%s): %s\n", kernel_path(), failures ? "FAILED" : "ok");
  return failures ? 1 : 0;
}
