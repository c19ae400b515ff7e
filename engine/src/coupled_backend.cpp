// SPDX-License-Identifier: Apache-2.0
// The coupled plant of SPEC §12 and its four controllers (filter.algorithm),
// scalar, every sum in natural tap order:
//
//   y_k(n)  = w_kᵀ x(n) + h_kᵀ u(n)            one shared reference x
//   e_l(n)  = d_l(n) − Σ_k (s_lk ∗ y_k)(n)      every speaker k into mic l
//   x'_lk, u'_lk: x and ū filtered by the model ŝ_lk (§4 with the path s_lk)
//
// The reference x, its decimated slow signal and the held ū are computed
// once and shared; each filtered pair (l, k) that the controller needs and
// whose model is not all zero keeps its own x' and f histories. A zero
// model or plant row contributes exactly nothing and is skipped, so at
// coupling 0 every controller does exactly the arithmetic of its decoupled
// counterpart:
//   fxdmlms  the reference backend's FxDMLMS (adapt, combine_every, combine
//            in the same order), on x'_kk, u'_kk;
//   none     the same with the identity combination;
//   multichannel  φ_k = (1 − μ1γ) w_k, then φ_k += (μ1/N)·μ'_lk·e_l x'_lk
//            for every mic l in ascending order (μ'_lk: 1, or the NLMS
//            1/(ε + ‖x'_lk‖² + ‖u'_lk‖²)); w_k ← φ_k;
//   adfxlms  node k holds a copy ψ_k,l of every controller l with a_kl ≠ 0
//            (the combination's pattern), adapted at every step by
//            ψ_k,l ← (1 − μγ) ψ_k,l + μ·μ'_kl·e_k x'_kl; at every
//            combine_every-th step node l combines w_l = Σ_k a_kl ψ_k,l (k
//            ascending) and every copy of l is set back to w_l. Between
//            exchanges node l drives its loudspeaker with the w_l of its
//            last combine.
//
// Real-time: everything is allocated at construction; process(),
// reset_node() and reset_all() allocate nothing, lock nothing and throw
// nothing.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "anc/dsp/decimator.hpp"
#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/kernels.hpp"
#include "backend.hpp"
#include "engine_common.hpp"

namespace anc::detail {
namespace {

template <class T>
bool all_zero(const T* v, std::size_t len) {
  return std::all_of(v, v + len, [](T t) { return t == T{}; });
}

template <class T>
class CoupledBackend final : public Backend<T> {
  using Line = dsp::DelayLine<T>;

 public:
  explicit CoupledBackend(const BackendInputs<T>& in)
      : cfg(*in.cfg),
        acc_e(in.acc_e),
        acc_d(in.acc_d),
        n(cfg.nodes),
        m1(cfg.fast_taps),
        m2(cfg.slow_taps),
        ls_model(in.ls_model),
        ls_plant(in.ls_plant),
        dec_taps(in.dec_taps.begin(), in.dec_taps.end()),
        model_taps(in.model_taps.begin(), in.model_taps.end()),
        plant_taps(in.plant_taps.begin(), in.plant_taps.end()) {
    build_combination();
    build_pairs();
    for (int b = 0; b < 2; ++b) {
      wbuf[b].assign(n * m1, T{});
      hbuf[b].assign(n * m2, T{});
    }
    w = wbuf[0].data();
    phi = wbuf[1].data();
    h = hbuf[0].data();
    psi = hbuf[1].data();
    if (cfg.algorithm == Algorithm::adfxlms) {
      cw.assign(nb_col.size() * m1, T{});
      ch.assign(nb_col.size() * m2, T{});
    }
    err.assign(n, T{});
    zeros.assign(std::max<std::size_t>({m1, m2, 1}), T{});
  }

  void process(const BlockIo<T>& io, BlockSched<T>& sched) noexcept override {
    const T out_limit = static_cast<T>(cfg.watchdog_output_limit);
    std::size_t& until_slow = *sched.until_slow;
    for (std::size_t i = 0; i < io.frames; ++i) {
      const bool slow_instant = (until_slow == 0);
      until_slow = slow_instant ? cfg.decimation - 1 : until_slow - 1;
      const bool adapt = !sched.frozen && !sched.bypass && (cfg.update == Update::every_sample || slow_instant);
      step_frame(io, sched, i, out_limit);
      if (!adapt) continue;
      switch (cfg.algorithm) {
        case Algorithm::fxdmlms:
        case Algorithm::none:
          adapt_diffusion(sched);
          break;
        case Algorithm::multichannel:
          adapt_multichannel(sched);
          break;
        case Algorithm::adfxlms:
          adapt_augmented(sched);
          break;
      }
    }
  }

  void reset_node(std::size_t k) noexcept override {
    std::fill_n(wk(k), m1, T{});
    std::fill_n(hk(k), m2, T{});
    std::fill_n(phi + k * m1, m1, T{});
    std::fill_n(psi + k * m2, m2, T{});
    err[k] = T{};
    if (cfg.algorithm != Algorithm::adfxlms) return;
    // The copies of controller k go to zero with it; node k's copies of its
    // neighbours restart from their current controllers.
    for (std::size_t l = 0; l < n; ++l)
      for (std::uint32_t j = nb_row[l]; j < nb_row[l + 1]; ++j) {
        if (l == k) {
          std::fill_n(cw.data() + j * m1, m1, T{});
          std::fill_n(ch.data() + j * m2, m2, T{});
        } else if (nb_col[j] == k) {
          std::copy_n(wk(l), m1, cw.data() + j * m1);
          std::copy_n(hk(l), m2, ch.data() + j * m2);
        }
      }
  }

  void reset_all() noexcept override {
    for (std::size_t k = 0; k < n; ++k) reset_node(k);
    std::fill(cw.begin(), cw.end(), T{});
    std::fill(ch.begin(), ch.end(), T{});
    xline.reset();
    uline.reset();
    ubar.reset();
    dec.reset();
    held = T{};
    for (Pair& p : pairs) {
      p.xf.reset();
      p.f.reset();
      std::fill_n(p.uf, m2, T{});
    }
    for (Line& y : yline) y.reset();
  }

  std::span<const T> weights(std::size_t k, bool slow) const noexcept override {
    return {slow ? hk(k) : wk(k), slow ? m2 : m1};
  }
  T weight_energy(std::size_t k) const noexcept override { return dsp::energy(wk(k), m1) + dsp::energy(hk(k), m2); }
  const char* name() const noexcept override { return "coupled-reference"; }

 private:
  static constexpr std::int32_t kAbsent = -1;

  /// One filtered pair (mic l, speaker k): x'_lk and u'_lk.
  struct Pair {
    const T* model = nullptr;
    Line xf, f;
    T* uf = nullptr;
  };

  const EngineConfig& cfg;
  double* acc_e;
  double* acc_d;
  std::size_t n, m1, m2, ls_model, ls_plant;
  std::vector<T> dec_taps, model_taps, plant_taps;

  // The shared reference: x history (max(M1, Ls)), slow history u (M2), the
  // held ū history (Ls), the decimator.
  std::vector<T> storage;
  Line xline, uline, ubar;
  dsp::PolyphaseDecimator<T> dec;
  T held{};

  std::vector<Pair> pairs;
  std::vector<std::int32_t> pair_of;   // n²: index into pairs of (l, k), or kAbsent
  std::vector<std::uint8_t> plant_on;  // n²: s_lk not all zero
  std::vector<Line> yline;             // y_k history (ls_plant), the plant's input
  std::vector<T> zeros;                // the regressor of an absent pair

  // Combination in CSR form: for node k, entries [row[k], row[k+1]) of (col, c) = (l, c_lk).
  std::vector<std::uint32_t> nb_row, nb_col;
  std::vector<T> nb_c;

  std::vector<T> wbuf[2], hbuf[2];
  T* w = nullptr;
  T* h = nullptr;
  T* phi = nullptr;
  T* psi = nullptr;
  // adfxlms: the copy ψ_k,l of controller l held by node k sits at the CSR
  // entry j of (row l, col k): cw[j·m1], ch[j·m2].
  std::vector<T> cw, ch;
  std::vector<T> err;

  T* wk(std::size_t k) const noexcept { return w + k * m1; }
  T* hk(std::size_t k) const noexcept { return h + k * m2; }

  void build_combination() {
    nb_row.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t l = 0; l < n; ++l) {
        const double cv = cfg.algorithm == Algorithm::none ? (l == k ? 1.0 : 0.0) : combination_weight(cfg, l, k);
        if (cv != 0.0) {
          nb_col.push_back(static_cast<std::uint32_t>(l));
          nb_c.push_back(static_cast<T>(cv));
        }
      }
      nb_row[k + 1] = static_cast<std::uint32_t>(nb_col.size());
    }
  }

  /// The pairs (mic l, speaker k) the controller reads.
  bool needed(std::size_t l, std::size_t k) const {
    switch (cfg.algorithm) {
      case Algorithm::fxdmlms:
      case Algorithm::none:
        return l == k;
      case Algorithm::multichannel:
        return true;
      case Algorithm::adfxlms:  // node l's copy of controller k: a_lk ≠ 0
        return combination_weight(cfg, l, k) != 0.0;
    }
    return false;
  }

  void build_pairs() {
    pair_of.assign(n * n, kAbsent);
    std::size_t count = 0;
    for (std::size_t lk = 0; lk < n * n; ++lk)
      if (needed(lk / n, lk % n) && !all_zero(model_taps.data() + lk * ls_model, ls_model))
        pair_of[lk] = static_cast<std::int32_t>(count++);
    plant_on.assign(n * n, 0);
    if (cfg.mode == Mode::anc_offline)
      for (std::size_t lk = 0; lk < n * n; ++lk)
        plant_on[lk] = all_zero(plant_taps.data() + lk * ls_plant, ls_plant) ? 0 : 1;
    const std::size_t fh = m2 == 0 ? 0 : (m2 - 1) * cfg.decimation + 1;
    const std::size_t xh = std::max(m1, ls_model);
    std::size_t size = Line::storage_size(xh) + Line::storage_size(m2) + Line::storage_size(ls_model) +
                       dsp::PolyphaseDecimator<T>::state_size(dec_taps.size());
    size += count * (Line::storage_size(m1) + Line::storage_size(fh) + m2);
    size += n * Line::storage_size(ls_plant);
    storage.assign(size, T{});
    T* p = storage.data();
    const auto take = [&](std::size_t len) {
      std::span<T> s(p, len);
      p += len;
      return s;
    };
    xline = Line(take(Line::storage_size(xh)), xh);
    uline = Line(take(Line::storage_size(m2)), m2);
    ubar = Line(take(Line::storage_size(ls_model)), ls_model);
    dec = dsp::PolyphaseDecimator<T>(dec_taps, cfg.decimation, cfg.phase,
                                     take(dsp::PolyphaseDecimator<T>::state_size(dec_taps.size())));
    pairs.resize(count);
    for (std::size_t lk = 0; lk < n * n; ++lk) {
      if (pair_of[lk] == kAbsent) continue;
      Pair& q = pairs[static_cast<std::size_t>(pair_of[lk])];
      q.model = model_taps.data() + lk * ls_model;
      q.xf = Line(take(Line::storage_size(m1)), m1);
      q.f = Line(take(Line::storage_size(fh)), fh);
      q.uf = take(m2).data();
    }
    yline.reserve(n);
    for (std::size_t k = 0; k < n; ++k) yline.emplace_back(take(Line::storage_size(ls_plant)), ls_plant);
  }

  const T* xf_of(std::size_t lk) const noexcept {
    return pair_of[lk] == kAbsent ? zeros.data() : pairs[static_cast<std::size_t>(pair_of[lk])].xf.window();
  }
  const T* uf_of(std::size_t lk) const noexcept {
    return pair_of[lk] == kAbsent ? zeros.data() : pairs[static_cast<std::size_t>(pair_of[lk])].uf;
  }
  /// μ' of pair (l, k): 1, or 1/(ε + ‖x'_lk‖² + ‖u'_lk‖²).
  T norm_scale(std::size_t lk) const noexcept {
    if (!cfg.normalized) return T(1);
    const T p = dsp::energy(xf_of(lk), m1) + dsp::energy(uf_of(lk), m2);
    return T(1) / (static_cast<T>(cfg.epsilon) + p);
  }

  /// The shared reference, every node's output, the plant and the errors at frame i.
  void step_frame(const BlockIo<T>& io, const BlockSched<T>& sched, std::size_t i, T out_limit) noexcept {
    T x = io.x.channel(0)[i];
    if (!std::isfinite(x)) {  // the shared reference: every node is affected
      for (std::size_t k = 0; k < n; ++k) sched.trip(sched.ctx, k);
      x = T{};
    }
    xline.push(x);
    if (m2 > 0) {
      T u;
      if (dec.push(x, u)) {
        uline.push(u);
        held = u;
      }
    }
    if (m2 > 0) ubar.push(held);
    for (Pair& q : pairs) {
      q.xf.push(dsp::dot(q.model, xline.window(), ls_model));
      if (m2 == 0) continue;
      q.f.push(dsp::dot(q.model, ubar.window(), ls_model));
      const T* f = q.f.window();
      for (std::size_t j = 0; j < m2; ++j) q.uf[j] = f[j * cfg.decimation];
    }
    for (std::size_t k = 0; k < n; ++k) {
      T y = sched.bypass ? T{} : dsp::dot(wk(k), xline.window(), m1) + dsp::dot(hk(k), uline.window(), m2);
      if (!(std::abs(y) <= out_limit)) {  // also catches NaN
        sched.trip(sched.ctx, k);
        y = T{};
      }
      if (cfg.mode == Mode::anc_offline) yline[k].push(y);
      if (io.y) io.y.channel(k)[i] = y;
    }
    for (std::size_t l = 0; l < n; ++l) {
      T d = io.d ? io.d.channel(l)[i] : T{};
      if (!std::isfinite(d)) {
        sched.trip(sched.ctx, l);
        d = T{};
      }
      T e = d;
      if (cfg.mode == Mode::anc_offline) {
        T sy{};
        for (std::size_t k = 0; k < n; ++k)
          if (plant_on[l * n + k])
            sy += dsp::dot(plant_taps.data() + (l * n + k) * ls_plant, yline[k].window(), ls_plant);
        e = d - sy;
      }
      err[l] = e;
      if (io.e) io.e.channel(l)[i] = e;
      acc_e[l] += static_cast<double>(e) * static_cast<double>(e);
      acc_d[l] += static_cast<double>(d) * static_cast<double>(d);
    }
  }

  /// fxdmlms and none: the reference backend's adapt-then-combine on the
  /// own-path regressors.
  void adapt_diffusion(const BlockSched<T>& sched) noexcept {
    const T mu1 = sched.mu1, mu2 = sched.mu2;
    const T keep1 = T(1) - mu1 * static_cast<T>(cfg.leakage);
    const T keep2 = T(1) - mu2 * static_cast<T>(cfg.leakage);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t kk = k * n + k;
      const T scale = norm_scale(kk) * err[k];
      dsp::lms_adapt(phi + k * m1, wk(k), xf_of(kk), keep1, mu1 * scale, m1);
      dsp::lms_adapt(psi + k * m2, hk(k), uf_of(kk), keep2, mu2 * scale, m2);
    }
    if (!combine_due(*sched.until_combine, cfg.combine_every, w, phi, h, psi)) return;
    for (std::size_t k = 0; k < n; ++k) {
      T* wo = wk(k);
      T* ho = hk(k);
      std::fill_n(wo, m1, T{});
      std::fill_n(ho, m2, T{});
      for (std::uint32_t j = nb_row[k]; j < nb_row[k + 1]; ++j) {
        const std::size_t l = nb_col[j];
        dsp::axpy(wo, phi + l * m1, nb_c[j], m1);
        dsp::axpy(ho, psi + l * m2, nb_c[j], m2);
      }
    }
  }

  /// Centralized multichannel FxLMS: every controller on every mic's error.
  void adapt_multichannel(const BlockSched<T>& sched) noexcept {
    const T mu1 = sched.mu1, mu2 = sched.mu2;
    const T keep1 = T(1) - mu1 * static_cast<T>(cfg.leakage);
    const T keep2 = T(1) - mu2 * static_cast<T>(cfg.leakage);
    const T step1 = mu1 / static_cast<T>(n), step2 = mu2 / static_cast<T>(n);
    for (std::size_t k = 0; k < n; ++k) {
      T* pw = phi + k * m1;
      T* ph = psi + k * m2;
      for (std::size_t i = 0; i < m1; ++i) pw[i] = keep1 * wk(k)[i];
      for (std::size_t i = 0; i < m2; ++i) ph[i] = keep2 * hk(k)[i];
      for (std::size_t l = 0; l < n; ++l) {
        const std::size_t lk = l * n + k;
        if (pair_of[lk] == kAbsent) continue;
        const T scale = norm_scale(lk) * err[l];
        dsp::axpy(pw, xf_of(lk), step1 * scale, m1);
        dsp::axpy(ph, uf_of(lk), step2 * scale, m2);
      }
    }
    std::swap(w, phi);
    std::swap(h, psi);
  }

  /// Augmented diffusion FxLMS: adapt every copy, exchange every K-th step.
  void adapt_augmented(const BlockSched<T>& sched) noexcept {
    const T mu1 = sched.mu1, mu2 = sched.mu2;
    const T keep1 = T(1) - mu1 * static_cast<T>(cfg.leakage);
    const T keep2 = T(1) - mu2 * static_cast<T>(cfg.leakage);
    for (std::size_t l = 0; l < n; ++l)
      for (std::uint32_t j = nb_row[l]; j < nb_row[l + 1]; ++j) {
        const std::size_t k = nb_col[j];  // node k's copy of controller l, on e_k through ŝ_kl
        const std::size_t kl = k * n + l;
        T* cwj = cw.data() + j * m1;
        T* chj = ch.data() + j * m2;
        if (pair_of[kl] == kAbsent) {
          dsp::lms_adapt(cwj, cwj, zeros.data(), keep1, T{}, m1);
          dsp::lms_adapt(chj, chj, zeros.data(), keep2, T{}, m2);
          continue;
        }
        const T scale = norm_scale(kl) * err[k];
        dsp::lms_adapt(cwj, cwj, xf_of(kl), keep1, mu1 * scale, m1);
        dsp::lms_adapt(chj, chj, uf_of(kl), keep2, mu2 * scale, m2);
      }
    std::size_t& until = *sched.until_combine;
    if (until != 0) {
      --until;
      return;
    }
    until = cfg.combine_every - 1;
    for (std::size_t l = 0; l < n; ++l) {
      T* wo = wk(l);
      T* ho = hk(l);
      std::fill_n(wo, m1, T{});
      std::fill_n(ho, m2, T{});
      for (std::uint32_t j = nb_row[l]; j < nb_row[l + 1]; ++j) {
        dsp::axpy(wo, cw.data() + j * m1, nb_c[j], m1);
        dsp::axpy(ho, ch.data() + j * m2, nb_c[j], m2);
      }
      for (std::uint32_t j = nb_row[l]; j < nb_row[l + 1]; ++j) {
        std::copy_n(wo, m1, cw.data() + j * m1);
        std::copy_n(ho, m2, ch.data() + j * m2);
      }
    }
  }
};

}  // namespace

template <class T>
std::unique_ptr<Backend<T>> make_coupled_backend(const BackendInputs<T>& in) {
  return std::make_unique<CoupledBackend<T>>(in);
}

template std::unique_ptr<Backend<float>> make_coupled_backend(const BackendInputs<float>&);
template std::unique_ptr<Backend<double>> make_coupled_backend(const BackendInputs<double>&);

}  // namespace anc::detail
