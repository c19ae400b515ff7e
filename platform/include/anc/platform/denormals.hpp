// SPDX-License-Identifier: Apache-2.0
// Scoped flush-to-zero / denormals-are-zero for the calling thread.
//
// Put one at the top of every audio callback and Engine::process(): adaptive
// filters decaying towards silence otherwise produce subnormal numbers, which
// cost 10–100× on x86. Restores the previous mode on scope exit.
// Real-time: one register read; a write only if the mode has to change (the
// write, ldmxcsr/msr, is serializing and costs far more than the read: the
// common case, a callback thread that already runs with FTZ/DAZ, then pays
// only the read). No system call.
#pragma once

#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#  include <xmmintrin.h>
#endif

namespace anc::platform {

class ScopedNoDenormals {
 public:
  ScopedNoDenormals() noexcept {
#if defined(__x86_64__) || defined(__i386__)
    const unsigned csr = _mm_getcsr();
    saved_ = csr;
    changed_ = (csr & (kFtz | kDaz)) != (kFtz | kDaz);
    if (changed_) _mm_setcsr(csr | kFtz | kDaz);
#elif defined(__aarch64__)
    std::uint64_t fpcr;
    __asm__ __volatile__("mrs %0, fpcr" : "=r"(fpcr));
    saved_ = fpcr;
    changed_ = (fpcr & (1ull << 24)) == 0;
    if (changed_) __asm__ __volatile__("msr fpcr, %0" : : "r"(fpcr | (1ull << 24)));
#elif defined(__arm__) && defined(__ARM_FP)
    std::uint32_t fpscr;
    __asm__ __volatile__("vmrs %0, fpscr" : "=r"(fpscr));
    saved_ = fpscr;
    changed_ = (fpscr & (1u << 24)) == 0;
    if (changed_) __asm__ __volatile__("vmsr fpscr, %0" : : "r"(fpscr | (1u << 24)));
#endif
  }
  ~ScopedNoDenormals() {
    if (!changed_) return;
#if defined(__x86_64__) || defined(__i386__)
    _mm_setcsr(static_cast<unsigned>(saved_));
#elif defined(__aarch64__)
    std::uint64_t fpcr = saved_;
    __asm__ __volatile__("msr fpcr, %0" : : "r"(fpcr));
#elif defined(__arm__) && defined(__ARM_FP)
    std::uint32_t fpscr = static_cast<std::uint32_t>(saved_);
    __asm__ __volatile__("vmsr fpscr, %0" : : "r"(fpscr));
#endif
  }
  ScopedNoDenormals(const ScopedNoDenormals&) = delete;
  ScopedNoDenormals& operator=(const ScopedNoDenormals&) = delete;

 private:
#if defined(__x86_64__) || defined(__i386__)
  static constexpr unsigned kFtz = 0x8000;  // MXCSR flush-to-zero
  static constexpr unsigned kDaz = 0x0040;  // MXCSR denormals-are-zero
#endif
  std::uint64_t saved_ = 0;
  bool changed_ = false;
};

}  // namespace anc::platform
