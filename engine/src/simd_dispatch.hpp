// SPDX-License-Identifier: Apache-2.0
// Internal: which Highway target the optimized kernels run, and the entry of
// a Highway dispatch table (HWY_EXPORT) for it.
//
// The kernels (soa_kernel-inl.h, taps_kernel.cpp) are written once in Highway
// ops and compiled by foreach_target.h for every target Highway can attain
// here but those engine/CMakeLists.txt disables (x86: AVX-512 as Highway's
// AVX3, AVX2, SSE4 and the 128-bit emulation EMU128; aarch64: SVE2, SVE,
// their fixed-width 128/256-bit variants, NEON). simd_choose
// resolves EngineConfig::Simd against the targets compiled and the targets
// this CPU supports (hwy::SupportedTargets):
//   best, avx512  the best target (avx512: nothing better exists);
//   avx2          the best no better than AVX2 (x86; elsewhere as best);
//   generic       the 128-bit baseline: SSE4 or below on x86, NEON on Arm.
// Not on the audio path: called when an engine is built.
#pragma once

#include <hwy/targets.h>

#include <cstddef>
#include <cstdint>

#include "anc/engine/engine.hpp"

namespace anc::detail {

/// The Highway target (one HWY_* bit) for `want` on this CPU.
std::int64_t simd_choose(EngineConfig::Simd want) noexcept;

/// The kernel names for a target: "soa-avx512", "soa-avx512-exact",
/// "taps-avx512" (AVX3 keeps the public name avx512), "soa-neon",
/// "taps-sve2", ... (Highway's target names in lower case).
struct SimdNames {
  const char* soa;
  const char* soa_exact;
  const char* taps;
};
SimdNames simd_names(std::int64_t target) noexcept;

/// The entry of an HWY_EXPORT table that holds `target`'s function, computed
/// as Highway's own ChosenTarget::GetIndex does. Inline: it must see the
/// HWY_TARGETS of the translation unit that defines the table.
inline std::size_t simd_table_index(std::int64_t target) noexcept {
#if (HWY_TARGETS & (HWY_TARGETS - 1)) == 0
  (void)target;
  return 0;  // one target compiled: the table has one entry
#else
  const std::int64_t bits =
      (HWY_CHOSEN_TARGET_SHIFT(target) | HWY_CHOSEN_TARGET_MASK_SCALAR) & HWY_CHOSEN_TARGET_MASK_TARGETS;
  return hwy::Num0BitsBelowLS1Bit_Nonzero64(static_cast<std::uint64_t>(bits));
#endif
}

}  // namespace anc::detail
