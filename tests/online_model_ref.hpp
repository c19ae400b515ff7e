// SPDX-License-Identifier: Apache-2.0
// A naive double-precision model of FxDMLMS with online secondary-path
// modelling (docs/online-modelling.md), written from the formulas and
// independently of the engine: whole signals and the model of every sample
// are kept, every filtered regressor entry and every convolution is
// recomputed from its definition, nothing is incremental. Diffusion,
// update = every_sample, combine_every = 1, plain or NLMS controller.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"

namespace anc::test {

struct OnlineReferenceModel {
  using Vec = std::vector<double>;
  EngineConfig c;
  std::size_t L = 0;
  Vec b;
  std::vector<Vec> s, s_new;         // plant before and after the change
  std::vector<std::vector<Vec>> sh;  // sh[k][t] = ŝ_k(t), the model used at sample t
  std::vector<Vec> x, u, y, g, e, ehat;
  std::vector<Vec> w, h;
  std::vector<Rng> rng;
  Vec rms, pe, pehat;

  OnlineReferenceModel(const EngineConfig& cfg, const Vec& dec) : c(cfg), b(dec) {
    const std::size_t n = c.nodes;
    L = online_model_taps(c);
    const auto row = [&](const std::vector<Vec>& r, std::size_t k) { return r.size() == 1 ? r[0] : r[k]; };
    for (std::size_t k = 0; k < n; ++k) {
      s.push_back(row(c.secondary, k));
      if (c.plant_change.enabled()) s_new.push_back(row(c.plant_change.secondary, k));
      Vec m = row(c.secondary_model.empty() ? c.secondary : c.secondary_model, k);
      m.resize(L, 0.0);
      sh.push_back({m});
      rng.emplace_back(c.online.seed, k);
    }
    x.resize(n), u.resize(n), y.resize(n), g.resize(n), e.resize(n), ehat.resize(n);
    w.assign(n, Vec(c.fast_taps, 0.0));
    h.assign(n, Vec(c.slow_taps, 0.0));
    rms.assign(n, c.online.noise_rms);
    pe.assign(n, 0.0);
    pehat.assign(n, 0.0);
  }

  static double at(const Vec& v, long t) { return (t < 0 || t >= static_cast<long>(v.size())) ? 0.0 : v[t]; }
  long slow_index(long t) const {
    const long D = static_cast<long>(c.decimation), ph = static_cast<long>(c.phase);
    return t < ph ? -1 : (t - ph) / D;
  }
  double ubar(std::size_t k, long t) const { return t < 0 ? 0.0 : at(u[k], slow_index(t)); }
  const Vec& model_at(std::size_t k, long t) const { return sh[k][static_cast<std::size_t>(t)]; }

  /// x'_i at time t: every entry with ŝ(t) (recompute) or entry i with
  /// ŝ(t − i), the model of the sample it entered at (transient).
  double xf(std::size_t k, long t, std::size_t i) const {
    const long ti = t - static_cast<long>(i);
    if (ti < 0) return 0.0;
    const bool re = c.online.refilter == OnlineModelConfig::Refilter::recompute;
    const Vec& m = model_at(k, re ? t : ti);
    double acc = 0.0;
    for (std::size_t j = 0; j < L; ++j) acc += m[j] * at(x[k], ti - static_cast<long>(j));
    return acc;
  }
  double uf(std::size_t k, long t, std::size_t i) const {
    const long ti = t - static_cast<long>(i * c.decimation);
    if (ti < 0) return 0.0;
    const bool re = c.online.refilter == OnlineModelConfig::Refilter::recompute;
    const Vec& m = model_at(k, re ? t : ti);
    double acc = 0.0;
    for (std::size_t j = 0; j < L; ++j) acc += m[j] * ubar(k, ti - static_cast<long>(j));
    return acc;
  }

  void step(const Vec& xin, const Vec& din) {
    const std::size_t n = c.nodes;
    const long t = static_cast<long>(x[0].size());
    const OnlineModelConfig& o = c.online;
    std::vector<Vec> rf(n, Vec(c.fast_taps)), rs(n, Vec(c.slow_taps));
    Vec err(n);
    for (std::size_t k = 0; k < n; ++k) {
      x[k].push_back(xin[k]);
      const long ph = static_cast<long>(c.phase), D = static_cast<long>(c.decimation);
      if (c.slow_taps > 0 && t >= ph && (t - ph) % D == 0) {
        double acc = 0.0;
        for (std::size_t i = 0; i < b.size(); ++i) acc += b[i] * at(x[k], t - static_cast<long>(i));
        u[k].push_back(acc);
      }
      double yk = 0.0;
      for (std::size_t i = 0; i < c.fast_taps; ++i) yk += w[k][i] * at(x[k], t - static_cast<long>(i));
      for (std::size_t i = 0; i < c.slow_taps; ++i) yk += h[k][i] * at(u[k], slow_index(t) - static_cast<long>(i));
      y[k].push_back(yk);
      g[k].push_back(rms[k] * rng[k].gaussian());
      const bool changed = c.plant_change.enabled() && static_cast<std::uint64_t>(t) >= c.plant_change.at;
      const Vec& sk = changed ? s_new[k] : s[k];
      double sy = 0.0;
      for (std::size_t j = 0; j < sk.size(); ++j) {
        const long tj = t - static_cast<long>(j);
        sy += sk[j] * (at(y[k], tj) + at(g[k], tj));
      }
      const double ek = din[k] - sy;
      e[k].push_back(ek);
      const Vec& m = model_at(k, t);
      double mk = 0.0, gg = 0.0;
      for (std::size_t j = 0; j < L; ++j) {
        const double gj = at(g[k], t - static_cast<long>(j));
        mk += m[j] * gj;
        gg += gj * gj;
      }
      const double eh = ek + mk;
      ehat[k].push_back(eh);
      for (std::size_t i = 0; i < c.fast_taps; ++i) rf[k][i] = xf(k, t, i);
      for (std::size_t i = 0; i < c.slow_taps; ++i) rs[k][i] = uf(k, t, i);
      // Powers, step, model update, next RMS.
      pe[k] = o.smoothing * pe[k] + (1.0 - o.smoothing) * ek * ek;
      pehat[k] = o.smoothing * pehat[k] + (1.0 - o.smoothing) * eh * eh;
      double mu = o.mu;
      if (o.method == OnlineMethod::akhtar) {
        const double r = pe[k] > 0.0 ? std::min(1.0, std::max(0.0, pehat[k] / pe[k])) : 1.0;
        mu = r * o.mu_min + (1.0 - r) * o.mu_max;
      }
      if (o.normalized) mu = mu / (c.epsilon + gg);
      Vec next = m;
      for (std::size_t j = 0; j < L; ++j) next[j] = m[j] - mu * eh * at(g[k], t - static_cast<long>(j));
      sh[k].push_back(next);
      if (o.schedule == OnlineModelConfig::Schedule::residual) {
        double norm2 = 0.0;
        for (double v : next) norm2 += v * v;
        const double target = std::pow(10.0, o.noise_ratio_db / 20.0) * std::sqrt(pehat[k]) / std::sqrt(norm2);
        rms[k] = std::min(o.noise_rms, std::max(o.noise_rms_min, target));
      }
      err[k] = o.method == OnlineMethod::akhtar ? eh : ek;
    }
    std::vector<Vec> phi(n), psi(n);
    for (std::size_t k = 0; k < n; ++k) {
      double scale = 1.0;
      if (c.normalized) {
        double p = c.epsilon;
        for (double v : rf[k]) p += v * v;
        for (double v : rs[k]) p += v * v;
        scale = 1.0 / p;
      }
      phi[k] = w[k];
      psi[k] = h[k];
      for (std::size_t i = 0; i < c.fast_taps; ++i) phi[k][i] += c.mu_fast * scale * err[k] * rf[k][i];
      for (std::size_t i = 0; i < c.slow_taps; ++i) psi[k][i] += c.mu_slow * scale * err[k] * rs[k][i];
    }
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < c.fast_taps; ++i) {
        double acc = 0.0;
        for (std::size_t l = 0; l < n; ++l) acc += coef(l, k) * phi[l][i];
        w[k][i] = acc;
      }
      for (std::size_t i = 0; i < c.slow_taps; ++i) {
        double acc = 0.0;
        for (std::size_t l = 0; l < n; ++l) acc += coef(l, k) * psi[l][i];
        h[k][i] = acc;
      }
    }
  }
  double coef(std::size_t l, std::size_t k) const {
    return c.combination.nodes ? c.combination(l, k) : (l == k ? 1.0 : 0.0);
  }
};

}  // namespace anc::test
