// SPDX-License-Identifier: Apache-2.0
// The SoA kernel (soa_kernel-inl.h) for float, both variants, compiled by
// foreach_target.h for every Highway target; soa_select<float> picks one
// through the HWY_EXPORT tables at the end of this file.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "soa_kernel_f32.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "simd_dispatch.hpp"
#include "soa_core.hpp"
#include "soa_kernel-inl.h"

HWY_BEFORE_NAMESPACE();
namespace anc::detail {
namespace HWY_NAMESPACE {

// What the dispatch tables hold: the kernels themselves are noexcept, which
// HWY_EXPORT's first-call wrapper cannot take.
SoaBlockFn<float> soa_kernel_f32() { return &soa::soa_block<float, false>; }
SoaBlockFn<float> soa_kernel_f32_exact() { return &soa::soa_block<float, true>; }

}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace anc::detail {

HWY_EXPORT(soa_kernel_f32);
HWY_EXPORT(soa_kernel_f32_exact);

template <>
SoaBlockFn<float> soa_select<float>(EngineConfig::Simd want, bool exact, const char** name) noexcept {
  const std::int64_t target = simd_choose(want);
  const SimdNames names = simd_names(target);
  *name = exact ? names.soa_exact : names.soa;
  const std::size_t i = simd_table_index(target);
  return exact ? HWY_DISPATCH_TABLE(soa_kernel_f32_exact)[i]() : HWY_DISPATCH_TABLE(soa_kernel_f32)[i]();
}

}  // namespace anc::detail
#endif  // HWY_ONCE
