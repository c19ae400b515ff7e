// SPDX-License-Identifier: Apache-2.0
// The vector helpers of the SoA kernel (soa_kernel-inl.h), in Highway ops.
// Included once per Highway target by foreach_target.h (the guard toggles
// with HWY_TARGET_TOGGLE), so everything here lives in the target's own
// namespace: code built for one target cannot be picked for another.
//
// Vectors are at most one pad unit (64 bytes) wide (CappedTag): the layout
// pads the lanes to 64 bytes, a multiple of every target's width.
#if defined(ANC_ENGINE_SOA_SIMD_INL_H_) == defined(HWY_TARGET_TOGGLE)
#  ifdef ANC_ENGINE_SOA_SIMD_INL_H_
#    undef ANC_ENGINE_SOA_SIMD_INL_H_
#  else
#    define ANC_ENGINE_SOA_SIMD_INL_H_
#  endif

#  include <hwy/highway.h>

#  include <cstddef>

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {
namespace soa {

namespace hn = hwy::HWY_NAMESPACE;

template <class T>
using D = hn::CappedTag<T, 64 / sizeof(T)>;
template <class T>
using V = hn::Vec<D<T>>;
/// Signed integers of the same shape: lane indices of the permutes.
template <class T>
using DI = hn::RebindToSigned<D<T>>;
template <class T>
using VI = hn::Vec<DI<T>>;

template <class T>
HWY_INLINE V<T> vload(const T* p) noexcept {
  return hn::LoadU(D<T>(), p);
}
template <class T>
HWY_INLINE void vstore(T* p, V<T> v) noexcept {
  hn::StoreU(v, D<T>(), p);
}
template <class T>
HWY_INLINE V<T> splat(T s) noexcept {
  return hn::Set(D<T>(), s);
}
template <class T>
HWY_INLINE V<T> vzero() noexcept {
  return hn::Zero(D<T>());
}
/// acc + a·b. Exact variant (X): the product rounded, then the sum, as the
/// reference path; fast variant: MulAdd (fused where the target has FMA).
template <bool X, class VT>
HWY_INLINE VT madd(VT a, VT b, VT acc) noexcept {
  if constexpr (X) {
    return hn::Add(acc, hn::Mul(a, b));
  } else {
    return hn::MulAdd(a, b, acc);
  }
}
/// The index vector of lane l in every lane.
template <class T>
HWY_INLINE VI<T> lane_index(std::size_t l) noexcept {
  return hn::Set(DI<T>(), static_cast<hn::TFromD<DI<T>>>(l));
}
/// Lanes of v picked by ix (one full-vector permute).
template <class T>
HWY_INLINE V<T> permute(V<T> v, VI<T> ix) noexcept {
  return hn::TableLookupLanes(v, hn::IndicesFromVec(D<T>(), ix));
}
/// Every lane within [−lim, lim] (false for NaN).
template <class T>
HWY_INLINE bool all_within(V<T> v, V<T> lim, V<T> neg) noexcept {
  return hn::AllTrue(D<T>(), hn::And(hn::Le(v, lim), hn::Ge(v, neg)));
}
/// Some lane non-zero (NaN included).
template <class T>
HWY_INLINE bool any_nonzero(V<T> v) noexcept {
  return !hn::AllTrue(D<T>(), hn::Eq(v, vzero<T>()));
}

#  undef ANC_SOA_TRANSPOSE
#  if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
/// AVX-512: the planar ↔ SoA copies of one vector of lanes are in-register
/// transposes (below); the other targets copy element by element.
#    define ANC_SOA_TRANSPOSE 1

/// 4 × 4 transpose of the 128-bit blocks of a, b, c, d: afterwards a holds
/// block 0 of each (in that order), b block 1, c block 2, d block 3.
template <class T>
HWY_INLINE void block_transpose(V<T>& a, V<T>& b, V<T>& c, V<T>& d) noexcept {
  const D<T> dt;
  const V<T> v0 = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(b), a);  // a0 b0 a2 b2
  const V<T> v1 = hn::OddEvenBlocks(b, hn::SwapAdjacentBlocks(a));  // a1 b1 a3 b3
  const V<T> v2 = hn::OddEvenBlocks(hn::SwapAdjacentBlocks(d), c);  // c0 d0 c2 d2
  const V<T> v3 = hn::OddEvenBlocks(d, hn::SwapAdjacentBlocks(c));  // c1 d1 c3 d3
  a = hn::ConcatLowerLower(dt, v2, v0);
  b = hn::ConcatLowerLower(dt, v3, v1);
  c = hn::ConcatUpperUpper(dt, v2, v0);
  d = hn::ConcatUpperUpper(dt, v3, v1);
}
/// In-register transpose of 16 rows of 16 floats (r[i] lane j ↔ r[j] lane
/// i): 4 × 4 transposes inside the blocks (interleaves of 32- then 64-bit
/// lanes), then of the blocks.
HWY_INLINE void transpose(V<float>* r) noexcept {
  const D<float> d;
  const hn::Repartition<double, D<float>> d2;
#    pragma GCC unroll 4
  for (std::size_t g = 0; g < 16; g += 4) {
    const auto t0 = hn::BitCast(d2, hn::InterleaveLower(d, r[g], r[g + 1]));
    const auto t1 = hn::BitCast(d2, hn::InterleaveUpper(d, r[g], r[g + 1]));
    const auto t2 = hn::BitCast(d2, hn::InterleaveLower(d, r[g + 2], r[g + 3]));
    const auto t3 = hn::BitCast(d2, hn::InterleaveUpper(d, r[g + 2], r[g + 3]));
    r[g] = hn::BitCast(d, hn::InterleaveLower(d2, t0, t2));
    r[g + 1] = hn::BitCast(d, hn::InterleaveUpper(d2, t0, t2));
    r[g + 2] = hn::BitCast(d, hn::InterleaveLower(d2, t1, t3));
    r[g + 3] = hn::BitCast(d, hn::InterleaveUpper(d2, t1, t3));
  }
#    pragma GCC unroll 4
  for (std::size_t j = 0; j < 4; ++j) block_transpose<float>(r[j], r[4 + j], r[8 + j], r[12 + j]);
}
/// The same for 8 rows of 8 doubles.
HWY_INLINE void transpose(V<double>* r) noexcept {
  const D<double> d;
#    pragma GCC unroll 4
  for (std::size_t g = 0; g < 8; g += 2) {
    const V<double> a = r[g], b = r[g + 1];
    r[g] = hn::InterleaveLower(d, a, b);
    r[g + 1] = hn::InterleaveUpper(d, a, b);
  }
#    pragma GCC unroll 2
  for (std::size_t j = 0; j < 2; ++j) block_transpose<double>(r[j], r[2 + j], r[4 + j], r[6 + j]);
}
/// A vector stored as 16-byte pieces: planar rows are only 16-byte aligned
/// (malloc), and a whole-vector store across two cache lines costs more
/// than the pieces.
template <class T>
HWY_INLINE void store16(T* p, V<T> v) noexcept {
  const hn::Half<D<T>> dh;
  const hn::Half<hn::Half<D<T>>> dq;
  constexpr std::size_t q = 16 / sizeof(T);
  const auto lo = hn::LowerHalf(dh, v);
  const auto hi = hn::UpperHalf(dh, v);
  hn::StoreU(hn::LowerHalf(dq, lo), dq, p);
  hn::StoreU(hn::UpperHalf(dq, lo), dq, p + q);
  hn::StoreU(hn::LowerHalf(dq, hi), dq, p + 2 * q);
  hn::StoreU(hn::UpperHalf(dq, hi), dq, p + 3 * q);
}
#  else
#    define ANC_SOA_TRANSPOSE 0
#  endif

}  // namespace soa
}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#endif  // ANC_ENGINE_SOA_SIMD_INL_H_
