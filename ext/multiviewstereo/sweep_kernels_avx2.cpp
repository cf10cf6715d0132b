// SPDX-License-Identifier: LGPL-2.1-or-later
/* The same sweep kernels compiled with -mavx2 -mfma (meson adds the flags to this file only);
 * plane_sweep.cpp calls them only when the CPU reports AVX2 and FMA. */
#include "sweep_kernels.h"

#if MULTIVIEWSTEREO_HAVE_AVX2
namespace multiviewstereo {
namespace avx2_impl {
#define MVS_LANES 8
#include "sweep_kernels_impl.h"
#undef MVS_LANES
}  // namespace avx2_impl

const KernelTable &avx2_kernels() {
  static const KernelTable table{"avx2", avx2_impl::warp_product_impl, avx2_impl::warp_sqdiff_impl,
                                 avx2_impl::box_sum_impl, avx2_impl::combine_track_impl,
                                 avx2_impl::track_end_impl};
  return table;
}

}  // namespace multiviewstereo
#endif
