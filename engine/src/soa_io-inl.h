// SPDX-License-Identifier: Apache-2.0
// The planar ↔ SoA copies of the SoA kernel (soa_kernel-inl.h): a sub-block's
// inputs transposed into rows of lanes, with the check for non-finite input,
// and its outputs transposed back, with the telemetry sums. Per Highway
// target (see soa_simd-inl.h).
#if defined(ANC_ENGINE_SOA_IO_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_SOA_IO_INL_H_
#    undef ANC_ENGINE_SOA_IO_INL_H_
#  else
#    define ANC_ENGINE_SOA_IO_INL_H_
#  endif

#  include <cstddef>
#  include <cstdint>

#  include "soa_prepare-inl.h"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace soa {

template <class T, std::size_t CH, bool X>
struct Io : Prep<T, CH, X> {
  using B = Prep<T, CH, X>;
  using B::B;
  using B::c;
  using B::NC;
  using B::P;
  using B::W;

  /// One vector of lanes on AVX-512: W frames at a time by in-register
  /// transposes, in place of W·n element copies.
  static constexpr bool kVectorTranspose = ANC_SOA_TRANSPOSE && CH == 1;

  /// Frames [f0, f0 + W) of `data` (n planar rows from t0, or zeros) into W
  /// rows of dst.
  void load_group(const T* data, std::size_t stride, T* dst, std::size_t t0, std::size_t fg) const noexcept {
#  if ANC_SOA_TRANSPOSE
    if constexpr (kVectorTranspose) {
      V<T> r[hn::MaxLanes(D<T>())];
#    pragma GCC unroll 16
      for (std::size_t k = 0; k < W(); ++k) r[k] = (data && k < c.n) ? vload(data + k * stride + t0 + fg) : vzero<T>();
      transpose(r);
#    pragma GCC unroll 16
      for (std::size_t f = 0; f < W(); ++f) vstore(dst + (fg + f) * W(), r[f]);
    }
#  else
    (void)data, (void)stride, (void)dst, (void)t0, (void)fg;
#  endif
  }
  void store_group(const T* src, T* data, std::size_t stride, std::size_t t0, std::size_t fg) const noexcept {
#  if ANC_SOA_TRANSPOSE
    if constexpr (kVectorTranspose) {
      V<T> r[hn::MaxLanes(D<T>())];
#    pragma GCC unroll 16
      for (std::size_t f = 0; f < W(); ++f) r[f] = vload(src + (fg + f) * W());
      transpose(r);
#    pragma GCC unroll 16
      for (std::size_t k = 0; k < W(); ++k)
        if (k < c.n) store16(data + k * stride + t0 + fg, r[k]);
    }
#  else
    (void)src, (void)data, (void)stride, (void)t0, (void)fg;
#  endif
  }

  /// Transposes the inputs of frames [t0, t0 + nf) into SoA rows; returns a
  /// mask of the frames with a non-finite input (those run in reference order;
  /// per frame, so that the result does not depend on the block split).
  std::uint64_t load_inputs(const BlockIo<T>& io, std::size_t t0, std::size_t nf) noexcept {
    std::size_t f0 = 0;  // frames [0, f0) copied by whole transposed groups
    if constexpr (kVectorTranspose) {
      for (; f0 + W() <= nf; f0 += W()) {
        load_group(io.x.data, io.x.stride, c.xin, t0, f0);
        load_group(io.d.data, io.d.stride, c.din, t0, f0);
        if (c.separate_slow) {
          const PlanarView<const T>& sv = io.slow.data ? io.slow : io.x;
          load_group(sv.data, sv.stride, c.sin, t0, f0);
        }
      }
    }
    for (std::size_t k = 0; k < c.n; ++k) {
      const T* xp = io.x.data + k * io.x.stride + t0;
      for (std::size_t f = f0; f < nf; ++f) c.xin[f * P() + k] = xp[f];
      if (io.d.data) {
        const T* dp = io.d.data + k * io.d.stride + t0;
        for (std::size_t f = f0; f < nf; ++f) c.din[f * P() + k] = dp[f];
      } else {
        for (std::size_t f = f0; f < nf; ++f) c.din[f * P() + k] = T{};
      }
      if (c.separate_slow) {  // as the reference: no slow input = x
        const T* sp = io.slow.data ? io.slow.data + k * io.slow.stride + t0 : xp;
        for (std::size_t f = f0; f < nf; ++f) c.sin[f * P() + k] = sp[f];
      }
    }
    return nonfinite_frames(nf);
  }
  /// Inf·0 and NaN·0 are NaN: one probe vector per frame, and a quick probe
  /// of the whole sub-block first (the common case: all finite), with
  /// independent accumulators for x, d and slow.
  std::uint64_t nonfinite_frames(std::size_t nf) const noexcept {
    const V<T> zero = vzero<T>();
    V<T> ax = zero, ad = zero, as = zero;
    for (std::size_t i = 0; i < nf * NC(); ++i) {
      ax = hn::Add(ax, hn::Mul(vload(c.xin + i * W()), zero));
      ad = hn::Add(ad, hn::Mul(vload(c.din + i * W()), zero));
    }
    if (c.separate_slow)
      for (std::size_t i = 0; i < nf * NC(); ++i) as = hn::Add(as, hn::Mul(vload(c.sin + i * W()), zero));
    if (!any_nonzero<T>(hn::Add(hn::Add(ax, ad), as))) return 0;
    std::uint64_t mask = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      V<T> probe = zero;
      for (std::size_t q = 0; q < NC(); ++q) {
        const std::size_t i = f * NC() + q;
        probe = hn::Add(probe, hn::Mul(vload(c.xin + i * W()), zero));
        probe = hn::Add(probe, hn::Mul(vload(c.din + i * W()), zero));
        if (c.separate_slow) probe = hn::Add(probe, hn::Mul(vload(c.sin + i * W()), zero));
      }
      if (any_nonzero<T>(probe)) mask |= std::uint64_t{1} << f;
    }
    return mask;
  }

  /// Transposed back W frames at a time and stored in 16-byte pieces where
  /// the target transposes in registers, else element by element.
  void store_outputs(const BlockIo<T>& io, std::size_t t0, std::size_t nf) noexcept {
    std::size_t f0 = 0;
    if constexpr (kVectorTranspose) {
      for (; f0 + W() <= nf; f0 += W()) {
        if (io.e.data) store_group(c.eout, io.e.data, io.e.stride, t0, f0);
        if (io.y.data) store_group(c.yout, io.y.data, io.y.stride, t0, f0);
      }
    }
    for (std::size_t k = 0; k < c.n; ++k) {
      if (io.e.data) {
        T* ep = io.e.data + k * io.e.stride + t0;
        for (std::size_t f = f0; f < nf; ++f) ep[f] = c.eout[f * P() + k];
      }
      if (io.y.data) {
        T* yp = io.y.data + k * io.y.stride + t0;
        for (std::size_t f = f0; f < nf; ++f) yp[f] = c.yout[f * P() + k];
      }
      if (c.telemetry) {
        double ae = 0.0, ad = 0.0;
        for (std::size_t f = 0; f < nf; ++f) {
          const double e = static_cast<double>(c.eout[f * P() + k]);
          const double d = static_cast<double>(c.din[f * P() + k]);
          ae += e * e;
          ad += d * d;
        }
        c.acc_e[k] += ae;
        c.acc_d[k] += ad;
      }
    }
  }
};

}  // namespace soa
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_SOA_IO_INL_H_
