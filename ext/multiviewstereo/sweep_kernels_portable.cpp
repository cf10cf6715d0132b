// SPDX-License-Identifier: LGPL-2.1-or-later
/* The sweep kernels compiled for the baseline target (SSE2 on x86-64, NEON on aarch64). */
#include "sweep_kernels.h"

namespace multiviewstereo {
namespace portable_impl {
#define MVS_LANES 4
#include "sweep_kernels_impl.h"
#undef MVS_LANES
}  // namespace portable_impl

const KernelTable &portable_kernels() {
  static const KernelTable table{
#if defined(__aarch64__) || defined(__ARM_NEON)
      "neon",
#elif defined(__x86_64__)
      "sse2",
#else
      "portable",
#endif
      portable_impl::warp_product_impl, portable_impl::warp_sqdiff_impl, portable_impl::box_sum_impl,
      portable_impl::combine_track_impl, portable_impl::track_end_impl};
  return table;
}

}  // namespace multiviewstereo
