// SPDX-License-Identifier: LGPL-2.1-or-later
/* The kernels of sweep_kernels.h, written with GCC/Clang vector extensions so that they are
 * vectorised the same way on every target: MVS_LANES floats per vector (4: SSE2 / NEON in the
 * portable build, 8: AVX2 + FMA), set by the including file inside its own namespace. Nothing
 * from the standard library is used here (its inline functions would be compiled with
 * different target flags in the two files).
 *
 * Widths: every row length passed in is a multiple of kPad (8); buffers have kPad floats of
 * slack after each row, which a vector may read or write past a run's end (the next run
 * overwrites those columns, see warp()). */

typedef float vfloat __attribute__((vector_size(4 * MVS_LANES)));
typedef int32_t vint __attribute__((vector_size(4 * MVS_LANES)));

inline vfloat load(const float *p) {
  vfloat v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float *p, vfloat v) { __builtin_memcpy(p, &v, sizeof v); }
inline vfloat splat(float x) { return vfloat{} + x; }
inline vfloat vmax(vfloat a, vfloat b) { return a > b ? a : b; }
inline vfloat vmin(vfloat a, vfloat b) { return a < b ? a : b; }
inline vint lane_index() {
  vint v{};
  for (int i = 0; i < MVS_LANES; ++i) v[i] = i;
  return v;
}

/* terms = ref * bilinear(source) (zncc) or (ref - bilinear(source))^2 (sssd). A run's last
 * vector may pass its end; runs are in column order, so the next run rewrites those columns
 * with its own offset (the buffers and the source window have kPad columns of slack). */
template <bool kSquaredDifference>
inline void warp(const WarpJob &job) {
  for (int i = 0; i < job.rows; ++i) {
    const float *s0 = job.source + size_t(job.row_index[i]) * job.source_stride;
    const float *s1 = s0 + job.source_stride;
    const vfloat wy = splat(job.row_frac[i]);
    const float *ref = job.reference + size_t(i) * job.reference_stride;
    float *out = job.terms + size_t(i) * job.terms_stride;
    for (int r = 0; r < job.run_count; ++r) {
      const ColumnRun run = job.runs[r];
      const float *a = s0 + run.offset; /* column c + run.offset >= 0 */
      const float *b = s1 + run.offset;
      for (int c = run.begin; c < run.end; c += MVS_LANES) {
        const vfloat wx = load(job.col_frac + c);
        const vfloat a0 = load(a + c), a1 = load(a + c + 1), b0 = load(b + c), b1 = load(b + c + 1);
        const vfloat top = a0 + wx * (a1 - a0);
        const vfloat bottom = b0 + wx * (b1 - b0);
        const vfloat v = top + wy * (bottom - top);
        const vfloat rf = load(ref + c);
        if constexpr (kSquaredDifference) {
          const vfloat d = rf - v;
          store(out + c, d * d);
        } else {
          store(out + c, rf * v);
        }
      }
    }
  }
}

inline void warp_product_impl(const WarpJob &job) { warp<false>(job); }
inline void warp_sqdiff_impl(const WarpJob &job) { warp<true>(job); }

/* out[c] = scale * sum_{d < w} in[c + d], c < n (a multiple of kPad), by doubling window sums
 * (w = 9: 3 doublings and 2 accumulations instead of 8 additions per output). `in` holds
 * n + w - 1 values plus kPad of slack; t1, t2 as long. */
inline void row_box(const float *in, int n, int w, float scale, float *out, float *t1, float *t2) {
  const int cols = n + w - 1;
  for (int c = 0; c < n; c += MVS_LANES) store(out + c, vfloat{});
  const float *cur = in;
  float *next = t1;
  int len = 1, off = 0, rem = w;
  while (rem) {
    if (rem & 1) {
      for (int c = 0; c < n; c += MVS_LANES) store(out + c, load(out + c) + load(cur + off + c));
      off += len;
    }
    rem >>= 1;
    if (rem) {
      const int valid = cols - 2 * len + 1;
      for (int c = 0; c < valid; c += MVS_LANES) store(next + c, load(cur + c) + load(cur + len + c));
      cur = next;
      next = next == t1 ? t2 : t1;
      len *= 2;
    }
  }
  const vfloat s = splat(scale);
  for (int c = 0; c < n; c += MVS_LANES) store(out + c, load(out + c) * s);
}

inline void box_sum_impl(const float *terms, size_t terms_stride, int th, int tw, int r, float scale, float *out,
                         float *scratch) {
  const int w = 2 * r + 1, cols = tw + 2 * r;
  const size_t span = size_t(cols + kPad);
  float *colsum = scratch;
  float *t1 = scratch + span, *t2 = scratch + 2 * span;
  for (int c = 0; c < cols; c += MVS_LANES) store(colsum + c, vfloat{});
  for (int i = 0; i < w; ++i) {
    const float *row = terms + size_t(i) * terms_stride;
    for (int c = 0; c < cols; c += MVS_LANES) store(colsum + c, load(colsum + c) + load(row + c));
  }
  for (int o = 0; o < th; ++o) {
    row_box(colsum, tw, w, scale, out + size_t(o) * size_t(tw), t1, t2);
    if (o + 1 < th) {
      const float *add = terms + size_t(o + w) * terms_stride;
      const float *sub = terms + size_t(o) * terms_stride;
      for (int c = 0; c < cols; c += MVS_LANES)
        store(colsum + c, load(colsum + c) + (load(add + c) - load(sub + c)));
    }
  }
}

/* One plane's update of the tracking state (plane_sweep.h): plane - 1 is a local maximum m of
 * the combined score when last > last2 and last >= score; the two highest maxima are kept, and
 * the scores around the highest (read from set `from`, written to the other set). */
inline void track_row(int n, const float *score, const float *kth, float plane, const TrackState &st, size_t row,
                      int from) {
  const int to = 1 - from;
  const vfloat previous_plane = splat(plane - 1.f), none = splat(kNoScore);
  float *best = st.best + row, *second = st.second + row, *last = st.last + row, *last2 = st.last2 + row;
  float *last_kth = st.last_kth + row;
  const float *plane_in = st.best_plane[from] + row, *before_in = st.before[from] + row,
              *after_in = st.after[from] + row, *kth_in = st.best_kth[from] + row;
  float *plane_out = st.best_plane[to] + row, *before_out = st.before[to] + row, *after_out = st.after[to] + row,
        *kth_out = st.best_kth[to] + row;
  for (int c = 0; c < n; c += MVS_LANES) {
    const vfloat s = load(score + c), l1 = load(last + c), l2 = load(last2 + c), b = load(best + c);
    const vfloat lk = load(last_kth + c);
    const vfloat rising = l1 > l2 ? l1 : none;
    const vfloat m = l1 >= s ? rising : none;
    const vint new_best = m > b;
    store(second + c, vmax(load(second + c), vmin(m, b)));
    store(before_out + c, new_best ? l2 : load(before_in + c));
    store(after_out + c, new_best ? s : load(after_in + c));
    store(plane_out + c, new_best ? previous_plane : load(plane_in + c));
    store(kth_out + c, new_best ? lk : load(kth_in + c));
    store(best + c, vmax(b, m));
    store(last2 + c, l1);
    store(last + c, s);
    store(last_kth + c, load(kth + c));
  }
}

inline void combine_track_impl(float *const *views, int m, int k, const int32_t *first, const int32_t *last, int th,
                               int tw, float plane, const TrackState &st, int from, float *const *sorted,
                               float *combined) {
  const vfloat inv_k = splat(1.f / float(k)), none = splat(kNoScore);
  const vint lanes = lane_index();
  for (int o = 0; o < th; ++o) {
    const size_t row = size_t(o) * size_t(tw);
    /* views outside their image at this plane do not count */
    for (int j = 0; j < m; ++j) {
      const float *v = views[j] + row;
      float *d = sorted[j];
      const vint lo = vint{} + first[j * th + o], hi = vint{} + last[j * th + o];
      for (int c = 0; c < tw; c += MVS_LANES) {
        const vint idx = lanes + c;
        store(d + c, (idx >= lo) & (idx <= hi) ? load(v + c) : none);
      }
    }
    /* k bubble passes of a descending sort bring the k best to the front */
    for (int pass = 0; pass < k && pass < m - 1; ++pass)
      for (int j = m - 1; j > pass; --j) {
        float *a = sorted[j - 1], *b = sorted[j];
        for (int c = 0; c < tw; c += MVS_LANES) {
          const vfloat x = load(a + c), y = load(b + c);
          store(a + c, vmax(x, y));
          store(b + c, vmin(x, y));
        }
      }
    /* the mean of the k best; when the k-th has no score it is <= kNoScore / k < kNoneBelow */
    for (int c = 0; c < tw; c += MVS_LANES) {
      vfloat sum = load(sorted[0] + c);
      for (int j = 1; j < k; ++j) sum += load(sorted[j] + c);
      store(combined + c, sum * inv_k);
    }
    track_row(tw, combined, sorted[k - 1], plane, st, row, from);
  }
}

inline void track_end_impl(int n, const TrackState &st, int from) {
  /* one more "plane" that scores nothing closes a maximum at the last plane; `after` =
   * kNoScore marks such a maximum as out of range */
  const int to = 1 - from;
  const vfloat none = splat(kNoScore), minus_one = splat(-1.f);
  for (int c = 0; c < n; c += MVS_LANES) {
    const vfloat l1 = load(st.last + c), l2 = load(st.last2 + c), b = load(st.best + c);
    const vfloat m = l1 > l2 ? l1 : none;
    const vint new_best = m > b;
    store(st.second + c, vmax(load(st.second + c), vmin(m, b)));
    store(st.before[to] + c, new_best ? l2 : load(st.before[from] + c));
    store(st.after[to] + c, new_best ? none : load(st.after[from] + c));
    store(st.best_plane[to] + c, new_best ? minus_one : load(st.best_plane[from] + c));
    store(st.best_kth[to] + c, new_best ? load(st.last_kth + c) : load(st.best_kth[from] + c));
    store(st.best + c, vmax(b, m));
  }
}
