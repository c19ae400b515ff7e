// SPDX-License-Identifier: Apache-2.0
// liquid-dsp composition of the FxDMLMS network (see peer_liquid.hpp).
#include "peer_liquid.hpp"

#include <liquid/liquid.h>

#include <algorithm>
#include <cstring>
#include <vector>

namespace anc::bench {

struct LiquidNetwork::Impl {
  std::size_t n = 0, m1 = 0, m2 = 0, dlt = 2;
  float mu1 = 0, mu2 = 0;
  std::vector<firdecim_rrrf> dec;
  std::vector<firfilt_rrrf> xf_filt, f_filt, plant;
  // Histories as shift registers, newest first: x (M1), u (M2), x′ (M1),
  // f ((M2 − 1)Δ + 1); the decimator input gathers Δ samples.
  std::vector<float> xh, uh, xfh, fh, dec_in, held, u_gather, w, h, phi, psi, err;
  std::vector<std::size_t> dec_count;
  std::vector<std::uint32_t> row, col;
  std::vector<float> cw;
  std::size_t fl = 0;

  explicit Impl(const EngineConfig& c) {
    n = c.nodes;
    m1 = c.fast_taps;
    m2 = c.slow_taps;
    dlt = c.decimation;
    mu1 = static_cast<float>(c.mu_fast);
    mu2 = static_cast<float>(c.mu_slow);
    fl = (m2 - 1) * dlt + 1;
    const std::vector<double> taps = decimator_taps_for(c);
    std::vector<float> b(taps.begin(), taps.end());
    std::vector<float> s(c.secondary[0].begin(), c.secondary[0].end());
    for (std::size_t k = 0; k < n; ++k) {
      dec.push_back(firdecim_rrrf_create(static_cast<unsigned>(dlt), b.data(), static_cast<unsigned>(b.size())));
      xf_filt.push_back(firfilt_rrrf_create(s.data(), static_cast<unsigned>(s.size())));
      f_filt.push_back(firfilt_rrrf_create(s.data(), static_cast<unsigned>(s.size())));
      plant.push_back(firfilt_rrrf_create(s.data(), static_cast<unsigned>(s.size())));
    }
    xh.assign(n * m1, 0.f);
    uh.assign(n * m2, 0.f);
    xfh.assign(n * m1, 0.f);
    fh.assign(n * fl, 0.f);
    dec_in.assign(n * dlt, 0.f);
    dec_count.assign(n, 0);
    held.assign(n, 0.f);
    u_gather.assign(m2, 0.f);
    w.assign(n * m1, 0.f);
    h.assign(n * m2, 0.f);
    phi.assign(n * m1, 0.f);
    psi.assign(n * m2, 0.f);
    err.assign(n, 0.f);
    row.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t l = 0; l < n; ++l) {
        const double v = c.combination(l, k);
        if (v != 0.0) {
          col.push_back(static_cast<std::uint32_t>(l));
          cw.push_back(static_cast<float>(v));
        }
      }
      row[k + 1] = static_cast<std::uint32_t>(col.size());
    }
  }
  ~Impl() {
    for (auto q : dec) firdecim_rrrf_destroy(q);
    for (auto q : xf_filt) firfilt_rrrf_destroy(q);
    for (auto q : f_filt) firfilt_rrrf_destroy(q);
    for (auto q : plant) firfilt_rrrf_destroy(q);
  }

  static void shift_in(float* hist, std::size_t len, float v) {
    std::memmove(hist + 1, hist, (len - 1) * sizeof(float));
    hist[0] = v;
  }

  void sample(const BlockIo<float>& io, std::size_t i) {
    for (std::size_t k = 0; k < n; ++k) {
      const float x = io.x.channel(k)[i];
      const float d = io.d.channel(k)[i];
      float* xk = &xh[k * m1];
      shift_in(xk, m1, x);
      dec_in[k * dlt + dec_count[k]] = x;
      if (++dec_count[k] == dlt) {
        dec_count[k] = 0;
        float u;
        firdecim_rrrf_execute(dec[k], &dec_in[k * dlt], &u);
        shift_in(&uh[k * m2], m2, u);
        held[k] = u;
      }
      float xf, f;
      firfilt_rrrf_push(xf_filt[k], x);
      firfilt_rrrf_execute(xf_filt[k], &xf);
      shift_in(&xfh[k * m1], m1, xf);
      firfilt_rrrf_push(f_filt[k], held[k]);
      firfilt_rrrf_execute(f_filt[k], &f);
      shift_in(&fh[k * fl], fl, f);
      float y0, y1;
      dotprod_rrrf_run(&w[k * m1], xk, static_cast<unsigned>(m1), &y0);
      dotprod_rrrf_run(&h[k * m2], &uh[k * m2], static_cast<unsigned>(m2), &y1);
      const float y = y0 + y1;
      float sy;
      firfilt_rrrf_push(plant[k], y);
      firfilt_rrrf_execute(plant[k], &sy);
      const float e = d - sy;
      err[k] = e;
      if (io.e) io.e.channel(k)[i] = e;
      if (io.y) io.y.channel(k)[i] = y;
    }
    // Adapt (plain loops), then combine over the neighbours (CSR).
    for (std::size_t k = 0; k < n; ++k) {
      const float s1 = mu1 * err[k], s2 = mu2 * err[k];
      for (std::size_t j = 0; j < m1; ++j) phi[k * m1 + j] = w[k * m1 + j] + s1 * xfh[k * m1 + j];
      for (std::size_t j = 0; j < m2; ++j) psi[k * m2 + j] = h[k * m2 + j] + s2 * fh[k * fl + j * dlt];
    }
    for (std::size_t k = 0; k < n; ++k) {
      float* wk = &w[k * m1];
      float* hk = &h[k * m2];
      std::fill_n(wk, m1, 0.f);
      std::fill_n(hk, m2, 0.f);
      for (std::uint32_t j = row[k]; j < row[k + 1]; ++j) {
        const float cv = cw[j];
        const float* pl = &phi[col[j] * m1];
        const float* ql = &psi[col[j] * m2];
        for (std::size_t t = 0; t < m1; ++t) wk[t] += cv * pl[t];
        for (std::size_t t = 0; t < m2; ++t) hk[t] += cv * ql[t];
      }
    }
  }
};

LiquidNetwork::LiquidNetwork(const EngineConfig& c) : p_(std::make_unique<Impl>(c)) {}
LiquidNetwork::~LiquidNetwork() = default;
void LiquidNetwork::process(const BlockIo<float>& io) noexcept {
  for (std::size_t i = 0; i < io.frames; ++i) p_->sample(io, i);
}

}  // namespace anc::bench
