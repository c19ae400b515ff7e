// Scoped flush-to-zero / denormals-are-zero for the calling thread.
//
// Put one at the top of every audio callback and Engine::process(): adaptive
// filters decaying towards silence otherwise produce subnormal numbers, which
// cost 10–100× on x86. Restores the previous mode on scope exit.
// Real-time: two register reads/writes, no system call.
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
    saved_ = _mm_getcsr();
    _mm_setcsr(static_cast<unsigned>(saved_) | kFtz | kDaz);
#elif defined(__aarch64__)
    std::uint64_t fpcr;
    __asm__ __volatile__("mrs %0, fpcr" : "=r"(fpcr));
    saved_ = fpcr;
    __asm__ __volatile__("msr fpcr, %0" : : "r"(fpcr | (1ull << 24)));
#elif defined(__arm__) && defined(__ARM_FP)
    std::uint32_t fpscr;
    __asm__ __volatile__("vmrs %0, fpscr" : "=r"(fpscr));
    saved_ = fpscr;
    __asm__ __volatile__("vmsr fpscr, %0" : : "r"(fpscr | (1u << 24)));
#endif
  }
  ~ScopedNoDenormals() {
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
};

}  // namespace anc::platform
