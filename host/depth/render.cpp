#include "host/depth/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/core/hal/intrin.hpp>
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif
#include <opencv2/imgproc.hpp>

namespace sp::depth {

// How the render is organised (docs/depth.md, "Rendering the live depth image"). Each step is
// cut into kChunks pieces for cv::parallel_for_, i.e. OpenCV's two-thread pool. More pieces than
// threads on purpose: on a busy machine the pool's second thread may start late, and the
// calling thread then takes the pieces it has not (with two fixed halves it waited instead).
//  1. transform and project: the points of the chosen keyframes, cut into kChunks runs, become
//     (row, column, z) cells, sorted by the band of up-scaled rows they fall into; no buffer is
//     written yet;
//  2. min-z scatter: per band, the band's cells of every run into the one buffer (disjoint rows,
//     so no races; the minimum does not depend on the order). Writing the buffer straight from
//     step 1 made its cache misses half of the projection's time; here they are prefetched;
//  3. hole fill and area average in one pass over the up-scaled rows, per band of output rows:
//     each row's horizontal minima over the kernel's span widths are formed once (rows of
//     an ellipse are centred spans, so a 9x6 erosion is 6 vector minima of precomputed rows
//     instead of 42 taps) and the filled rows are averaged at once, without a filled buffer;
//  4. the normalised Gaussian on the live-size image (its two blurs in parallel).
// Rows nothing was projected into are known from per-row flags and skipped throughout, and the
// buffer is cleared by step 3 as it goes, so each render starts from an empty buffer for free.

namespace {

constexpr std::uint16_t kEmpty = 65535;  // the buffers' "nothing projected" (and erosion border)
constexpr std::size_t kMaxSpans = 16;     // kernel rows of the span-based hole fill (taller: OpenCV's)

// The hole fill is a few kinds of vector operation on up-scaled rows, ~11 per pixel; they are
// most of its time. SSE2 (the build's baseline) has no unsigned 16-bit minimum, so where the CPU
// has AVX2 (native, 16 lanes) these run in an AVX2 version chosen at run time.
#if defined(__GNUC__) && defined(__x86_64__)
#define SP_RENDER_AVX2 1
__attribute__((target("avx2"))) void min2_avx2(const std::uint16_t* a, const std::uint16_t* b, std::uint16_t* o,
                                               int n) {
  int x = 0;
  for (; x + 16 <= n; x += 16)
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + x),
                        _mm256_min_epu16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + x)),
                                         _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + x))));
  for (; x < n; ++x) o[x] = std::min(a[x], b[x]);
}

__attribute__((target("avx2"))) void min3_avx2(const std::uint16_t* a, const std::uint16_t* b,
                                               const std::uint16_t* c, std::uint16_t* o, int n) {
  int x = 0;
  for (; x + 16 <= n; x += 16)
    _mm256_storeu_si256(
        reinterpret_cast<__m256i*>(o + x),
        _mm256_min_epu16(_mm256_min_epu16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + x)),
                                          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + x))),
                         _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + x))));
  for (; x < n; ++x) o[x] = std::min(std::min(a[x], b[x]), c[x]);
}

// o = minimum over the rows src[0..n_src) where m is empty (or m is null), else m: one filled
// row of the hole fill in a single pass.
__attribute__((target("avx2"))) void erode_row_avx2(const std::uint16_t* const* src, int n_src,
                                                    const std::uint16_t* m, std::uint16_t* o, int n) {
  int x = 0;
  const __m256i empty = _mm256_set1_epi16(static_cast<short>(kEmpty));
  for (; x + 16 <= n; x += 16) {
    __m256i e = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src[0] + x));
    for (int i = 1; i < n_src; ++i)
      e = _mm256_min_epu16(e, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src[i] + x)));
    if (m) {
      const __m256i vm = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(m + x));
      e = _mm256_blendv_epi8(vm, e, _mm256_cmpeq_epi16(vm, empty));
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + x), e);
  }
  for (; x < n; ++x) {
    std::uint16_t e = src[0][x];
    for (int i = 1; i < n_src; ++i) e = std::min(e, src[i][x]);
    o[x] = m && m[x] != kEmpty ? m[x] : e;
  }
}

bool have_avx2() {
  static const bool v = [] {
    __builtin_cpu_init();  // may run before libgcc's own initialisation otherwise
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return v;
}
#endif

void min2(const std::uint16_t* a, const std::uint16_t* b, std::uint16_t* o, int n) {
#ifdef SP_RENDER_AVX2
  if (have_avx2()) return min2_avx2(a, b, o, n);
#endif
  int x = 0;
#if CV_SIMD128
  for (; x + 8 <= n; x += 8) cv::v_store(o + x, cv::v_min(cv::v_load(a + x), cv::v_load(b + x)));
#endif
  for (; x < n; ++x) o[x] = std::min(a[x], b[x]);
}

void min3(const std::uint16_t* a, const std::uint16_t* b, const std::uint16_t* c, std::uint16_t* o, int n) {
#ifdef SP_RENDER_AVX2
  if (have_avx2()) return min3_avx2(a, b, c, o, n);
#endif
  int x = 0;
#if CV_SIMD128
  for (; x + 8 <= n; x += 8)
    cv::v_store(o + x, cv::v_min(cv::v_min(cv::v_load(a + x), cv::v_load(b + x)), cv::v_load(c + x)));
#endif
  for (; x < n; ++x) o[x] = std::min(std::min(a[x], b[x]), c[x]);
}

void erode_row(const std::uint16_t* const* src, int n_src, const std::uint16_t* m, std::uint16_t* o, int n) {
#ifdef SP_RENDER_AVX2
  if (have_avx2()) return erode_row_avx2(src, n_src, m, o, n);
#endif
  int x = 0;
#if CV_SIMD128
  const cv::v_uint16x8 empty = cv::v_setall_u16(kEmpty);
  for (; x + 8 <= n; x += 8) {
    cv::v_uint16x8 e = cv::v_load(src[0] + x);
    for (int i = 1; i < n_src; ++i) e = cv::v_min(e, cv::v_load(src[i] + x));
    if (m) {
      const cv::v_uint16x8 vm = cv::v_load(m + x);
      e = cv::v_select(vm == empty, e, vm);
    }
    cv::v_store(o + x, e);
  }
#endif
  for (; x < n; ++x) {
    std::uint16_t e = src[0][x];
    for (int i = 1; i < n_src; ++i) e = std::min(e, src[i][x]);
    o[x] = m && m[x] != kEmpty ? m[x] : e;
  }
}

void prefetch_for_write(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p, 1);
#else
  (void)p;
#endif
}

// The area average of one output row for 3x3 blocks (the default upscale), eight blocks at a
// time: the block minimum, the count and the sum of the block's values within the tolerance.
// float(v) <= lim is v <= floor(lim) for integer v, so the comparison is integral and exact; the
// sums are exact integers (< 2^24) in either form, and the final 1e-3 * sum / n is the same
// float operations as the scalar loop's. Returns the first block not done.
int average_row_3x3(const std::uint16_t* f0, const std::uint16_t* f1, const std::uint16_t* f2, int w, float tol,
                    float* o, float* valid) {
  int x = 0;
#if CV_SIMD128
  const cv::v_float32x4 one_tol = cv::v_setall_f32(1.0f + tol), milli = cv::v_setall_f32(1e-3f);
  const cv::v_float32x4 zero = cv::v_setall_f32(0.0f), one = cv::v_setall_f32(1.0f);
  const cv::v_float32x4 empty_f = cv::v_setall_f32(static_cast<float>(kEmpty));
  for (; x + 8 <= w; x += 8) {
    cv::v_uint16x8 v[9];
    cv::v_load_deinterleave(f0 + 3 * x, v[0], v[1], v[2]);
    cv::v_load_deinterleave(f1 + 3 * x, v[3], v[4], v[5]);
    cv::v_load_deinterleave(f2 + 3 * x, v[6], v[7], v[8]);
    cv::v_uint16x8 zmin = v[0];
    for (int i = 1; i < 9; ++i) zmin = cv::v_min(zmin, v[i]);
    cv::v_uint32x4 zl, zh;
    cv::v_expand(zmin, zl, zh);
    const cv::v_float32x4 zlf = cv::v_cvt_f32(cv::v_reinterpret_as_s32(zl));
    const cv::v_float32x4 zhf = cv::v_cvt_f32(cv::v_reinterpret_as_s32(zh));
    // Saturating pack: a limit at or above 65535 admits every value, as the float test does.
    const cv::v_uint16x8 lim = cv::v_pack_u(cv::v_floor(zlf * one_tol), cv::v_floor(zhf * one_tol));
    cv::v_uint16x8 n = cv::v_setzero_u16();
    cv::v_uint32x4 sl = cv::v_setzero_u32(), sh = cv::v_setzero_u32();
    for (int i = 0; i < 9; ++i) {
      const cv::v_uint16x8 in = v[i] <= lim;
      n = cv::v_sub_wrap(n, in);  // in is all ones (-1) where taken
      cv::v_uint32x4 a, b;
      cv::v_expand(v[i] & in, a, b);
      sl += a;
      sh += b;
    }
    cv::v_uint32x4 nl, nh;
    cv::v_expand(n, nl, nh);
    auto to_f = [](const cv::v_uint32x4& a) { return cv::v_cvt_f32(cv::v_reinterpret_as_s32(a)); };
    cv::v_float32x4 ol = (milli * to_f(sl)) / to_f(nl);
    cv::v_float32x4 oh = (milli * to_f(sh)) / to_f(nh);
    ol = cv::v_select(zlf == empty_f, zero, ol);
    oh = cv::v_select(zhf == empty_f, zero, oh);
    cv::v_store(o + x, ol);
    cv::v_store(o + x + 4, oh);
    cv::v_store(valid + x, cv::v_select(ol > zero, one, zero));
    cv::v_store(valid + x + 4, cv::v_select(oh > zero, one, zero));
  }
#else
  (void)f0, (void)f1, (void)f2, (void)w, (void)tol, (void)o, (void)valid;
#endif
  return x;
}

}  // namespace

std::vector<std::size_t> nearest_keyframes(const CloudList& clouds, const Eigen::Isometry3d& T_world_cam, int n,
                                           float lookahead) {
  const Eigen::Vector3d ahead(0, 0, lookahead);
  const Eigen::Vector3d live = T_world_cam * ahead;
  std::vector<std::pair<double, std::size_t>> d;
  d.reserve(clouds.size());
  for (std::size_t i = 0; i < clouds.size(); ++i)
    if (clouds[i]) d.emplace_back((clouds[i]->T_world_cam * ahead - live).squaredNorm(), i);
  const std::size_t k = std::min<std::size_t>(d.size(), static_cast<std::size_t>(std::max(0, n)));
  std::partial_sort(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
  std::vector<std::size_t> out(k);
  for (std::size_t i = 0; i < k; ++i) out[i] = d[i].second;
  return out;
}

void LiveRenderer::project(const CloudList& clouds, const std::vector<std::size_t>& sel,
                           const Eigen::Isometry3d& T_world_cam, const Rectifier& lens, bool want_points, int W,
                           int H) {
  struct Pose {
    float r[9], t[3];
  };
  const Eigen::Isometry3d T_cam_world = T_world_cam.inverse();
  std::vector<Pose> poses(sel.size());
  std::size_t total = 0;
  for (std::size_t n = 0; n < sel.size(); ++n) {
    const Eigen::Isometry3f T = (T_cam_world * clouds[sel[n]]->T_world_cam).cast<float>();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) poses[n].r[3 * r + c] = T.linear()(r, c);
      poses[n].t[r] = T.translation()(r);
    }
    total += clouds[sel[n]]->p_cam.size();
  }
  const DistortedProjection proj = lens.projection();
  const float fs = static_cast<float>(std::max(1, p_.upscale));
  const float min_z = p_.min_z, max_z = std::min(p_.max_z, 65.0f);
  const float u_max = static_cast<float>(W) - 0.5f, v_max = static_cast<float>(H) - 0.5f;

  const int s = std::max(1, p_.upscale), h = H / s;
  band_of_row_.resize(static_cast<std::size_t>(H));
  for (int b = 0; b < kChunks; ++b)  // the bands of step 3 (whole output rows), in up-scaled rows
    for (int Y = b * h / kChunks * s; Y < (b + 1) * h / kChunks * s; ++Y)
      band_of_row_[static_cast<std::size_t>(Y)] = static_cast<std::uint8_t>(b);
  const std::uint8_t* band_of = band_of_row_.data();

  // Step 1.
  cv::parallel_for_(cv::Range(0, kChunks), [&](const cv::Range& range) {
    for (int j = range.start; j < range.end; ++j) {
      Stripe& st = stripes_[j];
      st.p_cam.clear();
      st.idepth_var.clear();
      for (auto& b : st.cells) b.clear();
      // Run j holds the j-th part of the points in keyframe order, so the runs' kept points
      // concatenated are in the order of a single pass.
      const std::size_t begin = total * static_cast<std::size_t>(j) / kChunks;
      const std::size_t end = total * static_cast<std::size_t>(j + 1) / kChunks;
      if (want_points) {
        st.p_cam.reserve(end - begin);
        st.idepth_var.reserve(end - begin);
      }
      std::vector<Cell>* cells = st.cells;
      std::size_t offset = 0;
      for (std::size_t n = 0; n < sel.size(); ++n) {
        const KeyframeCloud& c = *clouds[sel[n]];
        const std::size_t lo = std::max(begin, offset), hi = std::min(end, offset + c.p_cam.size());
        const std::size_t first = lo - offset;
        offset += c.p_cam.size();
        if (lo >= hi) continue;
        const float* R = poses[n].r;
        const float* t = poses[n].t;
        const Eigen::Vector3f* P = c.p_cam.data();
        const float* var = c.idepth_var.data();
        const std::size_t e = first + (hi - lo);
        std::size_t i = first;
#if CV_SIMD128
        // Four points at a time, with the scalar loop's operations in its order per lane
        // (IEEE single precision either way, no fused multiply-add), so the cells and points
        // are the same; the scalar loop below does the rest.
        {
          const cv::v_float32x4 r0 = cv::v_setall_f32(R[0]), r1 = cv::v_setall_f32(R[1]), r2c = cv::v_setall_f32(R[2]);
          const cv::v_float32x4 r3 = cv::v_setall_f32(R[3]), r4 = cv::v_setall_f32(R[4]), r5 = cv::v_setall_f32(R[5]);
          const cv::v_float32x4 r6 = cv::v_setall_f32(R[6]), r7 = cv::v_setall_f32(R[7]), r8 = cv::v_setall_f32(R[8]);
          const cv::v_float32x4 t0 = cv::v_setall_f32(t[0]), t1 = cv::v_setall_f32(t[1]), t2 = cv::v_setall_f32(t[2]);
          const cv::v_float32x4 vmin_z = cv::v_setall_f32(min_z), vmax_z = cv::v_setall_f32(max_z);
          const cv::v_float32x4 eps = cv::v_setall_f32(1e-6f), one = cv::v_setall_f32(1.0f), two = cv::v_setall_f32(2.0f);
          const cv::v_float32x4 half = cv::v_setall_f32(0.5f), mhalf = cv::v_setall_f32(-0.5f), vfs = cv::v_setall_f32(fs);
          const cv::v_float32x4 vu_max = cv::v_setall_f32(u_max), vv_max = cv::v_setall_f32(v_max);
          const cv::v_float32x4 k1 = cv::v_setall_f32(proj.k1), k2 = cv::v_setall_f32(proj.k2);
          const cv::v_float32x4 k3 = cv::v_setall_f32(proj.k3);
          const cv::v_float32x4 p1 = cv::v_setall_f32(proj.p1), p2 = cv::v_setall_f32(proj.p2);
          const cv::v_float32x4 p1x2 = two * p1, p2x2 = two * p2, max_r2v = cv::v_setall_f32(proj.max_r2);
          const cv::v_float32x4 fx = cv::v_setall_f32(proj.fx), fy = cv::v_setall_f32(proj.fy);
          const cv::v_float32x4 cx = cv::v_setall_f32(proj.cx), cy = cv::v_setall_f32(proj.cy);
          const cv::v_float32x4 thousand = cv::v_setall_f32(1000.0f);
          for (; i + 4 <= e; i += 4) {
            cv::v_float32x4 px, py, pz;
            cv::v_load_deinterleave(P[i].data(), px, py, pz);
            const cv::v_float32x4 qz = r6 * px + (r7 * py + r8 * pz) + t2;
            const cv::v_float32x4 in_z = (qz > vmin_z) & (qz < vmax_z);
            if (!cv::v_check_any(in_z)) continue;
            const cv::v_float32x4 qx = r0 * px + (r1 * py + r2c * pz) + t0;
            const cv::v_float32x4 qy = r3 * px + (r4 * py + r5 * pz) + t1;
            const int z_mask = cv::v_signmask(in_z);
            if (want_points) {
              float ax[4], ay[4], az[4];
              cv::v_store(ax, qx);
              cv::v_store(ay, qy);
              cv::v_store(az, qz);
              for (int l = 0; l < 4; ++l)
                if (z_mask & (1 << l)) {
                  st.p_cam.emplace_back(ax[l], ay[l], az[l]);
                  st.idepth_var.push_back(var[i + static_cast<std::size_t>(l)]);
                }
            }
            // DistortedProjection per lane. Its r2 > max_r2 rejection is taken as r2 <= max_r2:
            // they differ only for NaN, which the bounds test below rejects anyway.
            const cv::v_float32x4 iz = one / qz;
            const cv::v_float32x4 x = qx * iz, y = qy * iz;
            const cv::v_float32x4 rr = x * x + y * y;
            const cv::v_float32x4 radial = one + rr * (k1 + rr * (k2 + rr * k3));
            const cv::v_float32x4 xd = x * radial + p1x2 * x * y + p2 * (rr + two * x * x);
            const cv::v_float32x4 yd = y * radial + p1 * (rr + two * y * y) + p2x2 * x * y;
            const cv::v_float32x4 U = (fx * xd + cx + half) * vfs - half;
            const cv::v_float32x4 V = (fy * yd + cy + half) * vfs - half;
            const cv::v_float32x4 ok = in_z & (qz > eps) & (rr <= max_r2v) & (U > mhalf) & (V > mhalf) & (U < vu_max) &
                                       (V < vv_max);
            int mask = cv::v_signmask(ok);
            if (!mask) continue;
            int iu[4], iv[4], iz_mm[4];
            cv::v_store(iu, cv::v_trunc(U + half));
            cv::v_store(iv, cv::v_trunc(V + half));
            cv::v_store(iz_mm, cv::v_trunc(qz * thousand + half));
            for (int l = 0; l < 4; ++l)
              if (mask & (1 << l))
                cells[band_of[iv[l]]].push_back(Cell{static_cast<std::uint16_t>(iv[l]), static_cast<std::uint16_t>(iu[l]),
                                                     static_cast<std::uint16_t>(iz_mm[l])});
          }
        }
#endif
        for (; i < e; ++i) {
          const float px = P[i].x(), py = P[i].y(), pz = P[i].z();
          // R * p + t in Eigen's summation order for a fixed 3x3 product (a0 + (a1 + a2)), so the
          // points are bit-identical to Eigen's; z first, most points that fail fail on z.
          const float qz = R[6] * px + (R[7] * py + R[8] * pz) + t[2];
          if (!(qz > min_z) || !(qz < max_z)) continue;
          const Eigen::Vector3f q(R[0] * px + (R[1] * py + R[2] * pz) + t[0], R[3] * px + (R[4] * py + R[5] * pz) + t[1],
                                  qz);
          if (want_points) {
            st.p_cam.push_back(q);
            st.idepth_var.push_back(var[i]);
          }
          float u, v;
          if (!proj(q, u, v)) continue;
          const float U = (u + 0.5f) * fs - 0.5f, V = (v + 0.5f) * fs - 0.5f;
          if (!(U > -0.5f && V > -0.5f && U < u_max && V < v_max)) continue;
          const int row = static_cast<int>(V + 0.5f);
          cells[band_of[row]].push_back(Cell{static_cast<std::uint16_t>(row),
                                             static_cast<std::uint16_t>(static_cast<int>(U + 0.5f)),
                                             static_cast<std::uint16_t>(qz * 1000.0f + 0.5f)});
        }
      }
    }
  }, kChunks);

  // Step 2.
  if (zbuf_.rows != H || zbuf_.cols != W || zbuf_.type() != CV_16U) {
    zbuf_.create(H, W, CV_16U);
    zbuf_.setTo(kEmpty);
    row_hit_.assign(static_cast<std::size_t>(H), 0);
  }  // else the previous render's fill pass left it empty
  cv::parallel_for_(cv::Range(0, kChunks), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      std::uint16_t* zb = zbuf_.ptr<std::uint16_t>(0);
      std::uint8_t* hit = row_hit_.data();
      for (const Stripe& st : stripes_) {
        const Cell* c = st.cells[b].data();
        const std::size_t n = st.cells[b].size();
        constexpr std::size_t kAhead = 16;
        for (std::size_t k = 0; k < n; ++k) {
          if (k + kAhead < n)
            prefetch_for_write(zb + static_cast<std::size_t>(c[k + kAhead].row) * static_cast<std::size_t>(W) +
                               c[k + kAhead].col);
          std::uint16_t& z = zb[static_cast<std::size_t>(c[k].row) * static_cast<std::size_t>(W) + c[k].col];
          if (c[k].z < z) z = c[k].z;
          hit[c[k].row] = 1;
        }
      }
    }
  }, kChunks);
}

// Step 3 for the output rows of one band: hole fill with `spans`, then either the
// area average into out.depth_m (+ the validity mask valid_) or, for write_full, the filled rows
// into full_.
void LiveRenderer::fill_and_average(int band, const std::vector<Span>& spans, int r_max, int W, int H, int w,
                                    bool write_full, LiveDepth& out) {
  const int s = std::max(1, p_.upscale);
  const int h = H / s;
  const int y0 = band * h / kChunks, y1 = (band + 1) * h / kChunks;
  const int P = r_max;  // padding of the ring rows, so the horizontal minima need no bounds checks
  const int Wp = W + 2 * P;
  int dy_min = 0, dy_max = 0;
  for (const Span& sp : spans) {
    dy_min = std::min(dy_min, sp.dy);
    dy_max = std::max(dy_max, sp.dy);
  }
  const int slots = dy_max - dy_min + 1;
  // The up-scaled rows only this band reads (the others read up to dy_max below and -dy_min
  // above their own rows).
  const int own_lo = band == 0 ? 0 : y0 * s + dy_max, own_hi = band == kChunks - 1 ? H : y1 * s + dy_min;
  // Layout: `slots` ring entries of P + 1 rows each (the buffer row, then its minima over
  // half-widths 1..P), then s filled rows.
  std::vector<std::uint16_t>& ring = ring_[band];
  const std::size_t row_len = static_cast<std::size_t>(Wp), slot_rows = static_cast<std::size_t>(P + 1);
  const std::size_t ring_len = static_cast<std::size_t>(slots) * slot_rows * row_len;
  const std::size_t need = ring_len + static_cast<std::size_t>(s) * static_cast<std::size_t>(W);
  if (ring.size() != need) ring.assign(need, kEmpty);  // the padding is written only here
  auto hmin = [&](int slot, int r) {
    return ring.data() + (static_cast<std::size_t>(slot) * slot_rows + static_cast<std::size_t>(r)) * row_len + P;
  };
  std::uint16_t* filled = ring.data() + ring_len;
  std::vector<char> slot_empty(static_cast<std::size_t>(slots), 1);
  auto slot_of = [slots](int Y) { return Y % slots; };

  auto load = [&](int Y) {
    const int slot = slot_of(Y);
    std::uint16_t* m = hmin(slot, 0);
    slot_empty[static_cast<std::size_t>(slot)] = !row_hit_[static_cast<std::size_t>(Y)];
    if (!row_hit_[static_cast<std::size_t>(Y)]) return;
    std::memcpy(m, zbuf_.ptr<std::uint16_t>(Y), static_cast<std::size_t>(W) * sizeof(std::uint16_t));
    // This pass is the buffer's last reader: clear the row while it is in the cache, so the
    // next render starts from an empty buffer without a pass of its own. Rows other bands
    // read too are left to clear_rows() after all bands.
    if (Y >= own_lo && Y < own_hi) clear_rows(Y, Y + 1, W);
    // Minimum over x-r .. x+r for r = 1..P, each from the previous one, on the columns the
    // next ones still need.
    if (P >= 1) min3(m - P, m - P + 1, m - P + 2, hmin(slot, 1) - (P - 1), W + 2 * (P - 1));
    for (int r = 2; r <= P; ++r) {
      const std::uint16_t* prev = hmin(slot, r - 1);
      min2(prev - (P - r) - 1, prev - (P - r) + 1, hmin(slot, r) - (P - r), W + 2 * (P - r));
    }
  };

  int loaded = y0 * s + dy_min - 1;  // last row loaded into the ring
  const float tol = p_.edge_tol_rel;
  for (int y = y0; y < y1; ++y) {
    bool any = false;
    for (int k = 0; k < s; ++k) {
      const int Y = y * s + k;
      while (loaded < std::min(H - 1, Y + dy_max)) {
        ++loaded;
        if (loaded >= 0) load(loaded);
      }
      std::uint16_t* f = filled + static_cast<std::size_t>(k) * static_cast<std::size_t>(W);
      // The erosion: minimum over the kernel's spans; rows outside the image and empty rows
      // are all kEmpty and change nothing.
      const std::uint16_t* src[kMaxSpans];
      int n_src = 0;
      for (const Span& sp : spans) {
        const int Yi = Y + sp.dy;
        if (Yi < 0 || Yi >= H || slot_empty[static_cast<std::size_t>(slot_of(Yi))]) continue;
        src[n_src++] = hmin(slot_of(Yi), sp.r);
      }
      if (n_src == 0) {
        std::fill_n(f, W, kEmpty);
      } else {
        any = true;
        const bool has_m = !slot_empty[static_cast<std::size_t>(slot_of(Y))];
        erode_row(src, n_src, has_m ? hmin(slot_of(Y), 0) : nullptr, f, W);
      }
      if (write_full) std::memcpy(full_.ptr<std::uint16_t>(Y), f, static_cast<std::size_t>(W) * sizeof(std::uint16_t));
    }
    if (write_full) continue;
    float* o = out.depth_m.ptr<float>(y);
    float* m = valid_.ptr<float>(y);
    if (!any) {
      std::fill_n(o, w, 0.0f);
      std::fill_n(m, w, 0.0f);
      continue;
    }
    // Area average over each s x s block, of the block's nearest surface only.
    const int x_done = s == 3 && tol >= 0.0f ? average_row_3x3(filled, filled + W, filled + 2 * W, w, tol, o, m) : 0;
    for (int x = x_done; x < w; ++x) {
      unsigned zmin = kEmpty;
      for (int k = 0; k < s; ++k) {
        const std::uint16_t* r = filled + static_cast<std::size_t>(k) * static_cast<std::size_t>(W) + x * s;
        for (int dx = 0; dx < s; ++dx) zmin = std::min<unsigned>(zmin, r[dx]);
      }
      if (zmin == kEmpty) {
        o[x] = 0.0f;
        m[x] = 0.0f;
        continue;
      }
      const float lim = static_cast<float>(zmin) * (1.0f + tol);
      float sum = 0.0f;
      int n = 0;
      for (int k = 0; k < s; ++k) {
        const std::uint16_t* r = filled + static_cast<std::size_t>(k) * static_cast<std::size_t>(W) + x * s;
        for (int dx = 0; dx < s; ++dx)
          if (static_cast<float>(r[dx]) <= lim) {
            sum += r[dx];
            ++n;
          }
      }
      o[x] = 1e-3f * sum / static_cast<float>(n);
      m[x] = o[x] > 0.0f ? 1.0f : 0.0f;
    }
  }
}

void LiveRenderer::clear_rows(int Y0, int Y1, int W) {
  for (int Y = std::max(0, Y0); Y < std::min(Y1, zbuf_.rows); ++Y)
    if (row_hit_[static_cast<std::size_t>(Y)]) {
      std::fill_n(zbuf_.ptr<std::uint16_t>(Y), W, kEmpty);
      row_hit_[static_cast<std::size_t>(Y)] = 0;
    }
}

void LiveRenderer::render(const CloudList& clouds, const Eigen::Isometry3d& T_world_cam, const Rectifier& lens,
                          bool want_points, LiveDepth& out) {
  const int w = lens.lens().width, h = lens.lens().height;
  const int s = std::max(1, p_.upscale);
  const int W = w * s, H = h * s;
  CV_Assert(W <= 65535 && H <= 65535);  // Cell holds 16-bit rows and columns
  out.p_cam.clear();
  out.idepth_var.clear();
  out.keyframe_ids.clear();
  out.points_projected = 0;

  // Listing 5.2: keyframe points into the live camera, z range; Listing 5.3: min-z projection.
  const auto sel = nearest_keyframes(clouds, T_world_cam, p_.nearest_keyframes, p_.kf_distance_lookahead);
  for (std::size_t k : sel) out.keyframe_ids.push_back(clouds[k]->keyframe_id);
  project(clouds, sel, T_world_cam, lens, want_points, W, H);
  for (const Stripe& st : stripes_)
    for (const auto& b : st.cells) out.points_projected += b.size();
  if (want_points) {
    // Run 0's points become the output by a swap (the caller's old buffers become the run's
    // scratch), the others' are appended.
    std::swap(out.p_cam, stripes_[0].p_cam);
    std::swap(out.idepth_var, stripes_[0].idepth_var);
    for (int j = 1; j < kChunks; ++j) {
      out.p_cam.insert(out.p_cam.end(), stripes_[j].p_cam.begin(), stripes_[j].p_cam.end());
      out.idepth_var.insert(out.idepth_var.end(), stripes_[j].idepth_var.begin(), stripes_[j].idepth_var.end());
    }
  }

  // Hole fill: erosion (a min filter; "empty" is the largest value, also beyond the border)
  // written only where nothing was projected.
  const bool erode = p_.erode_w > 0 && p_.erode_h > 0;
  if (erode && (kernel_w_ != p_.erode_w || kernel_h_ != p_.erode_h)) {
    kernel_ = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(p_.erode_w, p_.erode_h));
    kernel_w_ = p_.erode_w;
    kernel_h_ = p_.erode_h;
    spans_.clear();
    spans_ok_ = true;
    span_r_max_ = 0;
    const int ax = p_.erode_w / 2, ay = p_.erode_h / 2;  // cv::erode's default anchor
    for (int ky = 0; ky < kernel_.rows; ++ky) {
      const std::uint8_t* row = kernel_.ptr<std::uint8_t>(ky);
      int lo = -1, hi = -1;
      for (int kx = 0; kx < kernel_.cols; ++kx)
        if (row[kx]) {
          if (lo < 0) lo = kx;
          hi = kx;
        }
      if (lo < 0) continue;
      for (int kx = lo; kx <= hi; ++kx) spans_ok_ = spans_ok_ && row[kx] != 0;
      spans_ok_ = spans_ok_ && ax - lo == hi - ax;
      spans_.push_back({ky - ay, ax - lo});
      span_r_max_ = std::max(span_r_max_, ax - lo);
    }
    spans_ok_ = spans_ok_ && spans_.size() <= kMaxSpans;
  }
  // Without a kernel (or with OpenCV's erosion done first) the pass below runs with the
  // identity kernel, a single span of half-width 0.
  static const std::vector<Span> kIdentity{Span{0, 0}};
  const bool spans_fill = erode && spans_ok_;
  if (erode && !spans_ok_) {
    // A kernel that is not a stack of centred spans (an ellipse of even width): erode with
    // OpenCV as a whole buffer, then average as if there were no kernel. The erosion writes
    // into rows nothing was projected into, so every row counts as written (and is cleared).
    cv::erode(zbuf_, eroded_, kernel_, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(kEmpty));
    cv::Mat empty = zbuf_ == kEmpty;
    eroded_.copyTo(zbuf_, empty);
    std::fill(row_hit_.begin(), row_hit_.end(), 1);
  }

  out.depth_m.create(h, w, CV_32F);
  valid_.create(h, w, CV_32F);
  if (p_.thesis_exact) full_.create(H, W, CV_16U);
  cv::parallel_for_(cv::Range(0, kChunks), [&](const cv::Range& range) {
    for (int j = range.start; j < range.end; ++j)
      fill_and_average(j, spans_fill ? spans_ : kIdentity, spans_fill ? span_r_max_ : 0, W, H, w, p_.thesis_exact, out);
  }, kChunks);
  clear_rows(0, H, W);  // the rows shared by two bands (the flags make this a scan of H bytes)

  if (p_.thesis_exact) {
    // As the thesis: empty is 0 and takes part in the area average and the blur.
    cv::Mat zero_filled;
    full_.copyTo(zero_filled);
    zero_filled.setTo(0, full_ == kEmpty);
    zero_filled.convertTo(small_, CV_32F, 1e-3);
    cv::resize(small_, out.depth_m, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    if (p_.blur_size > 1) cv::GaussianBlur(out.depth_m, out.depth_m, cv::Size(p_.blur_size, p_.blur_size), p_.blur_sigma);
    return;
  }

  // Gaussian normalised over valid pixels; where it would move a depth by more than edge_tol_rel
  // (a step edge in the window) the unblurred value is kept.
  if (p_.blur_size > 1) {
    const float tol = p_.edge_tol_rel;
    // The two blurs are independent: one per thread.
    const cv::Size ks(p_.blur_size, p_.blur_size);
    cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& range) {
      for (int j = range.start; j < range.end; ++j)
        cv::GaussianBlur(j == 0 ? out.depth_m : valid_, j == 0 ? blur_v_ : blur_m_, ks, p_.blur_sigma);
    }, 2);
    for (int y = 0; y < h; ++y) {
      float* o = out.depth_m.ptr<float>(y);
      const float* bv = blur_v_.ptr<float>(y);
      const float* bm = blur_m_.ptr<float>(y);
      int x = 0;
#if CV_SIMD128
      // Four at a time with the scalar test's operations; a lane the test skips may divide by
      // zero, and its result is not taken.
      const cv::v_float32x4 zero = cv::v_setzero_f32(), eps = cv::v_setall_f32(1e-6f), vtol = cv::v_setall_f32(tol);
      for (; x + 4 <= w; x += 4) {
        const cv::v_float32x4 vo = cv::v_load(o + x), vm = cv::v_load(bm + x);
        const cv::v_float32x4 b = cv::v_load(bv + x) / vm;
        const cv::v_float32x4 take = (vo > zero) & (vm > eps) & (cv::v_abs(b - vo) <= vtol * vo);
        cv::v_store(o + x, cv::v_select(take, b, vo));
      }
#endif
      for (; x < w; ++x) {
        if (!(o[x] > 0.0f) || !(bm[x] > 1e-6f)) continue;
        const float b = bv[x] / bm[x];
        if (std::abs(b - o[x]) <= tol * o[x]) o[x] = b;
      }
    }
  }
}

}  // namespace sp::depth
