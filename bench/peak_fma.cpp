// SPDX-License-Identifier: Apache-2.0
// Peak FMA micro-benchmark (see peak_fma.hpp). Each variant runs 12
// independent accumulator chains (latency 4 × 2 pipes needs at least 8).
#include "peak_fma.hpp"

#include <chrono>
#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#  include <immintrin.h>
#endif

namespace anc::bench {
namespace {

using Clock = std::chrono::steady_clock;

#if defined(__x86_64__) || defined(__i386__)
#  define ANC_PEAK_KERNEL(NAME, TARGET, VT, SET1, FMA, ADDV, LANES, ET)                                           \
    __attribute__((target(TARGET))) double NAME(std::uint64_t iters) {                                            \
      /* Distinct start values: with equal ones the compiler merges the */                                        \
      /* twelve identical chains into one (GCC 12 did), which then runs */                                        \
      /* latency-bound while twelve are counted. */                                                               \
      VT a0 = SET1(ET(1.00)), a1 = SET1(ET(1.01)), a2 = SET1(ET(1.02)), a3 = SET1(ET(1.03)), a4 = SET1(ET(1.04)), \
         a5 = SET1(ET(1.05)), a6 = SET1(ET(1.06)), a7 = SET1(ET(1.07)), a8 = SET1(ET(1.08)), a9 = SET1(ET(1.09)), \
         a10 = SET1(ET(1.10)), a11 = SET1(ET(1.11));                                                              \
      const VT m = SET1(ET(0.999999)), c = SET1(ET(1e-7));                                                        \
      for (std::uint64_t i = 0; i < iters; ++i) {                                                                 \
        a0 = FMA(a0, m, c), a1 = FMA(a1, m, c), a2 = FMA(a2, m, c), a3 = FMA(a3, m, c);                           \
        a4 = FMA(a4, m, c), a5 = FMA(a5, m, c), a6 = FMA(a6, m, c), a7 = FMA(a7, m, c);                           \
        a8 = FMA(a8, m, c), a9 = FMA(a9, m, c), a10 = FMA(a10, m, c), a11 = FMA(a11, m, c);                       \
      }                                                                                                           \
      VT s = ADDV(ADDV(ADDV(a0, a1), ADDV(a2, a3)), ADDV(ADDV(a4, a5), ADDV(a6, a7)));                            \
      s = ADDV(s, ADDV(ADDV(a8, a9), ADDV(a10, a11)));                                                            \
      ET out[LANES];                                                                                              \
      __builtin_memcpy(out, &s, sizeof out);                                                                      \
      return static_cast<double>(out[0]) * 1e-30;                                                                 \
    }

#  define ANC_MUL_ADD_PS(a, m, c) _mm_add_ps(_mm_mul_ps(a, m), c)
#  define ANC_MUL_ADD_PD(a, m, c) _mm_add_pd(_mm_mul_pd(a, m), c)
ANC_PEAK_KERNEL(k512f, "avx512f", __m512, _mm512_set1_ps, _mm512_fmadd_ps, _mm512_add_ps, 16, float)
ANC_PEAK_KERNEL(k512d, "avx512f", __m512d, _mm512_set1_pd, _mm512_fmadd_pd, _mm512_add_pd, 8, double)
ANC_PEAK_KERNEL(k256f, "avx2,fma", __m256, _mm256_set1_ps, _mm256_fmadd_ps, _mm256_add_ps, 8, float)
ANC_PEAK_KERNEL(k256d, "avx2,fma", __m256d, _mm256_set1_pd, _mm256_fmadd_pd, _mm256_add_pd, 4, double)
ANC_PEAK_KERNEL(k128f, "sse2", __m128, _mm_set1_ps, ANC_MUL_ADD_PS, _mm_add_ps, 4, float)
ANC_PEAK_KERNEL(k128d, "sse2", __m128d, _mm_set1_pd, ANC_MUL_ADD_PD, _mm_add_pd, 2, double)
#endif

volatile double sink = 0.0;

template <class F>
double run(F kernel, double flops_per_iter, double seconds) {
  std::uint64_t iters = 1 << 16;
  for (;;) {
    const auto t0 = Clock::now();
    sink = sink + kernel(iters);
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (dt >= seconds) return flops_per_iter * static_cast<double>(iters) / dt * 1e-9;
    iters *= 2;
  }
}

Peak measure(bool f64, double seconds) {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  // Best of three runs (the machine is shared).
  auto best = [&](auto kernel, double flops) {
    double g = 0.0;
    for (int r = 0; r < 3; ++r) {
      const double v = run(kernel, flops, seconds / 3);
      g = v > g ? v : g;
    }
    return g;
  };
  if (__builtin_cpu_supports("avx512f"))
    return f64 ? Peak{best(k512d, 12 * 8 * 2), "avx512 fma"} : Peak{best(k512f, 12 * 16 * 2), "avx512 fma"};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    return f64 ? Peak{best(k256d, 12 * 4 * 2), "avx2 fma"} : Peak{best(k256f, 12 * 8 * 2), "avx2 fma"};
  return f64 ? Peak{best(k128d, 12 * 2 * 2), "sse2 mul+add"} : Peak{best(k128f, 12 * 4 * 2), "sse2 mul+add"};
#else
  (void)f64;
  (void)seconds;
  return Peak{};
#endif
}

}  // namespace

Peak peak_fma_f32(double seconds) { return measure(false, seconds); }
Peak peak_fma_f64(double seconds) { return measure(true, seconds); }

}  // namespace anc::bench
