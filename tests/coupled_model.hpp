// SPDX-License-Identifier: Apache-2.0
// A naive double-precision model of the coupled plant and its controllers
// (SPEC §12), written from the formulas and independently of the engine:
// whole signals are kept, every regressor entry and every convolution is
// recomputed from its definition at every sample. Tests compare the coupled
// engine against it.
#pragma once

#include <cstddef>
#include <vector>

#include "anc/engine/engine.hpp"

namespace anc::test {

struct CoupledModel {
  using Vec = std::vector<double>;
  EngineConfig c;
  std::size_t n;
  Vec b;                     // decimator taps
  std::vector<Vec> s, shat;  // N² rows, l·N + k
  Vec x, u;                  // shared reference and its slow samples
  std::vector<Vec> d, y, e;  // per node
  std::vector<Vec> w, h;     // the controllers driving the loudspeakers
  std::vector<Vec> cw, ch;   // adfxlms: copy of controller l held by k at [k·N + l]
  std::size_t adaptations = 0;

  CoupledModel(const EngineConfig& cfg, const Vec& dec) : c(cfg), n(cfg.nodes), b(dec) {
    s = c.secondary_matrix;
    shat = c.secondary_model_matrix.empty() ? c.secondary_matrix : c.secondary_model_matrix;
    d.resize(n), y.resize(n), e.resize(n);
    w.assign(n, Vec(c.fast_taps, 0.0));
    h.assign(n, Vec(c.slow_taps, 0.0));
    cw.assign(n * n, Vec(c.fast_taps, 0.0));
    ch.assign(n * n, Vec(c.slow_taps, 0.0));
  }

  static double at(const Vec& v, long t) { return (t < 0 || t >= static_cast<long>(v.size())) ? 0.0 : v[t]; }
  long m_of(long t) const {
    const long D = static_cast<long>(c.decimation), ph = static_cast<long>(c.phase);
    return t < ph ? -1 : (t - ph) / D;
  }
  double ubar(long t) const { return t < 0 ? 0.0 : at(u, m_of(t)); }
  double a(std::size_t l, std::size_t k) const {  // c_lk
    if (c.algorithm == Algorithm::none) return l == k ? 1.0 : 0.0;
    return c.combination.nodes ? c.combination(l, k) : (l == k ? 1.0 : 0.0);
  }
  /// x'_lk(t) and u'_lk(t): mic l, speaker k.
  Vec xf(std::size_t l, std::size_t k, long t) const {
    Vec r(c.fast_taps, 0.0);
    const Vec& m = shat[l * n + k];
    for (std::size_t i = 0; i < c.fast_taps; ++i)
      for (std::size_t j = 0; j < m.size(); ++j) r[i] += m[j] * at(x, t - static_cast<long>(i + j));
    return r;
  }
  Vec uf(std::size_t l, std::size_t k, long t) const {
    Vec r(c.slow_taps, 0.0);
    const Vec& m = shat[l * n + k];
    const long D = static_cast<long>(c.decimation);
    for (std::size_t i = 0; i < c.slow_taps; ++i)
      for (std::size_t j = 0; j < m.size(); ++j)
        r[i] += m[j] * ubar(t - static_cast<long>(i) * D - static_cast<long>(j));
    return r;
  }
  static double dotv(const Vec& p, const Vec& q) {
    double acc = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) acc += p[i] * q[i];
    return acc;
  }
  double norm(const Vec& rf, const Vec& rs) const {
    return c.normalized ? 1.0 / (c.epsilon + dotv(rf, rf) + dotv(rs, rs)) : 1.0;
  }

  void step(double xin, const Vec& din) {
    const long t = static_cast<long>(x.size());
    x.push_back(xin);
    const long ph = static_cast<long>(c.phase), D = static_cast<long>(c.decimation);
    const bool slow_instant = t >= ph && (t - ph) % D == 0;
    if (c.slow_taps > 0 && slow_instant) {
      double acc = 0.0;
      for (std::size_t i = 0; i < b.size(); ++i) acc += b[i] * at(x, t - static_cast<long>(i));
      u.push_back(acc);
    }
    for (std::size_t k = 0; k < n; ++k) {
      double yk = 0.0;
      for (std::size_t i = 0; i < c.fast_taps; ++i) yk += w[k][i] * at(x, t - static_cast<long>(i));
      for (std::size_t i = 0; i < c.slow_taps; ++i) yk += h[k][i] * at(u, m_of(t) - static_cast<long>(i));
      y[k].push_back(yk);
    }
    for (std::size_t l = 0; l < n; ++l) {
      double sy = 0.0;
      for (std::size_t k = 0; k < n; ++k)
        for (std::size_t j = 0; j < s[l * n + k].size(); ++j)
          sy += s[l * n + k][j] * at(y[k], t - static_cast<long>(j));
      d[l].push_back(din[l]);
      e[l].push_back(din[l] - sy);
    }
    if (c.update == Update::slow_rate && !slow_instant) return;
    const double g1 = 1.0 - c.mu_fast * c.leakage, g2 = 1.0 - c.mu_slow * c.leakage;
    const auto err = [&](std::size_t l) { return e[l].back(); };
    switch (c.algorithm) {
      case Algorithm::fxdmlms:
      case Algorithm::none: {
        std::vector<Vec> phi(n), psi(n);
        for (std::size_t k = 0; k < n; ++k) {
          const Vec rf = xf(k, k, t), rs = uf(k, k, t);
          const double sc = norm(rf, rs) * err(k);
          phi[k] = w[k];
          psi[k] = h[k];
          for (std::size_t i = 0; i < c.fast_taps; ++i) phi[k][i] = g1 * w[k][i] + c.mu_fast * sc * rf[i];
          for (std::size_t i = 0; i < c.slow_taps; ++i) psi[k][i] = g2 * h[k][i] + c.mu_slow * sc * rs[i];
        }
        ++adaptations;
        if (adaptations % c.combine_every != 0) {
          w = phi, h = psi;
          return;
        }
        for (std::size_t k = 0; k < n; ++k) {
          w[k].assign(c.fast_taps, 0.0);
          h[k].assign(c.slow_taps, 0.0);
          for (std::size_t l = 0; l < n; ++l) {
            for (std::size_t i = 0; i < c.fast_taps; ++i) w[k][i] += a(l, k) * phi[l][i];
            for (std::size_t i = 0; i < c.slow_taps; ++i) h[k][i] += a(l, k) * psi[l][i];
          }
        }
        return;
      }
      case Algorithm::multichannel: {
        const double nn = static_cast<double>(n);
        std::vector<Vec> wn = w, hn = h;
        for (std::size_t k = 0; k < n; ++k) {
          for (std::size_t i = 0; i < c.fast_taps; ++i) wn[k][i] = g1 * w[k][i];
          for (std::size_t i = 0; i < c.slow_taps; ++i) hn[k][i] = g2 * h[k][i];
          for (std::size_t l = 0; l < n; ++l) {
            const Vec rf = xf(l, k, t), rs = uf(l, k, t);
            const double sc = norm(rf, rs) * err(l);
            for (std::size_t i = 0; i < c.fast_taps; ++i) wn[k][i] += c.mu_fast / nn * sc * rf[i];
            for (std::size_t i = 0; i < c.slow_taps; ++i) hn[k][i] += c.mu_slow / nn * sc * rs[i];
          }
        }
        w = wn, h = hn;
        return;
      }
      case Algorithm::adfxlms: {
        // adapt: node k, every l with a_kl != 0: ψ_k,l = g φ_k,l + μ μ' e_k x'_kl
        for (std::size_t k = 0; k < n; ++k)
          for (std::size_t l = 0; l < n; ++l) {
            if (a(k, l) == 0.0) continue;
            const Vec rf = xf(k, l, t), rs = uf(k, l, t);
            const double sc = norm(rf, rs) * err(k);
            Vec& pw = cw[k * n + l];
            Vec& pv = ch[k * n + l];
            for (std::size_t i = 0; i < c.fast_taps; ++i) pw[i] = g1 * pw[i] + c.mu_fast * sc * rf[i];
            for (std::size_t i = 0; i < c.slow_taps; ++i) pv[i] = g2 * pv[i] + c.mu_slow * sc * rs[i];
          }
        ++adaptations;
        if (adaptations % c.combine_every != 0) return;
        // combine at node l, then back to every k
        for (std::size_t l = 0; l < n; ++l) {
          w[l].assign(c.fast_taps, 0.0);
          h[l].assign(c.slow_taps, 0.0);
          for (std::size_t k = 0; k < n; ++k) {
            for (std::size_t i = 0; i < c.fast_taps; ++i) w[l][i] += a(k, l) * cw[k * n + l][i];
            for (std::size_t i = 0; i < c.slow_taps; ++i) h[l][i] += a(k, l) * ch[k * n + l][i];
          }
          for (std::size_t k = 0; k < n; ++k)
            if (a(k, l) != 0.0) cw[k * n + l] = w[l], ch[k * n + l] = h[l];
        }
        return;
      }
    }
  }
};

}  // namespace anc::test
