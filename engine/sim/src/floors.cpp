// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/floors.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <stdexcept>

#include "anc/dsp/two_rate_regressor.hpp"

namespace anc {
namespace {

/// Regressor rows gathered before one rank-k update of R (a matrix product
/// runs near the core's peak; a rank-1 update per frame is memory bound).
constexpr Eigen::Index kBatch = 256;

double db_ratio(const std::vector<double>& j, const std::vector<double>& d) {
  double sj = 0.0, sd = 0.0;
  for (std::size_t k = 0; k < j.size(); ++k) sj += j[k], sd += d[k];
  return 10.0 * std::log10(sj / sd);
}

}  // namespace

double NetworkFloors::own_network_db() const { return db_ratio(own, d_power); }
double NetworkFloors::common_network_db() const { return db_ratio(common, d_power); }

/// One node's regressor and its running sums: R (lower triangle), p, Σd².
struct NodeSums {
  std::vector<double> plant, storage;
  dsp::TwoRateRegressor<double> reg;
  Eigen::MatrixXd r, batch;  // R; the pending rows, one per column
  Eigen::VectorXd p, batch_d;
  Eigen::Index pending = 0;
  double dd = 0.0;
  std::uint64_t seen = 0, used = 0;  // frames stepped, frames averaged

  void flush() {
    if (pending == 0) return;
    const auto rows = batch.leftCols(pending);
    r.selfadjointView<Eigen::Lower>().rankUpdate(rows);
    p.noalias() += rows * batch_d.head(pending);
    pending = 0;
  }
};

struct NetworkFloorEstimator::State {
  EngineConfig cfg;
  std::vector<double> dec;
  std::size_t skip = 0, m1 = 0, m2 = 0;
  std::uint64_t max_frames = 0;
  std::vector<std::unique_ptr<NodeSums>> node;
};

std::size_t NetworkFloorEstimator::startup_frames(const EngineConfig& c) {
  const std::size_t ls = [&] {
    std::size_t m = 0;
    for (const auto& row : c.secondary) m = std::max(m, row.size());
    return m;
  }();
  const std::size_t dec = decimator_taps_for(c).size();
  return std::max(c.fast_taps, ls) + ls + (c.slow_taps + 1) * c.decimation + dec + c.phase;
}

NetworkFloorEstimator::NetworkFloorEstimator(const EngineConfig& c, std::size_t skip, std::uint64_t max_frames)
    : s_(std::make_unique<State>()) {
  State& st = *s_;
  if (c.secondary.empty()) throw std::invalid_argument("floors: no plant (paths.secondary)");
  if (c.secondary.size() != 1 && c.secondary.size() != c.nodes)
    throw std::invalid_argument("floors: paths.secondary needs 1 row or one per node");
  if (max_frames == 0) throw std::invalid_argument("floors: no frames to average");
  st.cfg = c;
  st.dec = decimator_taps_for(c);
  st.skip = skip;
  st.m1 = c.fast_taps;
  st.m2 = c.slow_taps;
  st.max_frames = max_frames;
  const auto dim = static_cast<Eigen::Index>(st.m1 + st.m2);
  for (std::size_t k = 0; k < c.nodes; ++k) {
    auto ns = std::make_unique<NodeSums>();
    ns->plant = c.secondary.size() == 1 ? c.secondary[0] : c.secondary[k];
    const dsp::TwoRateShape shape{st.m1, st.m2, c.decimation, c.phase, st.dec.size(), ns->plant.size()};
    ns->storage.assign(dsp::TwoRateRegressor<double>::storage_size(shape), 0.0);
    ns->reg = dsp::TwoRateRegressor<double>(shape, st.dec, ns->plant, ns->storage);
    ns->r = Eigen::MatrixXd::Zero(dim, dim);
    ns->batch = Eigen::MatrixXd::Zero(dim, kBatch);
    ns->p = Eigen::VectorXd::Zero(dim);
    ns->batch_d = Eigen::VectorXd::Zero(kBatch);
    st.node.push_back(std::move(ns));
  }
}

NetworkFloorEstimator::~NetworkFloorEstimator() = default;

void NetworkFloorEstimator::add(std::size_t k, std::span<const double> x, std::span<const double> d) {
  State& st = *s_;
  if (k >= st.node.size()) throw std::invalid_argument("floors: node out of range");
  if (x.size() != d.size()) throw std::invalid_argument("floors: x and d differ in length");
  NodeSums& ns = *st.node[k];
  const std::uint64_t end = st.skip + st.max_frames;
  for (std::size_t i = 0; i < x.size() && ns.seen < end; ++i, ++ns.seen) {
    ns.reg.step(x[i], x[i]);
    if (ns.seen < st.skip) continue;
    const double* f = ns.reg.filtered_fast();
    const double* u = ns.reg.filtered_slow();
    double* col = ns.batch.col(ns.pending).data();
    std::copy_n(f, st.m1, col);
    std::copy_n(u, st.m2, col + st.m1);
    ns.batch_d[ns.pending] = d[i];
    ns.dd += d[i] * d[i];
    ++ns.used;
    if (++ns.pending == kBatch) ns.flush();
  }
}

bool NetworkFloorEstimator::complete() const {
  const std::uint64_t end = s_->skip + s_->max_frames;
  return std::all_of(s_->node.begin(), s_->node.end(), [&](const auto& n) { return n->seen >= end; });
}

NetworkFloors NetworkFloorEstimator::solve() const {
  State& st = *s_;
  const auto dim = static_cast<Eigen::Index>(st.m1 + st.m2);
  NetworkFloors out;
  out.skip = st.skip;
  const std::size_t n = st.node.size();
  std::vector<Eigen::MatrixXd> rk(n);
  std::vector<Eigen::VectorXd> pk(n);
  Eigen::MatrixXd rsum = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd psum = Eigen::VectorXd::Zero(dim);
  // A tiny ridge keeps R invertible when the two-rate regressor is rank
  // deficient (e.g. Δ = 1 with a unity decimator duplicates the fast taps).
  const auto ridge = [&](Eigen::MatrixXd& r) {
    r.diagonal().array() += 1e-12 * (r.trace() / static_cast<double>(dim) + 1e-300);
  };
  for (std::size_t k = 0; k < n; ++k) {
    NodeSums& ns = *st.node[k];
    ns.flush();
    if (ns.used == 0) throw std::invalid_argument("floors: record shorter than the start-up");
    if (k == 0) out.frames = ns.used;
    out.frames = std::min(out.frames, ns.used);
    const double inv = 1.0 / static_cast<double>(ns.used);
    rk[k] = ns.r;
    rk[k].triangularView<Eigen::StrictlyUpper>() = rk[k].transpose();
    rk[k] *= inv;
    pk[k] = ns.p * inv;
    out.d_power.push_back(ns.dd * inv);
    rsum += rk[k];
    psum += pk[k];
    Eigen::MatrixXd r = rk[k];
    ridge(r);
    const Eigen::VectorXd theta = r.ldlt().solve(pk[k]);
    out.own.push_back(std::max(0.0, out.d_power[k] - pk[k].dot(theta)));
  }
  ridge(rsum);
  const Eigen::VectorXd theta_c = rsum.ldlt().solve(psum);
  out.theta_common.assign(theta_c.data(), theta_c.data() + theta_c.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double j = out.d_power[k] - 2.0 * theta_c.dot(pk[k]) + theta_c.dot(rk[k] * theta_c);
    // Never below the node's own floor (rounding could put it a hair under).
    out.common.push_back(std::max(j, out.own[k]));
  }
  return out;
}

}  // namespace anc
