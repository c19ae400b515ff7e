// SPDX-License-Identifier: Apache-2.0
// Scalar reference model of every Q15 kernel (dsp/q15*.hpp), written apart
// from the optimized code: whole-signal arrays indexed by time instead of
// delay lines, division instead of shifts, explicit clamping, and a sort for
// the largest-remainder quantization. Shared by the gtest suite and the
// cross-check program (tests/q15_crosscheck.cpp), so the Arm build checks the
// kernels against it too. No gtest, no heap beyond std::vector, hosted only.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace q15ref {

using i16 = std::int16_t;
using i64 = std::int64_t;

inline i64 pow2(int s) { return i64{1} << s; }

/// floor(a / 2^s) by integer division (C++ division truncates towards zero).
inline i64 floor_div(i64 a, int s) {
  const i64 d = pow2(s);
  i64 q = a / d;
  if (a % d != 0 && a < 0) q -= 1;
  return q;
}
/// Nearest integer to a / 2^s, ties towards +∞.
inline i64 round_div(i64 a, int s) { return floor_div(a + pow2(s) / 2, s); }

inline i16 clamp16(i64 v) {
  if (v > 32767) return 32767;
  if (v < -32768) return -32768;
  return static_cast<i16>(v);
}

inline i16 at(const std::vector<i16>& x, i64 n) { return n < 0 ? i16{0} : x[static_cast<std::size_t>(n)]; }

/// y(n) = clamp(floor(Σ b_i x(n−i) / 2^15)), the arm_fir_q15 formula.
inline std::vector<i16> fir(const std::vector<i16>& b, const std::vector<i16>& x) {
  std::vector<i16> y(x.size());
  for (std::size_t n = 0; n < x.size(); ++n) {
    i64 acc = 0;
    for (std::size_t i = 0; i < b.size(); ++i) acc += i64{b[i]} * i64{at(x, static_cast<i64>(n) - static_cast<i64>(i))};
    y[n] = clamp16(floor_div(acc, 15));
  }
  return y;
}

/// u(m) = clamp(floor(Σ b_i x(Δm + δ − i) / 2^15)) for every Δm + δ < x.size().
inline std::vector<i16> decimate(const std::vector<i16>& b, std::size_t factor, std::size_t phase,
                                 const std::vector<i16>& x) {
  std::vector<i16> u;
  for (std::size_t n = phase; n < x.size(); n += factor) {
    i64 acc = 0;
    for (std::size_t i = 0; i < b.size(); ++i) acc += i64{b[i]} * i64{at(x, static_cast<i64>(n) - static_cast<i64>(i))};
    u.push_back(clamp16(floor_div(acc, 15)));
  }
  return u;
}

/// All regressors of a two-rate filtered-x state, per fast time n.
struct TwoRate {
  std::vector<std::vector<i16>> fast, slow, ffast, fslow;  // [n][i]
};

inline TwoRate two_rate(std::size_t m1, std::size_t m2, std::size_t factor, std::size_t phase,
                        const std::vector<i16>& dec, const std::vector<i16>& model, const std::vector<i16>& x,
                        const std::vector<i16>& s) {
  const std::size_t len = x.size();
  TwoRate r;
  const std::vector<i16> u = m2 ? decimate(dec, factor, phase, s) : std::vector<i16>{};
  std::vector<i16> ubar(len, 0);  // ū(n) = u(m(n))
  for (std::size_t n = 0; n < len; ++n)
    if (m2 && n >= phase) ubar[n] = u[(n - phase) / factor];
  const std::vector<i16> xf = model.empty() ? std::vector<i16>(len, 0) : fir(model, x);
  const std::vector<i16> f = (model.empty() || m2 == 0) ? std::vector<i16>(len, 0) : fir(model, ubar);
  for (std::size_t n = 0; n < len; ++n) {
    std::vector<i16> a(m1), b(m2), c(m1), d(m2);
    const i64 nn = static_cast<i64>(n);
    for (std::size_t i = 0; i < m1; ++i) {
      a[i] = at(x, nn - static_cast<i64>(i));
      c[i] = at(xf, nn - static_cast<i64>(i));
    }
    const i64 m = n >= phase ? static_cast<i64>((n - phase) / factor) : -1;
    for (std::size_t i = 0; i < m2; ++i) {
      const i64 mi = m - static_cast<i64>(i);
      b[i] = mi < 0 ? i16{0} : u[static_cast<std::size_t>(mi)];
      d[i] = at(f, nn - static_cast<i64>(i * factor));
    }
    r.fast.push_back(a);
    r.slow.push_back(b);
    r.ffast.push_back(c);
    r.fslow.push_back(d);
  }
  return r;
}

/// y = clamp(floor((Σ w x + Σ h u) / 2^(15 − p))).
inline i16 lms_output(const std::vector<i16>& w, const std::vector<i16>& x, const std::vector<i16>& h,
                      const std::vector<i16>& u, int p) {
  i64 acc = 0;
  for (std::size_t i = 0; i < w.size(); ++i) acc += i64{w[i]} * x[i];
  for (std::size_t i = 0; i < h.size(); ++i) acc += i64{h[i]} * u[i];
  return clamp16(floor_div(acc, 15 - p));
}

/// The update shift s: 30 + p (plain) or p + floor(log2(P + ε)) clamped to [1, 47].
inline int update_shift(bool normalized, i64 power, i64 eps, int p) {
  if (!normalized) return 30 + p;
  int k = 0;
  while (k < 62 && pow2(k + 1) <= power + eps) ++k;  // largest k with 2^k <= P + ε
  return std::clamp(p + k, 1, 47);
}

/// φ_i = clamp(w_i + round((μe·r_i − μγ·2^s·w_i) / 2^s)), with μγ·2^s derived
/// from μγ·2^47 = μ·(γ·2^32) by rounding division.
inline std::vector<i16> lms_update(const std::vector<i16>& w, const std::vector<i16>& r, i16 mu, i16 e,
                                   std::uint32_t gamma_q32, int s) {
  const i64 lam47 = i64{mu} * i64{gamma_q32};
  const i64 lam = s >= 47 ? lam47 : round_div(lam47, 47 - s);
  std::vector<i16> out(w.size());
  for (std::size_t i = 0; i < w.size(); ++i)
    out[i] = clamp16(i64{w[i]} + round_div(i64{mu} * e * r[i] - lam * w[i], s));
  return out;
}

/// Largest-remainder quantization of a column to integers summing to 2^15.
inline std::vector<std::int32_t> quantize_column(const std::vector<double>& c) {
  std::vector<std::int32_t> q(c.size());
  std::vector<double> rem(c.size());
  std::int64_t total = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double s = c[i] * 32768.0;
    q[i] = static_cast<std::int32_t>(s);
    rem[i] = s - q[i];
    total += q[i];
  }
  std::vector<std::size_t> order(c.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Largest remainder first, ties by index: a stable sort without
  // std::stable_sort (libstdc++ 12's uses the deprecated get_temporary_buffer,
  // which Clang warns about).
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return rem[a] != rem[b] ? rem[a] > rem[b] : a < b; });
  for (std::size_t j = 0; total < 32768; ++j, ++total) ++q[order[j]];
  return q;
}

/// out_i = clamp(round(Σ_l c_l φ_l[i] / 2^15)).
inline std::vector<i16> combine(const std::vector<std::vector<i16>>& phis, const std::vector<std::int32_t>& c) {
  std::vector<i16> out(phis.empty() ? 0 : phis[0].size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    i64 acc = 0;
    for (std::size_t l = 0; l < phis.size(); ++l) acc += i64{c[l]} * phis[l][i];
    out[i] = clamp16(round_div(acc, 15));
  }
  return out;
}

/// A whole Q15 FxDMLMS / DMLMS network (diffusion, every-sample adapt,
/// combine every sample) from the kernels above: the reference for EngineQ15.
struct NetworkSpec {
  std::size_t nodes = 1, m1 = 1, m2 = 0, factor = 1, phase = 0;
  bool anc = true;  // anc_offline (plant = model) or estimation
  bool normalized = false;
  int p = 2;
  i16 mu1 = 0, mu2 = 0;
  std::uint32_t gamma_q32 = 0;
  i64 eps = 1;
  std::vector<i16> dec, path;                // decimator, secondary path (= model)
  std::vector<std::vector<std::int32_t>> c;  // c[k][l] = c_lk, quantized
  /// The coupled plant (SPEC §12, anc): N² paths, row l·N + k = s_lk (plant
  /// = model), one shared reference (x row 0); node k's model is s_kk and
  /// e_l = d_l − Σ_k (s_lk ∗ y_k), each term rounded as one FIR output.
  std::vector<std::vector<i16>> matrix;
};

/// Returns e_k(n) for node k at [k·len + n]; x, d planar likewise.
inline std::vector<i16> network(const NetworkSpec& sp, const std::vector<i16>& x, const std::vector<i16>& d,
                                std::size_t len) {
  const std::size_t N = sp.nodes;
  const bool coupled = !sp.matrix.empty();
  std::vector<TwoRate> reg;
  for (std::size_t k = 0; k < N; ++k) {
    const std::size_t row = coupled ? 0 : k;
    std::vector<i16> xk(x.begin() + static_cast<std::ptrdiff_t>(row * len),
                        x.begin() + static_cast<std::ptrdiff_t>((row + 1) * len));
    const std::vector<i16> model = coupled ? sp.matrix[k * N + k] : sp.path;
    reg.push_back(two_rate(sp.m1, sp.m2, sp.factor, sp.phase, sp.dec, sp.anc ? model : std::vector<i16>{}, xk, xk));
  }
  std::vector<std::vector<i16>> w(N, std::vector<i16>(sp.m1, 0)), h(N, std::vector<i16>(sp.m2, 0));
  std::vector<std::vector<i16>> y(N);  // controller outputs so far (plant input)
  std::vector<i16> e(N * len);
  for (std::size_t n = 0; n < len; ++n) {
    std::vector<std::vector<i16>> phi(N), psi(N);
    if (coupled)  // every output first: every mic hears every speaker
      for (std::size_t k = 0; k < N; ++k) y[k].push_back(lms_output(w[k], reg[k].fast[n], h[k], reg[k].slow[n], sp.p));
    for (std::size_t k = 0; k < N; ++k) {
      const i16 yk = coupled ? y[k][n] : lms_output(w[k], reg[k].fast[n], h[k], reg[k].slow[n], sp.p);
      if (!coupled) y[k].push_back(yk);
      i16 ek;
      if (coupled) {
        i64 sum = 0;  // mic k: Σ_j (s_kj ∗ y_j)(n)
        for (std::size_t j = 0; j < N; ++j) {
          const auto& s_kj = sp.matrix[k * N + j];
          i64 acc = 0;
          for (std::size_t t = 0; t < s_kj.size() && t <= n; ++t) acc += i64{s_kj[t]} * y[j][n - t];
          sum += clamp16(floor_div(acc, 15));
        }
        ek = clamp16(i64{d[k * len + n]} - sum);
      } else if (sp.anc) {
        i64 acc = 0;  // plant: FIR of the output history
        for (std::size_t j = 0; j < sp.path.size() && j <= n; ++j) acc += i64{sp.path[j]} * y[k][n - j];
        ek = clamp16(i64{d[k * len + n]} - clamp16(floor_div(acc, 15)));
      } else {
        ek = clamp16(i64{d[k * len + n]} - yk);
      }
      e[k * len + n] = ek;
      const auto& rf = sp.anc ? reg[k].ffast[n] : reg[k].fast[n];
      const auto& rs = sp.anc ? reg[k].fslow[n] : reg[k].slow[n];
      i64 power = 0;
      for (i16 v : rf) power += i64{v} * v;
      for (i16 v : rs) power += i64{v} * v;
      const int s = update_shift(sp.normalized, power, sp.eps, sp.p);
      phi[k] = lms_update(w[k], rf, sp.mu1, ek, sp.gamma_q32, s);
      psi[k] = lms_update(h[k], rs, sp.mu2, ek, sp.gamma_q32, s);
    }
    for (std::size_t k = 0; k < N; ++k) {
      w[k] = combine(phi, sp.c[k]);
      h[k] = combine(psi, sp.c[k]);
    }
  }
  return e;
}

/// FNV-1a 64 over int16 values, little-endian bytes (platform independent).
inline std::uint64_t hash(const i16* v, std::size_t n, std::uint64_t h = 1469598103934665603ull) {
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::uint16_t>(v[i]);
    for (int b = 0; b < 2; ++b) {
      h ^= static_cast<std::uint8_t>(u >> (8 * b));
      h *= 1099511628211ull;
    }
  }
  return h;
}

}  // namespace q15ref
