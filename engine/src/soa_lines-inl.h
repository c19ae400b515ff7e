// SPDX-License-Identifier: Apache-2.0
// The SoA kernel's view of the core (soa_kernel-inl.h): the row stride, the
// delay lines, the regressors and the dot products over them. Per Highway
// target (see soa_simd-inl.h).
//
// Template parameters of every layer of the kernel: T the sample type; CH > 0
// the lanes are exactly CH vectors (a compile-time row stride, no chunk
// loops: the common small networks), CH = 0 any lane count; X the exact
// variant (every per-node sum in the reference path's order, products
// rounded before they are added) or the fast one (partial sums and MulAdd).
#if defined(ANC_ENGINE_SOA_LINES_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_SOA_LINES_INL_H_
#    undef ANC_ENGINE_SOA_LINES_INL_H_
#  else
#    define ANC_ENGINE_SOA_LINES_INL_H_
#  endif

#  include <cstddef>

#  include "soa_core.hpp"
#  include "soa_simd-inl.h"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace soa {

template <class T, std::size_t CH, bool X>
struct Lines {
  SoaCore<T>& c;
  BlockSched<T>& sc;
  const std::size_t lanes_;  // c.lanes
  bool redo_ = false;        // set when a frame reset a lane or sanitized an input

  Lines(SoaCore<T>& core, BlockSched<T>& sched) noexcept : c(core), sc(sched), lanes_(core.lanes) {}

  /// Lanes per vector: a constant on fixed-width targets.
  static HWY_INLINE std::size_t W() noexcept {
#  if HWY_HAVE_SCALABLE
    return hn::Lanes(D<T>());
#  else
    return hn::MaxLanes(D<T>());
#  endif
  }
  /// Lanes (the row stride) and vectors per row.
  HWY_INLINE std::size_t P() const noexcept {
    if constexpr (CH != 0) {
      return CH * W();
    } else {
      return lanes_;
    }
  }
  HWY_INLINE std::size_t NC() const noexcept {
    if constexpr (CH != 0) {
      return CH;
    } else {
      return lanes_ / W();
    }
  }

  // --- delay lines (all lanes share the write position) ---------------------
  T* slot(const SoaLine<T>& L, std::size_t j) const noexcept { return L.buf + (L.pos + j) * P(); }
  static void advance(SoaLine<T>& L) noexcept { L.pos = (L.pos == 0 ? L.cap : L.pos) - 1; }
  void put(SoaLine<T>& L, std::size_t q, V<T> v) const noexcept {
    T* p = L.buf + L.pos * P() + q * W();
    vstore(p, v);
    vstore(p + L.cap * P(), v);
  }
  void put_lane(SoaLine<T>& L, std::size_t k, T v) const noexcept {
    T* p = L.buf + L.pos * P() + k;
    p[0] = v;
    p[L.cap * P()] = v;
  }

  /// Σ_j a[j·P()]·b[j·P()] over vectors (a, b already offset to a chunk).
  /// Exact: one accumulator, j ascending (the reference order). Fast: 8
  /// partial sums, which cuts the dependency chain of the per-sample dot
  /// products (y, plant, NLMS powers) several-fold.
  V<T> dotv(const T* a, const T* b, std::size_t len) const noexcept {
    const std::size_t p = P();
    if constexpr (X) {
      V<T> acc = vzero<T>();
      for (std::size_t j = 0; j < len; ++j) acc = madd<X>(vload(a + j * p), vload(b + j * p), acc);
      return acc;
    } else {
      V<T> a0 = vzero<T>(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
      std::size_t j = 0;
      for (; j + 8 <= len; j += 8, a += 8 * p, b += 8 * p) {
        a0 = hn::MulAdd(vload(a), vload(b), a0);
        a1 = hn::MulAdd(vload(a + p), vload(b + p), a1);
        a2 = hn::MulAdd(vload(a + 2 * p), vload(b + 2 * p), a2);
        a3 = hn::MulAdd(vload(a + 3 * p), vload(b + 3 * p), a3);
        a4 = hn::MulAdd(vload(a + 4 * p), vload(b + 4 * p), a4);
        a5 = hn::MulAdd(vload(a + 5 * p), vload(b + 5 * p), a5);
        a6 = hn::MulAdd(vload(a + 6 * p), vload(b + 6 * p), a6);
        a7 = hn::MulAdd(vload(a + 7 * p), vload(b + 7 * p), a7);
      }
      for (; j + 2 <= len; j += 2, a += 2 * p, b += 2 * p) {
        a0 = hn::MulAdd(vload(a), vload(b), a0);
        a1 = hn::MulAdd(vload(a + p), vload(b + p), a1);
      }
      if (j < len) a2 = hn::MulAdd(vload(a), vload(b), a2);
      return hn::Add(hn::Add(hn::Add(a0, a1), hn::Add(a2, a3)), hn::Add(hn::Add(a4, a5), hn::Add(a6, a7)));
    }
  }
  /// Σ_j taps[j]·line(j) for chunk q (per-node taps, rows).
  V<T> dot_rows(const T* taps, const SoaLine<T>& L, std::size_t len, std::size_t q) const noexcept {
    return dotv(taps + q * W(), slot(L, 0) + q * W(), len);
  }
  /// The same for lane k alone, in the reference order.
  T lane_dot_rows(const T* taps, const SoaLine<T>& L, std::size_t len, std::size_t k) const noexcept {
    T acc{};
    const T* r = slot(L, 0) + k;
    for (std::size_t j = 0; j < len; ++j) acc += taps[j * P() + k] * r[j * P()];
    return acc;
  }

  // --- regressors -------------------------------------------------------------
  const T* fast_reg(std::size_t i) const noexcept { return slot(c.filtered ? c.xf : c.x, i); }
  const T* slow_reg(std::size_t i) const noexcept { return c.filtered ? slot(c.f, i * c.factor) : slot(c.u, i); }

  /// Σ_i ū'_i² for chunk q (the slow regressor is strided by Δ in the f line).
  V<T> slow_power(std::size_t q) const noexcept {
    if (!c.filtered) return dotv(slot(c.u, 0) + q * W(), slot(c.u, 0) + q * W(), c.m2);
    const T* r = slot(c.f, 0) + q * W();
    const std::size_t stride = c.factor * P();
    if constexpr (X) {
      V<T> acc = vzero<T>();
      for (std::size_t i = 0; i < c.m2; ++i) acc = madd<X>(vload(r + i * stride), vload(r + i * stride), acc);
      return acc;
    } else {
      V<T> a0 = vzero<T>(), a1 = a0;
      std::size_t i = 0;
      for (; i + 2 <= c.m2; i += 2) {
        const V<T> r0 = vload(r + i * stride), r1 = vload(r + (i + 1) * stride);
        a0 = hn::MulAdd(r0, r0, a0);
        a1 = hn::MulAdd(r1, r1, a1);
      }
      if (i < c.m2) a0 = hn::MulAdd(vload(r + i * stride), vload(r + i * stride), a0);
      return hn::Add(a0, a1);
    }
  }
};

}  // namespace soa
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_SOA_LINES_INL_H_
