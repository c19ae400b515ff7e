// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/wiener.hpp"

#include <Eigen/Dense>
#include <stdexcept>

#include "anc/dsp/two_rate_regressor.hpp"

namespace anc {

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
    for (std::size_t i = 0; i < c.fast_taps; ++i) r[static_cast<Eigen::Index>(i)] = reg.filtered_fast()[i];
    for (std::size_t i = 0; i < c.slow_taps; ++i)
      r[static_cast<Eigen::Index>(c.fast_taps + i)] = reg.filtered_slow()[i];
    R.selfadjointView<Eigen::Lower>().rankUpdate(r);
    p += r * d[n];
    dd += d[n] * d[n];
    ++count;
  }
  if (count == 0) throw std::invalid_argument("wiener: record shorter than the skipped start-up");
  R.triangularView<Eigen::StrictlyUpper>() = R.transpose();
  const double inv = 1.0 / static_cast<double>(count);
  R *= inv;
  p *= inv;
  // A tiny ridge keeps R invertible when the two-rate regressor is rank
  // deficient (e.g. Δ = 1 with a unity decimator duplicates the fast taps).
  R.diagonal().array() += 1e-12 * (R.trace() / static_cast<double>(dim) + 1e-300);
  const Eigen::VectorXd theta = R.ldlt().solve(p);
  WienerResult out;
  out.d_power = dd * inv;
  out.floor_power = out.d_power - p.dot(theta);
  out.theta.assign(theta.data(), theta.data() + theta.size());
  return out;
}

}  // namespace anc
