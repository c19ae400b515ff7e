// SPDX-License-Identifier: Apache-2.0
// A naive double-precision model of DMLMS / FxDMLMS, written straight from the
// formulas of SPEC §2–§5 and independently of the engine: whole signals are
// kept, every regressor entry and every convolution is recomputed from its
// definition at every sample, and nothing is incremental. Tests compare the
// engine against it.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "anc/engine/engine.hpp"

namespace anc::test {

struct ReferenceModel {
  using Vec = std::vector<double>;
  EngineConfig c;
  Vec b;                       // decimator taps
  std::vector<Vec> s, shat;    // plant and model per node
  std::vector<Vec> x, src, d;  // inputs per node (whole signals)
  std::vector<Vec> u;          // slow samples per node
  std::vector<Vec> y, e;       // outputs per node
  std::vector<Vec> w, h;       // weights per node
  std::size_t adaptations = 0;

  ReferenceModel(const EngineConfig& cfg, const std::vector<double>& dec) : c(cfg), b(dec) {
    const std::size_t n = c.nodes;
    x.resize(n), src.resize(n), d.resize(n), u.resize(n), y.resize(n), e.resize(n);
    w.assign(n, Vec(c.fast_taps, 0.0));
    h.assign(n, Vec(c.slow_taps, 0.0));
    for (std::size_t k = 0; k < n; ++k) {
      if (!c.secondary.empty()) s.push_back(c.secondary.size() == 1 ? c.secondary[0] : c.secondary[k]);
      const auto& m = c.secondary_model.empty() ? c.secondary : c.secondary_model;
      if (!m.empty()) shat.push_back(m.size() == 1 ? m[0] : m[k]);
    }
  }

  static double at(const Vec& v, long t) { return (t < 0 || t >= static_cast<long>(v.size())) ? 0.0 : v[t]; }
  long slow_index(long t) const {  // m(t)
    const long D = static_cast<long>(c.decimation), ph = static_cast<long>(c.phase);
    return t < ph ? -1 : (t - ph) / D;
  }
  double ubar(std::size_t k, long t) const { return t < 0 ? 0.0 : at(u[k], slow_index(t)); }

  Vec fast_reg(std::size_t k, long t) const {
    Vec r(c.fast_taps);
    for (std::size_t i = 0; i < c.fast_taps; ++i) r[i] = at(x[k], t - static_cast<long>(i));
    return r;
  }
  Vec slow_reg(std::size_t k, long t) const {
    Vec r(c.slow_taps);
    for (std::size_t i = 0; i < c.slow_taps; ++i) r[i] = at(u[k], slow_index(t) - static_cast<long>(i));
    return r;
  }
  Vec filtered_fast_reg(std::size_t k, long t) const {
    Vec r(c.fast_taps, 0.0);
    for (std::size_t i = 0; i < c.fast_taps; ++i)
      for (std::size_t j = 0; j < shat[k].size(); ++j) r[i] += shat[k][j] * at(x[k], t - static_cast<long>(i + j));
    return r;
  }
  Vec filtered_slow_reg(std::size_t k, long t) const {
    Vec r(c.slow_taps, 0.0);
    const long D = static_cast<long>(c.decimation);
    for (std::size_t i = 0; i < c.slow_taps; ++i)
      for (std::size_t j = 0; j < shat[k].size(); ++j)
        r[i] += shat[k][j] * ubar(k, t - static_cast<long>(i) * D - static_cast<long>(j));
    return r;
  }
  static double dotv(const Vec& a, const Vec& bb) {
    double acc = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) acc += a[i] * bb[i];
    return acc;
  }

  /// One fast sample: xin/din/sin are per-node inputs at time t = current length.
  void step(const Vec& xin, const Vec& din, const Vec* sin = nullptr) {
    const std::size_t n = c.nodes;
    const long t = static_cast<long>(x[0].size());
    for (std::size_t k = 0; k < n; ++k) {
      x[k].push_back(xin[k]);
      src[k].push_back(sin ? (*sin)[k] : xin[k]);
      d[k].push_back(din[k]);
      const long ph = static_cast<long>(c.phase), D = static_cast<long>(c.decimation);
      if (c.slow_taps > 0 && t >= ph && (t - ph) % D == 0) {
        double acc = 0.0;
        for (std::size_t i = 0; i < b.size(); ++i) acc += b[i] * at(src[k], t - static_cast<long>(i));
        u[k].push_back(acc);
      }
    }
    std::vector<Vec> rf(n), rs(n);
    Vec err(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double yk = dotv(w[k], fast_reg(k, t)) + dotv(h[k], slow_reg(k, t));
      y[k].push_back(yk);
      double ek = 0.0;
      if (c.mode == Mode::estimation) {
        ek = din[k] - yk;
        rf[k] = fast_reg(k, t);
        rs[k] = slow_reg(k, t);
      } else {
        double sy = 0.0;
        for (std::size_t j = 0; j < s[k].size(); ++j) sy += s[k][j] * at(y[k], t - static_cast<long>(j));
        ek = c.mode == Mode::anc_offline ? din[k] - sy : din[k];
        rf[k] = filtered_fast_reg(k, t);
        rs[k] = filtered_slow_reg(k, t);
      }
      e[k].push_back(ek);
      err[k] = ek;
    }
    const bool slow_instant =
        t >= static_cast<long>(c.phase) && (t - static_cast<long>(c.phase)) % static_cast<long>(c.decimation) == 0;
    if (c.update == Update::slow_rate && !slow_instant) return;

    std::vector<Vec> phi(n), psi(n);
    Vec mu1(n), mu2(n);
    for (std::size_t k = 0; k < n; ++k) {
      double scale = 1.0;
      if (c.normalized) scale = 1.0 / (c.epsilon + dotv(rf[k], rf[k]) + dotv(rs[k], rs[k]));
      mu1[k] = c.mu_fast * scale;
      mu2[k] = c.mu_slow * scale;
    }
    if (c.strategy == Strategy::centralized) {
      Vec wn(c.fast_taps), hn(c.slow_taps);
      for (std::size_t i = 0; i < c.fast_taps; ++i) {
        double g = 0.0;
        for (std::size_t k = 0; k < n; ++k) g += mu1[k] * err[k] * rf[k][i];
        wn[i] = (1.0 - c.mu_fast * c.leakage) * w[0][i] + g / static_cast<double>(n);
      }
      for (std::size_t i = 0; i < c.slow_taps; ++i) {
        double g = 0.0;
        for (std::size_t k = 0; k < n; ++k) g += mu2[k] * err[k] * rs[k][i];
        hn[i] = (1.0 - c.mu_slow * c.leakage) * h[0][i] + g / static_cast<double>(n);
      }
      for (std::size_t k = 0; k < n; ++k) w[k] = wn, h[k] = hn;
      return;
    }
    for (std::size_t k = 0; k < n; ++k) {
      phi[k] = w[k];
      psi[k] = h[k];
      for (std::size_t i = 0; i < c.fast_taps; ++i)
        phi[k][i] = (1.0 - c.mu_fast * c.leakage) * w[k][i] + mu1[k] * err[k] * rf[k][i];
      for (std::size_t i = 0; i < c.slow_taps; ++i)
        psi[k][i] = (1.0 - c.mu_slow * c.leakage) * h[k][i] + mu2[k] * err[k] * rs[k][i];
    }
    ++adaptations;
    if (adaptations % c.combine_every != 0) {
      w = phi;
      h = psi;
      return;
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
