// SPDX-License-Identifier: Apache-2.0
// The Cortex-M4 check and cost case of tools/m4-cost, shared by the target
// image (m4_target.cpp, bare metal under qemu-system-arm) and the host program
// (m4_host.cpp, x86-64): integer-only input generators, the kernel sweep over
// awkward lengths, offsets and extreme values, and one FxLMS node at the
// paper's E3 sizes. Both sides print the same hash lines; tools/m4-cost
// requires them to be equal. Freestanding: no heap, no I/O, no exceptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "anc/dsp/design.hpp"
#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_decimator.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/dsp/q15_lms.hpp"

namespace m4case {

using anc::dsp::q15_t;

// The node: E3 sizes (SPEC §7), B = 64, plain LMS, post_shift 2.
constexpr std::size_t kM1 = 16, kM2 = 8, kDelta = 2, kLs = 8;
constexpr std::size_t kLd = anc::dsp::default_decimator_taps(kDelta);
constexpr std::size_t kBlock = 64, kBlocks = 100;
constexpr q15_t kMu = 6554;  // μ = 0.2 (both branches)
constexpr int kPostShift = 2;
// Primary path (reference -> error mic) and secondary path s = ŝ.
constexpr q15_t kPrimary[kLs] = {0, 1800, 9000, 6000, -3000, 1500, 800, -400};
constexpr q15_t kSecondary[kLs] = {12000, 6000, -2500, 1200, 600, -300, 150, 0};

/// xorshift64*: integer only, the same sequence on every target.
struct Gen {
  std::uint64_t s;
  /// Uniform over the `bits`-bit signed range.
  q15_t next(int bits = 16) noexcept {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    const std::uint64_t r = s * 2685821657736338717ull;
    return static_cast<q15_t>(static_cast<std::int64_t>(r >> (64 - bits)) - (std::int64_t{1} << (bits - 1)));
  }
  /// Full range, with one value in 8 at an extreme (−32768 or 32767).
  q15_t edgy() noexcept {
    const q15_t v = next();
    const q15_t pick = next(3);
    return pick == -4 ? q15_t{-32768} : (pick == 3 ? q15_t{32767} : v);
  }
};

/// FNV-1a 64 over the little-endian bytes of the values.
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  void byte(std::uint32_t b) noexcept { h = (h ^ (b & 0xFFu)) * 1099511628211ull; }
  void add(q15_t v) noexcept {
    const auto u = static_cast<std::uint16_t>(v);
    byte(u);
    byte(u >> 8);
  }
  void add64(std::int64_t v) noexcept {
    const auto u = static_cast<std::uint64_t>(v);
    for (int b = 0; b < 8; ++b) byte(static_cast<std::uint32_t>(u >> (8 * b)));
  }
  void add(const q15_t* v, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) add(v[i]);
  }
};

/// The decimator taps of the node: the default design, rounded to Q15
/// (what EngineQ15 uses for an empty filter.decimator_coeffs).
inline void decimator_taps(q15_t* out) noexcept {
  double taps[kLd];
  anc::dsp::design_antialias(std::span<double>(taps), kDelta);
  for (std::size_t i = 0; i < kLd; ++i) {
    bool ok = true;
    out[i] = anc::dsp::to_q15(taps[i], ok);
  }
}

/// The node's input: reference x(n) about −17 dBFS and the primary noise
/// d(n) = (p ∗ x)(n) at the error microphone, block by block.
class Source {
 public:
  Source() noexcept : primary_(kPrimary, state_) {}
  void block(q15_t* x, q15_t* d) noexcept {
    for (std::size_t i = 0; i < kBlock; ++i) {
      x[i] = gen_.next(14);
      d[i] = primary_.step(x[i]);
    }
  }

 private:
  Gen gen_{0x2545f4914f6cdd1dull};
  q15_t state_[anc::dsp::FirQ15::state_size(kLs)] = {};
  anc::dsp::FirQ15 primary_;
};

/// The kernels on awkward sizes: mac_q15 (every FIR, decimator and LMS
/// output), FirQ15, DecimatorQ15 and lms_update_q15_fast over lengths 0..40,
/// both halfword alignments, every update shift 1..47, with and without
/// leakage, full-range data with extremes, rounding ties and every r. Calls report(name, hash, ok)
/// per kernel; ok compares the kernel with its plain loop in this build
/// (mac: the scalar sum; update: lms_update_q15).
template <class Report>
void kernel_sweep(Report&& report) {
  Gen g{0x9e3779b97f4a7c15ull};
  constexpr std::size_t kMax = 41, kSignal = 600;
  static q15_t a[kMax + 1], b[kMax + 1], x[kSignal], y[kSignal], w[kMax + 1], r[kMax + 1], out[kMax + 1], ref[kMax + 1];
  {
    Hash h;
    bool ok = true;
    for (int pass = 0; pass < 3; ++pass) {
      for (std::size_t i = 0; i <= kMax; ++i) {
        a[i] = pass == 2 ? q15_t{-32768} : g.edgy();  // pass 2: every product 2^30
        b[i] = pass == 2 ? q15_t{-32768} : g.edgy();
      }
      for (std::size_t n = 0; n < kMax; ++n)
        for (std::size_t oa = 0; oa < 2; ++oa)
          for (std::size_t ob = 0; ob < 2; ++ob) {
            const std::int64_t acc0 = std::int64_t{g.next()} * (std::int64_t{1} << 20);
            const std::int64_t got = anc::dsp::mac_q15(acc0, a + oa, b + ob, n);
            std::int64_t want = acc0;
            for (std::size_t i = 0; i < n; ++i) want += std::int64_t{a[oa + i]} * b[ob + i];
            ok = ok && got == want;
            h.add64(got);
          }
    }
    report("mac_q15", h.h, ok);
  }
  for (std::size_t i = 0; i < kSignal; ++i) x[i] = g.edgy();
  {
    Hash h;
    for (std::size_t taps : {1u, 2u, 7u, 8u, 13u, 33u}) {
      for (std::size_t i = 0; i < taps; ++i) a[i] = g.edgy();
      q15_t state[anc::dsp::FirQ15::state_size(33)];
      anc::dsp::FirQ15 f(std::span<const q15_t>(a, taps), std::span<q15_t>(state, anc::dsp::FirQ15::state_size(taps)));
      f.process(x, y);
      h.add(y, kSignal);
    }
    report("fir_q15", h.h, true);
  }
  {
    Hash h;
    struct Case {
      std::size_t taps, factor, phase;
    };
    for (const Case c : {Case{33, 2, 0}, Case{13, 3, 1}, Case{16, 4, 3}, Case{5, 2, 1}}) {
      for (std::size_t i = 0; i < c.taps; ++i) a[i] = g.edgy();
      q15_t state[anc::dsp::DecimatorQ15::state_size(33)];
      anc::dsp::DecimatorQ15 d(std::span<const q15_t>(a, c.taps), c.factor, c.phase,
                               std::span<q15_t>(state, anc::dsp::DecimatorQ15::state_size(c.taps)));
      const std::size_t count = d.process(x, y);
      h.add(y, count);
    }
    report("decimator_q15", h.h, true);
  }
  {
    Hash h;
    bool ok = true;
    for (int s = 1; s <= anc::dsp::kQ15LeakShift; ++s)
      for (std::size_t n : {1u, 2u, 3u, 7u, 8u, 16u, 25u})
        for (std::size_t o = 0; o < 2; ++o)
          for (int leak = 0; leak < 2; ++leak) {
            for (std::size_t i = 0; i < n; ++i) {
              w[o + i] = g.edgy();
              r[o + i] = g.edgy();
            }
            // μ in [0, 1) as the engine takes it, the largest at every fifth shift.
            const q15_t mu = s % 5 == 0 ? q15_t{32767} : static_cast<q15_t>(g.next(15) + 16384), e = g.edgy();
            anc::dsp::LmsStepQ15 st;
            st.alpha = std::int32_t{mu} * e;
            st.shift = s;
            const std::uint32_t gamma =
                leak ? static_cast<std::uint32_t>(static_cast<std::uint16_t>(g.next())) << 8 : 0u;
            st.lambda = anc::dsp::leak_at(anc::dsp::leak_q47(mu, gamma), s);
            anc::dsp::lms_update_q15_fast(out + o, w + o, r + o, n, st);
            anc::dsp::lms_update_q15(ref + o, w + o, r + o, n, st);
            for (std::size_t i = 0; i < n; ++i) ok = ok && out[o + i] == ref[o + i];
            h.add(out + o, n);
          }
    // Ties and their neighbours: α = −2^29 (μ = 1/2, e = −1) and r_i = b_i·2^(s−31)
    // with odd b_i puts α·r_i / 2^s at an odd multiple of ½ (b_i at s = 30).
    for (int s = 30; s <= 41; ++s)
      for (int nudge = -1; nudge <= 1; ++nudge) {
        constexpr std::size_t n = 13;
        for (std::size_t i = 0; i < n; ++i) {
          const std::int32_t odd = 2 * static_cast<std::int32_t>(i) - 13;
          r[i] = static_cast<q15_t>((s == 30 ? odd : odd * (std::int32_t{1} << (s - 31))) + nudge);
          w[i] = g.edgy();
        }
        const anc::dsp::LmsStepQ15 st = anc::dsp::lms_step_q15(16384, -32768, 0, s - 30);
        anc::dsp::lms_update_q15_fast(out, w, r, n, st);
        anc::dsp::lms_update_q15(ref, w, r, n, st);
        for (std::size_t i = 0; i < n; ++i) ok = ok && out[i] == ref[i];
        h.add(out, n);
      }
    // Every r for a few steps α = μe at the shifts of plain LMS with p = 0..3
    // and 7: each meets the rounding boundary of the 2^16-scaled products.
    // (μ = e = −32768, α = 2^30: the one step whose α >> 15 needs 17 bits.)
    constexpr q15_t kMuE[][2] = {{16384, 32767},  {32767, 32767}, {32767, -32768},
                                 {12345, -23456}, {1, 1},         {-32768, -32768}};
    for (const int s : {30, 31, 32, 33, 37})
      for (const auto& me : kMuE) {
        const anc::dsp::LmsStepQ15 st = anc::dsp::lms_step_q15(me[0], me[1], 0, s - 30);
        constexpr std::size_t n = 32;
        for (std::int32_t r0 = -32768; r0 < 32768; r0 += static_cast<std::int32_t>(n)) {
          for (std::size_t i = 0; i < n; ++i) {
            r[i] = static_cast<q15_t>(r0 + static_cast<std::int32_t>(i));
            w[i] = g.edgy();
          }
          anc::dsp::lms_update_q15_fast(out, w, r, n, st);
          anc::dsp::lms_update_q15(ref, w, r, n, st);
          for (std::size_t i = 0; i < n; ++i) ok = ok && out[i] == ref[i];
          h.add(out, n);
        }
      }
    report("lms_update_q15", h.h, ok);
  }
}

}  // namespace m4case
