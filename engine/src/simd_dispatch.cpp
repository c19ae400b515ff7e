// SPDX-License-Identifier: Apache-2.0
// The Highway target of the optimized kernels (simd_dispatch.hpp).
#include "simd_dispatch.hpp"

namespace anc::detail {
namespace {

/// The targets `want` admits: those no better than its cap (a smaller HWY_*
/// bit is a better target).
[[maybe_unused]] std::int64_t admitted(EngineConfig::Simd want) noexcept {
  using Simd = EngineConfig::Simd;
  const std::int64_t all = ~std::int64_t{0};
#if HWY_ARCH_X86
  if (want == Simd::generic) return all & ~(HWY_SSE4 - 1);
  if (want == Simd::avx2) return all & ~(HWY_AVX2 - 1);
#elif HWY_ARCH_ARM
  if (want == Simd::generic) return all & ~(HWY_NEON - 1);
#else
  (void)want;
#endif
  return all;
}

}  // namespace

std::int64_t simd_choose(EngineConfig::Simd want) noexcept {
#if (HWY_TARGETS & (HWY_TARGETS - 1)) == 0
  // One target compiled (e.g. HWY_COMPILE_ONLY_STATIC, tools/cross-check's
  // armhf build without libhwy): nothing to choose.
  (void)want;
  return HWY_STATIC_TARGET;
#else
  const std::int64_t usable = hwy::SupportedTargets() & HWY_TARGETS;
  const std::int64_t pick = usable & admitted(want);
  // The best admitted target; none (a cap below every compiled target, e.g.
  // generic in a build whose baseline is AVX2): the least compiled one.
  if (pick != 0) return pick & -pick;
  return HWY_STATIC_TARGET;
#endif
}

SimdNames simd_names(std::int64_t target) noexcept {
  switch (target) {
#if HWY_ARCH_X86
    case HWY_AVX3_DL:
    case HWY_AVX3:
      return {"soa-avx512", "soa-avx512-exact", "taps-avx512"};
    case HWY_AVX2:
      return {"soa-avx2", "soa-avx2-exact", "taps-avx2"};
    case HWY_SSE4:
      return {"soa-sse4", "soa-sse4-exact", "taps-sse4"};
    case HWY_SSSE3:
      return {"soa-ssse3", "soa-ssse3-exact", "taps-ssse3"};
#endif
#if HWY_ARCH_ARM
    case HWY_SVE2_128:
      return {"soa-sve2_128", "soa-sve2_128-exact", "taps-sve2_128"};
    case HWY_SVE_256:
      return {"soa-sve_256", "soa-sve_256-exact", "taps-sve_256"};
    case HWY_SVE2:
      return {"soa-sve2", "soa-sve2-exact", "taps-sve2"};
    case HWY_SVE:
      return {"soa-sve", "soa-sve-exact", "taps-sve"};
    case HWY_NEON:
      return {"soa-neon", "soa-neon-exact", "taps-neon"};
#endif
    case HWY_EMU128:
      return {"soa-emu128", "soa-emu128-exact", "taps-emu128"};
    default:
      return {"soa-scalar", "soa-scalar-exact", "taps-scalar"};
  }
}

}  // namespace anc::detail
