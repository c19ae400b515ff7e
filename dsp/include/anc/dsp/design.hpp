// SPDX-License-Identifier: Apache-2.0
// Filter design: the default anti-aliasing filter of the decimator.
//
// Kaiser-windowed sinc, linear phase, L taps (default 16Δ + 1), cutoff at the
// slow-rate Nyquist frequency fs/(2Δ) (the −6 dB point of a windowed sinc),
// Kaiser β = 6 (about −60 dB side lobes), normalised to unity DC gain
// (Σ b = 1). For Δ = 1 the cutoff is fs/2 and the design is a pure delay of
// (L − 1)/2 samples. Runs at set-up time, not on the audio path.
#pragma once

#include <cmath>
#include <cstddef>
#include <span>

namespace anc::dsp {

inline constexpr double kDecimatorKaiserBeta = 6.0;

/// Default decimator length for factor Δ.
constexpr std::size_t default_decimator_taps(std::size_t factor) noexcept { return 16 * factor + 1; }

/// Zeroth-order modified Bessel function of the first kind (power series).
inline double bessel_i0(double x) noexcept {
  double sum = 1.0, term = 1.0;
  const double q = 0.25 * x * x;
  for (int k = 1; k < 64; ++k) {
    term *= q / (static_cast<double>(k) * static_cast<double>(k));
    sum += term;
    if (term < 1e-17 * sum) break;
  }
  return sum;
}

/// Writes taps.size() coefficients of the anti-aliasing low-pass for factor Δ.
template <class T>
void design_antialias(std::span<T> taps, std::size_t factor, double beta = kDecimatorKaiserBeta) noexcept {
  const std::size_t n = taps.size();
  if (n == 0) return;
  const double pi = 3.14159265358979323846;
  const double fc = 0.5 / static_cast<double>(factor);  // cycles per fast sample
  const double centre = 0.5 * static_cast<double>(n - 1);
  const double i0_beta = bessel_i0(beta);
  auto tap = [&](std::size_t i) {
    const double t = static_cast<double>(i) - centre;
    const double arg = 2.0 * fc * t;
    const double sinc = (t == 0.0) ? 1.0 : std::sin(pi * arg) / (pi * arg);
    const double r = (n == 1) ? 0.0 : t / centre;
    return 2.0 * fc * sinc * bessel_i0(beta * std::sqrt(std::fmax(0.0, 1.0 - r * r))) / i0_beta;
  };
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += tap(i);
  for (std::size_t i = 0; i < n; ++i) taps[i] = static_cast<T>(tap(i) / sum);
}

}  // namespace anc::dsp
