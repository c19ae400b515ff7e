// SPDX-License-Identifier: Apache-2.0
// The SoA kernel (soa_kernel-inl.h) for double, both variants, compiled by
// foreach_target.h for every Highway target; soa_select<double> picks one
// through the HWY_EXPORT tables at the end of this file.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "soa_kernel_f64.cpp"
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
SoaBlockFn<double> soa_kernel_f64() { return &soa::soa_block<double, false>; }
SoaBlockFn<double> soa_kernel_f64_exact() { return &soa::soa_block<double, true>; }

}  // namespace HWY_NAMESPACE
}  // namespace anc::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace anc::detail {

HWY_EXPORT(soa_kernel_f64);
HWY_EXPORT(soa_kernel_f64_exact);

template <>
SoaBlockFn<double> soa_select<double>(EngineConfig::Simd want, bool exact, const char** name) noexcept {
  const std::int64_t target = simd_choose(want);
  const SimdNames names = simd_names(target);
  *name = exact ? names.soa_exact : names.soa;
  const std::size_t i = simd_table_index(target);
  return exact ? HWY_DISPATCH_TABLE(soa_kernel_f64_exact)[i]() : HWY_DISPATCH_TABLE(soa_kernel_f64)[i]();
}

}  // namespace anc::detail
#endif  // HWY_ONCE
