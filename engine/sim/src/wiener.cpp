// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/wiener.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <stdexcept>

#include "anc/dsp/two_rate_regressor.hpp"

namespace anc {

namespace {

/// Writes the filtered two-rate regressor [x'_fast; u'_slow] into v from
/// row `base` on.
template <typename Vec>
void put_regressor(const dsp::TwoRateRegressor<double>& reg, const EngineConfig& c, Vec&& v, Eigen::Index base) {
  for (std::size_t i = 0; i < c.fast_taps; ++i) v[base + static_cast<Eigen::Index>(i)] = reg.filtered_fast()[i];
  for (std::size_t i = 0; i < c.slow_taps; ++i)
    v[base + static_cast<Eigen::Index>(c.fast_taps + i)] = reg.filtered_slow()[i];
}

/// Solves the normal equations from the sums of `count` samples (R: its
/// lower triangle, p, dd = Σ d²): θ = R⁻¹p and the floor E|d|² − pᵀθ.
WienerResult solve_floor(Eigen::MatrixXd& R, Eigen::VectorXd& p, double dd, std::size_t count) {
  R.triangularView<Eigen::StrictlyUpper>() = R.transpose();
  const double inv = 1.0 / static_cast<double>(count);
  R *= inv;
  p *= inv;
  // A tiny ridge keeps R invertible when the two-rate regressor is rank
  // deficient (e.g. Δ = 1 with a unity decimator duplicates the fast taps).
  R.diagonal().array() += 1e-12 * (R.trace() / static_cast<double>(R.rows()) + 1e-300);
  const Eigen::VectorXd theta = R.ldlt().solve(p);
  WienerResult out;
  out.d_power = dd * inv;
  out.floor_power = out.d_power - p.dot(theta);
  out.theta.assign(theta.data(), theta.data() + theta.size());
  return out;
}

}  // namespace

WienerResult anc_wiener_floor(std::span<const double> x, std::span<const double> d, std::span<const double> secondary,
                              const EngineConfig& c, std::size_t skip) {
  if (x.size() != d.size()) throw std::invalid_argument("wiener: x and d differ in length");
  if (secondary.empty()) throw std::invalid_argument("wiener: empty secondary path");
  const std::vector<double> dec = decimator_taps_for(c);
  dsp::TwoRateShape shape{c.fast_taps, c.slow_taps, c.decimation, c.phase, dec.size(), secondary.size()};
  std::vector<double> storage(dsp::TwoRateRegressor<double>::storage_size(shape));
  dsp::TwoRateRegressor<double> reg(shape, dec, secondary, storage);

  const std::size_t dim = c.fast_taps + c.slow_taps;
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(dim), static_cast<Eigen::Index>(dim));
  Eigen::VectorXd p = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dim));
  Eigen::VectorXd r(static_cast<Eigen::Index>(dim));
  double dd = 0.0;
  std::size_t count = 0;
  for (std::size_t n = 0; n < x.size(); ++n) {
    reg.step(x[n], x[n]);
    if (n < skip) continue;
    put_regressor(reg, c, r, 0);
    R.selfadjointView<Eigen::Lower>().rankUpdate(r);
    p += r * d[n];
    dd += d[n] * d[n];
    ++count;
  }
  if (count == 0) throw std::invalid_argument("wiener: record shorter than the skipped start-up");
  return solve_floor(R, p, dd, count);
}

WienerResult coupled_wiener_floor(std::span<const double> x, const std::vector<std::vector<double>>& d,
                                  const std::vector<std::vector<double>>& sm, const EngineConfig& c, std::size_t skip) {
  const std::size_t n = d.size();
  if (n == 0 || sm.size() != n * n) throw std::invalid_argument("wiener: the matrix needs N² rows for N records");
  for (const auto& row : d)
    if (row.size() != x.size()) throw std::invalid_argument("wiener: x and d differ in length");
  if (skip >= x.size()) throw std::invalid_argument("wiener: record shorter than the skipped start-up");
  const std::vector<double> dec = decimator_taps_for(c);
  std::size_t ls = 1;
  for (const auto& r : sm) ls = std::max(ls, r.size());
  std::vector<double> taps(n * n * ls, 0.0);
  for (std::size_t lk = 0; lk < n * n; ++lk) std::copy(sm[lk].begin(), sm[lk].end(), taps.begin() + lk * ls);
  const dsp::TwoRateShape shape{c.fast_taps, c.slow_taps, c.decimation, c.phase, dec.size(), ls};
  const std::size_t per = dsp::TwoRateRegressor<double>::storage_size(shape);
  std::vector<double> storage(per * n * n);
  std::vector<dsp::TwoRateRegressor<double>> reg;
  reg.reserve(n * n);
  for (std::size_t lk = 0; lk < n * n; ++lk)
    reg.emplace_back(shape, dec, std::span<const double>(taps).subspan(lk * ls, ls),
                     std::span<double>(storage).subspan(lk * per, per));

  const std::size_t m = c.fast_taps + c.slow_taps;
  const auto dim = static_cast<Eigen::Index>(n * m);
  // Columns of r_l, a block of samples at a time: R += B Bᵀ, p += B d.
  constexpr std::size_t kBlock = 64;
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(dim);
  Eigen::MatrixXd B(dim, static_cast<Eigen::Index>(kBlock * n));
  Eigen::VectorXd db(static_cast<Eigen::Index>(kBlock * n));
  std::size_t cols = 0, count = 0;
  double dd = 0.0;
  const auto flush = [&] {
    if (cols == 0) return;
    const auto used = static_cast<Eigen::Index>(cols);
    R.selfadjointView<Eigen::Lower>().rankUpdate(B.leftCols(used));
    p += B.leftCols(used) * db.head(used);
    cols = 0;
  };
  for (std::size_t t = 0; t < x.size(); ++t) {
    for (auto& r : reg) r.step(x[t], x[t]);
    if (t < skip) continue;
    ++count;
    for (std::size_t l = 0; l < n; ++l) {
      const auto col = static_cast<Eigen::Index>(cols);
      for (std::size_t k = 0; k < n; ++k) {
        put_regressor(reg[l * n + k], c, B.col(col), static_cast<Eigen::Index>(k * m));
      }
      db[col] = d[l][t];
      dd += d[l][t] * d[l][t];
      ++cols;
    }
    if (cols == kBlock * n) flush();
  }
  flush();
  return solve_floor(R, p, dd, count);
}

}  // namespace anc
