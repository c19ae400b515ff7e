// SPDX-License-Identifier: Apache-2.0
#include "anc/engine/engine_q15.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "anc/dsp/q15_combine.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/dsp/q15_lms.hpp"
#include "anc/dsp/q15_two_rate_regressor.hpp"
#include "anc/engine/validate.hpp"
#include "engine_common.hpp"

#if defined(__SSE2__)
#  include <emmintrin.h>
#endif

namespace anc {
namespace {

using dsp::q15_t;

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

/// dsp::combine_q15 with the neighbours outermost and the taps innermost, in
/// int32: out[i] = sat16(round(Σ_j c[j]·φ_{idx[j]}[i] / 2^15)). The columns of
/// the quantized combination matrix are non-negative and sum to exactly 2^15
/// (dsp::quantize_column_q15), so |Σ| <= 2^15·2^15 = 2^30: the int32 sum is
/// exact, the result bit for bit that of combine_q15 (int64, taps outermost),
/// and the inner loop vectorizes (test_q15_engine compares with the scalar
/// model). Chunks of 64 taps keep the sums on the stack.
///
/// With SSE2 (every x86-64) and all c[j] < 2^15 (pairs16): 8 taps at a time,
/// two neighbours per multiply-add (`pmaddwd` on their taps interleaved, the
/// two coefficients in each 32-bit lane: c_j·φ_j + c_j'·φ_j' < 2^31, exact),
/// then the same rounding and saturation (`psrad`, `packssdw`). Baseline
/// x86-64 has no 32-bit vector multiply, which made the int32 loop slow.
ANC_REALTIME void combine_columns_q15(q15_t* out, std::size_t n, const q15_t* phi, std::size_t stride,
                                      const std::uint32_t* idx, const std::int32_t* c, std::size_t count,
                                      bool pairs16) noexcept {
  std::size_t done = 0;
#if defined(__SSE2__)
  if (pairs16) {
    const __m128i half = _mm_set1_epi32(1 << 14);
    for (; done + 8 <= n; done += 8) {
      __m128i lo = _mm_setzero_si128(), hi = _mm_setzero_si128();
      std::size_t j = 0;
      for (; j + 2 <= count; j += 2) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(phi + idx[j] * stride + done));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(phi + idx[j + 1] * stride + done));
        const __m128i cc = _mm_set1_epi32(
            static_cast<std::int32_t>(static_cast<std::uint32_t>(c[j]) | (static_cast<std::uint32_t>(c[j + 1]) << 16)));
        lo = _mm_add_epi32(lo, _mm_madd_epi16(_mm_unpacklo_epi16(a, b), cc));
        hi = _mm_add_epi32(hi, _mm_madd_epi16(_mm_unpackhi_epi16(a, b), cc));
      }
      if (j < count) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(phi + idx[j] * stride + done));
        const __m128i cc = _mm_set1_epi32(c[j]);
        const __m128i z = _mm_setzero_si128();
        lo = _mm_add_epi32(lo, _mm_madd_epi16(_mm_unpacklo_epi16(a, z), cc));
        hi = _mm_add_epi32(hi, _mm_madd_epi16(_mm_unpackhi_epi16(a, z), cc));
      }
      lo = _mm_srai_epi32(_mm_add_epi32(lo, half), 15);
      hi = _mm_srai_epi32(_mm_add_epi32(hi, half), 15);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + done), _mm_packs_epi32(lo, hi));
    }
  }
#else
  (void)pairs16;
#endif
  constexpr std::size_t kChunk = 64;
  std::int32_t acc[kChunk];
  for (std::size_t i0 = done; i0 < n; i0 += kChunk) {
    const std::size_t len = std::min(kChunk, n - i0);
    for (std::size_t i = 0; i < len; ++i) acc[i] = 0;
    for (std::size_t j = 0; j < count; ++j) {
      const std::int32_t cj = c[j];
      const q15_t* p = phi + static_cast<std::size_t>(idx[j]) * stride + i0;
      for (std::size_t i = 0; i < len; ++i) acc[i] += cj * std::int32_t{p[i]};
    }
    for (std::size_t i = 0; i < len; ++i)
      out[i0 + i] = dsp::sat16(static_cast<std::int64_t>((acc[i] + (std::int32_t{1} << 14)) >> 15));
  }
}

/// Taps to Q15 (validate_config has checked that every one fits).
void to_q15_taps(const std::vector<double>& in, q15_t* out) {
  for (std::size_t i = 0; i < in.size(); ++i) {
    bool ok = true;
    out[i] = dsp::to_q15(in[i], ok);
  }
}

std::vector<q15_t> per_node_q15(const std::vector<std::vector<double>>& rows, std::size_t nodes, std::size_t len) {
  std::vector<q15_t> out(nodes * len, 0);
  for (std::size_t k = 0; k < nodes; ++k) to_q15_taps(rows.size() == 1 ? rows[0] : rows[k], out.data() + k * len);
  return out;
}

/// Step size to Q15 (block rate: set-up and control messages).
bool mu_to_q15(double v, q15_t& out) noexcept {
  if (!(v >= 0.0 && v < 1.0)) return false;
  bool ok = true;
  const q15_t q = dsp::to_q15(v, ok);
  if (!ok) return false;
  out = q;
  return true;
}

}  // namespace

struct EngineQ15::State {
  EngineConfig cfg;
  std::size_t n = 0, m1 = 0, m2 = 0;
  int p = 0;
  bool filtered = false;

  std::vector<q15_t> dec_taps, model_taps, plant_taps;
  std::size_t ls_model = 0, ls_plant = 0;
  std::vector<q15_t> reg_storage, plant_storage;
  std::vector<dsp::TwoRateRegressorQ15> reg;
  std::vector<dsp::FirQ15> plant;  // N, or N² (l·N + k) for the coupled plant
  bool coupled = false;            // SPEC §12 (fxdmlms, none): one shared x, e_l = d_l − Σ_k s_lk ∗ y_k
  std::vector<q15_t> yq;           // the coupled plant: one frame of outputs

  std::vector<q15_t> wbuf[2], hbuf[2];
  q15_t* w = nullptr;
  q15_t* h = nullptr;
  q15_t* phi = nullptr;
  q15_t* psi = nullptr;
  std::vector<q15_t> err;

  std::vector<std::uint32_t> nb_row, nb_col;
  std::vector<std::int32_t> nb_c;   // Q15 in [0, 32768], columns sum to 32768
  std::vector<std::int32_t> nb_c0;  // as built (network.drop_link changes nb_c)
  bool pairs16 = true;              // every nb_c < 32768 (fits int16: the SSE2 combine)
  bool identity = false;            // every column is c_kk = 32768 alone: the combine copies φ to w
  std::uint64_t combines = 0;       // since the reset (network.drop_link's steps)

  std::size_t until_slow = 0, until_combine = 0;
  std::uint64_t samples = 0, blocks = 0;

  q15_t mu1 = 0, mu2 = 0;
  std::uint32_t gamma_q32 = 0;      // γ·2^32
  std::int64_t lam1 = 0, lam2 = 0;  // μγ·2^47
  std::int64_t eps_q30 = 1;         // ε·2^30, >= 1
  std::int64_t out_limit = 0;       // |y| limit in output LSBs (> 32767: never)
  q15_t out_clamp = dsp::kQ15Max;   // e, y written within ±out_clamp (limit < 1)
  bool clamp = false;               // false: the limit is full scale or above
  std::int64_t weight_limit2 = 0;   // (‖w‖² + ‖h‖²) limit in weight LSB²
  bool frozen = false, bypass = false;

  std::vector<std::uint32_t> resets;
  std::vector<std::uint64_t> sat, limited;
  std::vector<std::int64_t> acc_e, acc_d;
  platform::SpscQueue<ControlMessage> control;
  platform::SpscQueue<TelemetryRecord> telemetry;

  explicit State(const EngineConfig& c)
      : cfg(c), control(c.control_capacity), telemetry(c.telemetry_capacity ? c.telemetry_capacity : 1) {}

  q15_t* wk(std::size_t k) const noexcept { return w + k * m1; }
  q15_t* hk(std::size_t k) const noexcept { return h + k * m2; }

  void update_leak() noexcept {
    lam1 = dsp::leak_q47(mu1, gamma_q32);
    lam2 = dsp::leak_q47(mu2, gamma_q32);
  }

  void reset_node(std::size_t k) noexcept {
    std::fill_n(wk(k), m1, q15_t{0});
    std::fill_n(hk(k), m2, q15_t{0});
    std::fill_n(phi + k * m1, m1, q15_t{0});
    std::fill_n(psi + k * m2, m2, q15_t{0});
    reg[k].clear();  // histories only: the slow schedule stays on global time
    err[k] = 0;
  }

  void trip(std::size_t k) noexcept {
    reset_node(k);
    ++resets[k];
    if (cfg.telemetry_capacity) detail::report_divergence(telemetry, k, blocks, resets[k]);
  }

  void set_mu(int branch, double value) noexcept {
    if (mu_to_q15(value, branch == 0 ? mu1 : mu2)) update_leak();
  }

  void drain_control() noexcept { detail::drain_control(*this, control); }

  const q15_t* fast_regressor(std::size_t k) const noexcept {
    return filtered ? reg[k].filtered_fast() : reg[k].fast();
  }
  const q15_t* slow_regressor(std::size_t k) const noexcept {
    return filtered ? reg[k].filtered_slow() : reg[k].slow();
  }

  void adapt_diffusion() noexcept {
    // An identity combination (one node, or isolated nodes) gives
    // w = sat16(round(2^15·φ / 2^15)) = φ bit for bit: adapt in place.
    q15_t* const out_w = identity ? w : phi;
    q15_t* const out_h = identity ? h : psi;
    for (std::size_t k = 0; k < n; ++k) {
      const q15_t* rf = fast_regressor(k);
      const q15_t* rs = slow_regressor(k);
      dsp::LmsStepQ15 s1, s2;
      if (cfg.normalized) {
        const std::int64_t power = dsp::energy_q15(rf, m1) + dsp::energy_q15(rs, m2);
        s1 = dsp::nlms_step_q15(mu1, err[k], power, eps_q30, lam1, p);
        s2 = dsp::nlms_step_q15(mu2, err[k], power, eps_q30, lam2, p);
      } else {
        s1 = dsp::lms_step_q15(mu1, err[k], lam1, p);
        s2 = dsp::lms_step_q15(mu2, err[k], lam2, p);
      }
      dsp::lms_update_q15_fast(out_w + k * m1, wk(k), rf, m1, s1);
      dsp::lms_update_q15_fast(out_h + k * m2, hk(k), rs, m2, s2);
    }
    if (identity) {
      until_combine = until_combine != 0 ? until_combine - 1 : cfg.combine_every - 1;
      return;
    }
    if (!detail::combine_due(until_combine, cfg.combine_every, w, phi, h, psi)) return;
    if (!cfg.drop_links.empty()) apply_drops();
    ++combines;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t b = nb_row[k], cnt = nb_row[k + 1] - nb_row[k];
      combine_columns_q15(wk(k), m1, phi, m1, nb_col.data() + b, nb_c.data() + b, cnt, pairs16);
      combine_columns_q15(hk(k), m2, psi, m2, nb_col.data() + b, nb_c.data() + b, cnt, pairs16);
    }
  }

  /// network.drop_link at this combine: node k's integer weight c_lk moves
  /// to c_kk, as a networked Q15 node reassigns a lost neighbour's, so the
  /// column still sums to exactly 2^15 (c_kk = 2^15 is representable; the
  /// SSE2 pairs then give way to the int32 combine).
  void apply_drops() noexcept {
    for (const DroppedLink& d : cfg.drop_links) {
      if (d.step != combines) continue;
      std::size_t self = nb_row[d.node + 1], other = nb_row[d.node + 1];
      for (std::uint32_t j = nb_row[d.node]; j < nb_row[d.node + 1]; ++j) {
        if (nb_col[j] == d.node) self = j;
        if (nb_col[j] == d.neighbour) other = j;
      }
      if (other == nb_row[d.node + 1] || self == nb_row[d.node + 1]) continue;  // not a neighbour
      nb_c[self] += nb_c[other];
      nb_c[other] = 0;
      pairs16 = pairs16 && nb_c[self] < 32768;
    }
  }

  /// The output limit below full scale on everything written (as Engine<T>).
  void limit_outputs(const BlockIoQ15& io) noexcept {
    const q15_t lo = static_cast<q15_t>(-out_clamp);
    for (std::size_t k = 0; k < n; ++k) {
      if (io.e) limited[k] += detail::clamp_output(io.e.channel(k), io.frames, lo, out_clamp);
      if (io.y) limited[k] += detail::clamp_output(io.y.channel(k), io.frames, lo, out_clamp);
    }
  }

  std::int64_t weight_norm2(std::size_t k) const noexcept {
    return dsp::energy_q15(wk(k), m1) + dsp::energy_q15(hk(k), m2);
  }

  /// The coupled plant (fxdmlms, none) at frame i: every node's output from
  /// the shared x, then every mic's error from every output; the own-path
  /// regressors. With the cross paths zero this is the decoupled frame.
  void step_coupled(const BlockIoQ15& io, std::size_t i) noexcept {
    const q15_t x = io.x.channel(0)[i];
    for (std::size_t k = 0; k < n; ++k) {
      reg[k].step(x, x);
      std::int64_t yw = bypass ? 0 : dsp::lms_output_wide_q15(wk(k), reg[k].fast(), m1, hk(k), reg[k].slow(), m2, p);
      if (yw > out_limit || yw < -out_limit) {
        trip(k);
        yw = 0;
      }
      sat[k] += (yw > dsp::kQ15Max || yw < dsp::kQ15Min) ? 1u : 0u;
      yq[k] = dsp::sat16(yw);
      if (io.y) io.y.channel(k)[i] = yq[k];
    }
    for (std::size_t l = 0; l < n; ++l) {
      const q15_t d = io.d ? io.d.channel(l)[i] : q15_t{0};
      std::int32_t ew = d;
      if (cfg.mode == Mode::anc_offline)
        for (std::size_t k = 0; k < n; ++k) ew -= plant[l * n + k].step(yq[k]);
      const bool saturated = ew > dsp::kQ15Max || ew < dsp::kQ15Min;
      const q15_t e = dsp::sat16(ew);
      sat[l] += saturated ? 1u : 0u;
      err[l] = e;
      if (io.e) io.e.channel(l)[i] = e;
      acc_e[l] += std::int32_t{e} * e;
      acc_d[l] += std::int32_t{d} * d;
    }
  }

  void process(const BlockIoQ15& io) noexcept {
    std::chrono::steady_clock::time_point t0{};
    if (cfg.measure_time) t0 = std::chrono::steady_clock::now();
    drain_control();
    std::fill(acc_e.begin(), acc_e.end(), 0);
    std::fill(acc_d.begin(), acc_d.end(), 0);

    for (std::size_t i = 0; i < io.frames; ++i) {
      const bool slow_instant = (until_slow == 0);
      until_slow = slow_instant ? cfg.decimation - 1 : until_slow - 1;
      const bool adapt = !frozen && !bypass && (cfg.update == Update::every_sample || slow_instant);

      if (coupled) {
        step_coupled(io, i);
        if (adapt) adapt_diffusion();
        continue;
      }
      for (std::size_t k = 0; k < n; ++k) {
        const q15_t x = io.x.channel(k)[i];
        const q15_t d = io.d ? io.d.channel(k)[i] : q15_t{0};
        const q15_t s = cfg.separate_slow_input ? io.slow.channel(k)[i] : x;
        reg[k].step(x, s);
        std::int64_t yw = bypass ? 0 : dsp::lms_output_wide_q15(wk(k), reg[k].fast(), m1, hk(k), reg[k].slow(), m2, p);
        if (yw > out_limit || yw < -out_limit) {
          trip(k);
          yw = 0;
        }
        bool saturated = yw > dsp::kQ15Max || yw < dsp::kQ15Min;
        const q15_t y = dsp::sat16(yw);
        std::int32_t ew;
        switch (cfg.mode) {
          case Mode::estimation:
            ew = std::int32_t{d} - y;
            break;
          case Mode::anc_offline:
            ew = std::int32_t{d} - plant[k].step(y);
            break;
          default:
            ew = d;
            break;  // anc_live: d carries the measured error
        }
        saturated = saturated || ew > dsp::kQ15Max || ew < dsp::kQ15Min;
        const q15_t e = dsp::sat16(ew);
        sat[k] += saturated ? 1u : 0u;
        err[k] = e;
        if (io.e) io.e.channel(k)[i] = e;
        if (io.y) io.y.channel(k)[i] = y;
        acc_e[k] += std::int32_t{e} * e;
        acc_d[k] += std::int32_t{d} * d;
      }
      if (adapt) adapt_diffusion();
    }

    if (clamp) limit_outputs(io);
    for (std::size_t k = 0; k < n; ++k)
      if (weight_norm2(k) > weight_limit2) trip(k);
    samples += io.frames;
    if (cfg.telemetry_capacity) {  // block rate: conversion to real units
      float us = 0.f;
      if (cfg.measure_time)
        us = std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count();
      const double inv = io.frames ? 1.0 / (static_cast<double>(io.frames) * 1073741824.0) : 0.0;
      const double wl = std::ldexp(1.0, p - 15);
      for (std::size_t k = 0; k < n; ++k) {
        TelemetryRecord r;
        r.node = static_cast<std::uint32_t>(k);
        r.block = blocks;
        r.error_power = static_cast<float>(static_cast<double>(acc_e[k]) * inv);
        r.disturbance_power = static_cast<float>(static_cast<double>(acc_d[k]) * inv);
        r.weight_norm = static_cast<float>(std::sqrt(static_cast<double>(weight_norm2(k))) * wl);
        r.compute_us = us;
        r.resets = resets[k];
        (void)telemetry.try_push(r);
      }
    }
    ++blocks;
  }
};

EngineQ15::EngineQ15(const EngineConfig& config) {
  validate_config(config, SampleFormat::q15);
  auto s = std::make_unique<State>(config);
  State& st = *s;
  const EngineConfig& c = st.cfg;
  st.n = c.nodes;
  st.m1 = c.fast_taps;
  st.m2 = c.slow_taps;
  st.p = c.q15_post_shift;
  st.filtered = c.mode != Mode::estimation;
  if (!mu_to_q15(c.mu_fast, st.mu1)) bad("filter.mu_fast does not fit Q15");
  if (!mu_to_q15(c.mu_slow, st.mu2)) bad("filter.mu_slow does not fit Q15");
  st.gamma_q32 = static_cast<std::uint32_t>(std::min(std::llround(std::ldexp(c.leakage, 32)), 0xffffffffll));
  st.update_leak();
  st.eps_q30 = std::max<std::int64_t>(1, std::llround(std::ldexp(c.epsilon, 30)));
  // Watchdog limits in integer units; a limit beyond the representable range never trips.
  // The wide output (before saturation) is compared, so a limit above full
  // scale still catches a runaway controller.
  const double out_lsb = std::ldexp(c.watchdog_output_limit, 15);
  // At or above full scale the output saturates at the int16 rails and never
  // trips the watchdog (the int16 weights bound it); below, beyond it trips.
  st.out_limit =
      c.watchdog_output_limit >= 1.0 ? std::numeric_limits<std::int64_t>::max() : static_cast<std::int64_t>(out_lsb);
  // Below full scale the written e, y are clamped to the limit, rounded down
  // to a whole LSB; at or above it the int16 range is the limit.
  st.clamp = c.watchdog_output_limit < 1.0;
  if (st.clamp) st.out_clamp = static_cast<q15_t>(std::floor(std::min(out_lsb, 32767.0)));
  const double wl2 = std::ldexp(c.watchdog_weight_limit * c.watchdog_weight_limit, 2 * (15 - st.p));
  st.weight_limit2 = wl2 > 9.0e18 ? std::numeric_limits<std::int64_t>::max() : static_cast<std::int64_t>(wl2);

  const std::vector<double> dec = decimator_taps_for(c);
  st.dec_taps.assign(dec.size(), 0);
  if (c.decimator_coeffs.empty()) {
    // The default design may have a tap of exactly 1 (Δ = 1 is a pure delay):
    // clamp to 1 − 2^−15 (a −0.0003 dB gain error) rather than refuse it.
    for (std::size_t i = 0; i < dec.size(); ++i) {
      bool ok = true;
      st.dec_taps[i] = dsp::to_q15(dec[i], ok);
    }
  } else {
    to_q15_taps(dec, st.dec_taps.data());
  }
  st.coupled = c.coupled();
  if (st.coupled) {  // fxdmlms, none (validated): node k's model is its own path ŝ_kk
    const auto& model = c.secondary_model_matrix.empty() ? c.secondary_matrix : c.secondary_model_matrix;
    std::vector<std::vector<double>> own;
    for (std::size_t k = 0; k < st.n; ++k) own.push_back(model[k * st.n + k]);
    st.ls_model = detail::longest(own);
    st.model_taps = per_node_q15(own, st.n, st.ls_model);
    if (c.mode == Mode::anc_offline) {
      st.ls_plant = detail::longest(c.secondary_matrix);
      st.plant_taps = per_node_q15(c.secondary_matrix, st.n * st.n, st.ls_plant);
    }
  } else if (st.filtered) {
    const auto& model = c.secondary_model.empty() ? c.secondary : c.secondary_model;
    st.ls_model = detail::longest(model);
    st.model_taps = per_node_q15(model, st.n, st.ls_model);
  }
  if (c.mode == Mode::anc_offline && !st.coupled) {
    st.ls_plant = detail::longest(c.secondary);
    st.plant_taps = per_node_q15(c.secondary, st.n, st.ls_plant);
  }

  detail::build_node_units(st, c);
  if (st.coupled) {
    st.yq.assign(st.n, 0);
    if (c.mode == Mode::anc_offline) {  // N² plant paths (build_node_units made N)
      const std::size_t per_fir = dsp::FirQ15::state_size(st.ls_plant);
      st.plant.clear();
      st.plant_storage.assign(per_fir * st.n * st.n, 0);
      st.plant.reserve(st.n * st.n);
      for (std::size_t lk = 0; lk < st.n * st.n; ++lk)
        st.plant.emplace_back(std::span<const q15_t>(st.plant_taps).subspan(lk * st.ls_plant, st.ls_plant),
                              std::span<q15_t>(st.plant_storage).subspan(lk * per_fir, per_fir));
    }
  }
  st.resets.assign(st.n, 0);
  st.sat.assign(st.n, 0);
  st.limited.assign(st.n, 0);
  st.acc_e.assign(st.n, 0);
  st.acc_d.assign(st.n, 0);

  // Combination: quantize each column (largest remainder), keep the non-zeros.
  st.nb_row.assign(st.n + 1, 0);
  std::vector<double> col(st.n);
  std::vector<std::int32_t> qcol(st.n);
  for (std::size_t k = 0; k < st.n; ++k) {
    for (std::size_t l = 0; l < st.n; ++l)
      col[l] =
          st.coupled && c.algorithm == Algorithm::none ? (l == k ? 1.0 : 0.0) : detail::combination_weight(c, l, k);
    if (!dsp::quantize_column_q15(col.data(), st.n, qcol.data()))
      bad("network: combination column " + std::to_string(k) + " must be non-negative and sum to 1");
    for (std::size_t l = 0; l < st.n; ++l) {
      if (qcol[l] != 0) {
        st.nb_col.push_back(static_cast<std::uint32_t>(l));
        st.nb_c.push_back(qcol[l]);
      }
    }
    st.nb_row[k + 1] = static_cast<std::uint32_t>(st.nb_col.size());
  }
  st.identity = true;
  for (std::size_t k = 0; k < st.n; ++k)
    st.identity = st.identity && st.nb_row[k + 1] - st.nb_row[k] == 1 && st.nb_col[st.nb_row[k]] == k &&
                  st.nb_c[st.nb_row[k]] == dsp::kQ15One;
  st.nb_c0 = st.nb_c;
  s_ = std::move(s);
  reset();
}

EngineQ15::~EngineQ15() = default;

ANC_REALTIME void EngineQ15::process(const BlockIoQ15& io) noexcept { s_->process(io); }

void EngineQ15::reset() noexcept {
  State& st = *s_;
  for (std::size_t k = 0; k < st.n; ++k) st.reset_node(k);
  for (auto& r : st.reg) r.reset();
  for (auto& p : st.plant) p.reset();
  st.until_slow = st.cfg.phase;
  st.until_combine = st.cfg.combine_every - 1;
  st.nb_c = st.nb_c0;
  st.pairs16 = true;
  for (const std::int32_t v : st.nb_c) st.pairs16 = st.pairs16 && v < 32768;
  st.combines = 0;
  st.samples = 0;
  st.blocks = 0;
}

std::size_t EngineQ15::frames_to_combine() const noexcept {
  const State& st = *s_;
  if (st.frozen || st.bypass) return SIZE_MAX;
  if (st.cfg.update == Update::every_sample) return st.until_combine + 1;
  return st.until_slow + st.until_combine * st.cfg.decimation + 1;
}

ANC_REALTIME bool EngineQ15::load_weights(std::size_t k, std::span<const std::int16_t> w,
                                          std::span<const std::int16_t> h) noexcept {
  State& st = *s_;
  if (k >= st.n || w.size() != st.m1 || h.size() != st.m2) return false;
  std::copy(w.begin(), w.end(), st.wk(k));
  std::copy(h.begin(), h.end(), st.hk(k));
  return true;
}

platform::SpscQueue<ControlMessage>& EngineQ15::control() noexcept { return s_->control; }
platform::SpscQueue<TelemetryRecord>& EngineQ15::telemetry() noexcept { return s_->telemetry; }
const EngineConfig& EngineQ15::config() const noexcept { return s_->cfg; }
std::span<const std::int16_t> EngineQ15::fast_weights(std::size_t k) const noexcept { return {s_->wk(k), s_->m1}; }
std::span<const std::int16_t> EngineQ15::slow_weights(std::size_t k) const noexcept { return {s_->hk(k), s_->m2}; }
std::span<const std::int16_t> EngineQ15::decimator_taps() const noexcept { return s_->dec_taps; }
int EngineQ15::post_shift() const noexcept { return s_->p; }
double EngineQ15::weight_lsb() const noexcept { return std::ldexp(1.0, s_->p - 15); }
double EngineQ15::decimator_group_delay() const noexcept { return 0.5 * static_cast<double>(s_->dec_taps.size() - 1); }
std::uint32_t EngineQ15::watchdog_resets(std::size_t k) const noexcept { return s_->resets[k]; }
std::uint64_t EngineQ15::saturations(std::size_t k) const noexcept { return s_->sat[k]; }
std::uint64_t EngineQ15::limited_samples(std::size_t k) const noexcept { return s_->limited[k]; }
std::uint64_t EngineQ15::samples_processed() const noexcept { return s_->samples; }

}  // namespace anc
