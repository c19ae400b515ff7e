// SPDX-License-Identifier: Apache-2.0
// The Wiener floors of a recording (anc/sim/floors.hpp) and what `anc
// process` makes of them:
//  - the estimator against a naive reference (rank-1 sums in plain loops,
//    the normal equations solved in the test), own and common floors;
//  - a recording whose nodes need different controllers (4 nodes, 48 kHz, a
//    120 Hz hum with harmonics plus broadband noise, primary delays that
//    differ by 2 samples per node): the summary prints both floors and the
//    warning; NLMS with Metropolis diffusion ends within 1 dB of the common
//    floor, non-cooperative NLMS within 1 dB of the own floors;
//  - E3 (common paths): the two floors agree within 0.2 dB, no warning.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "anc/dsp/random.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/engine/network.hpp"
#include "anc/sim/floors.hpp"
#include "anc/sim/scenario.hpp"
#include "anc_cli.hpp"

namespace {

using namespace anc_test;
using Json = nlohmann::json;

std::string taps_text(const std::vector<double>& taps) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (std::size_t i = 0; i < taps.size(); ++i) o << (i ? ", " : "") << taps[i];
  o << "]";
  return o.str();
}

// ------------------------------------------------- the estimator itself

/// Naive reference of one node: R, p, Σd² by rank-1 sums in plain loops.
struct NaiveSums {
  Eigen::MatrixXd r;
  Eigen::VectorXd p;
  double dd = 0.0;
  double count = 0.0;
};

NaiveSums naive_sums(const anc::EngineConfig& c, const std::vector<double>& s, const double* x, const double* d,
                     std::size_t frames, std::size_t skip) {
  const std::vector<double> dec = anc::decimator_taps_for(c);
  const anc::dsp::TwoRateShape shape{c.fast_taps, c.slow_taps, c.decimation, c.phase, dec.size(), s.size()};
  std::vector<double> storage(anc::dsp::TwoRateRegressor<double>::storage_size(shape));
  anc::dsp::TwoRateRegressor<double> reg(shape, dec, s, storage);
  const std::size_t dim = c.fast_taps + c.slow_taps;
  NaiveSums out{Eigen::MatrixXd::Zero(dim, dim), Eigen::VectorXd::Zero(dim)};
  std::vector<double> r(dim);
  for (std::size_t n = 0; n < frames; ++n) {
    reg.step(x[n], x[n]);
    if (n < skip) continue;
    for (std::size_t i = 0; i < c.fast_taps; ++i) r[i] = reg.filtered_fast()[i];
    for (std::size_t i = 0; i < c.slow_taps; ++i) r[c.fast_taps + i] = reg.filtered_slow()[i];
    for (std::size_t i = 0; i < dim; ++i) {
      for (std::size_t j = 0; j < dim; ++j) out.r(i, j) += r[i] * r[j];
      out.p[i] += r[i] * d[n];
    }
    out.dd += d[n] * d[n];
    out.count += 1.0;
  }
  out.r /= out.count;
  out.p /= out.count;
  out.dd /= out.count;
  return out;
}

TEST(NetworkFloors, EqualANaiveReference) {
  anc::EngineConfig c;
  c.nodes = 3;
  c.fast_taps = 6;
  c.slow_taps = 3;
  c.decimation = 2;
  c.phase = 1;
  c.secondary = {{0.8, 0.3}, {0.5, -0.2, 0.1}, {1.0}};
  const std::size_t frames = 5003, skip = 40;
  anc::Rng rng(5);
  std::vector<double> x(c.nodes * frames), d(c.nodes * frames);
  for (double& v : x) v = rng.gaussian();
  for (std::size_t k = 0; k < c.nodes; ++k)  // a different primary path per node, plus noise
    for (std::size_t n = 0; n < frames; ++n)
      d[k * frames + n] = (n >= k + 1 ? x[k * frames + n - k - 1] : 0.0) + 0.1 * rng.gaussian();
  anc::NetworkFloorEstimator est(c, skip, 1000000);
  for (std::size_t at = 0; at < frames; at += 777)  // blocks that do not divide the batch
    for (std::size_t k = 0; k < c.nodes; ++k) {
      const std::size_t len = std::min<std::size_t>(777, frames - at);
      est.add(k, {x.data() + k * frames + at, len}, {d.data() + k * frames + at, len});
    }
  const anc::NetworkFloors f = est.solve();
  EXPECT_EQ(f.frames, frames - skip);

  const std::size_t dim = c.fast_taps + c.slow_taps;
  Eigen::MatrixXd rs = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd ps = Eigen::VectorXd::Zero(dim);
  std::vector<NaiveSums> sums;
  for (std::size_t k = 0; k < c.nodes; ++k) {
    sums.push_back(naive_sums(c, c.secondary[k], x.data() + k * frames, d.data() + k * frames, frames, skip));
    const NaiveSums& s = sums.back();
    const Eigen::VectorXd theta = s.r.fullPivLu().solve(s.p);
    const double own = s.dd - s.p.dot(theta);
    EXPECT_NEAR(f.d_power[k], s.dd, 1e-12 * s.dd);
    EXPECT_NEAR(f.own[k], own, 1e-8 * s.dd) << "node " << k;
    rs += s.r;
    ps += s.p;
  }
  const Eigen::VectorXd tc = rs.fullPivLu().solve(ps);
  double common_total = 0.0, own_total = 0.0, d_total = 0.0;
  for (std::size_t k = 0; k < c.nodes; ++k) {
    const NaiveSums& s = sums[k];
    // J_k(θ) as the mean square of the residual, not through the formula.
    const double j = s.dd - 2.0 * tc.dot(s.p) + tc.dot(s.r * tc);
    EXPECT_NEAR(f.common[k], j, 1e-8 * s.dd) << "node " << k;
    EXPECT_GE(f.common[k], f.own[k]);
    common_total += f.common[k];
    own_total += f.own[k];
    d_total += f.d_power[k];
  }
  EXPECT_NEAR(f.common_network_db(), 10 * std::log10(common_total / d_total), 1e-12);
  EXPECT_NEAR(f.own_network_db(), 10 * std::log10(own_total / d_total), 1e-12);
  // The delays differ per node: no single controller is as good.
  EXPECT_GT(f.common_network_db() - f.own_network_db(), 3.0);
}

TEST(NetworkFloors, IdenticalNodesShareTheirOptimum) {
  anc::EngineConfig c;
  c.nodes = 2;
  c.fast_taps = 8;
  c.slow_taps = 4;
  c.secondary = {{0.9, 0.4}};
  const std::size_t frames = 4000;
  anc::Rng rng(6);
  std::vector<double> x(frames), d(frames);
  for (double& v : x) v = rng.gaussian();
  for (std::size_t n = 0; n < frames; ++n) d[n] = 0.5 * x[n] + (n >= 2 ? 0.3 * x[n - 2] : 0.0) + 0.05 * rng.gaussian();
  anc::NetworkFloorEstimator est(c, 50, 1000000);
  est.add(0, x, d);
  est.add(1, x, d);
  const anc::NetworkFloors f = est.solve();
  EXPECT_NEAR(f.common_network_db(), f.own_network_db(), 1e-9);
  EXPECT_NEAR(f.own[0], f.own[1], 1e-15);
}

TEST(NetworkFloors, OnlyTheBoundedFramesCount) {
  anc::EngineConfig c;
  c.nodes = 1;
  c.fast_taps = 4;
  c.slow_taps = 2;
  c.secondary = {{1.0}};
  anc::Rng rng(7);
  std::vector<double> x(3000), d(3000);
  for (double& v : x) v = rng.gaussian();
  for (double& v : d) v = rng.gaussian();
  anc::NetworkFloorEstimator est(c, 100, 1000);
  est.add(0, x, d);
  EXPECT_TRUE(est.complete());
  EXPECT_EQ(est.solve().frames, 1000u);
  anc::NetworkFloorEstimator short_one(c, 5000, 1000);
  short_one.add(0, x, d);
  EXPECT_FALSE(short_one.complete());
  EXPECT_THROW(short_one.solve(), std::invalid_argument);
}

// ------------------------------------------------------ through anc process

/// The node-specific recording: one source (a 120 Hz hum with four
/// harmonics plus white broadband noise) heard by every node's reference;
/// d_k = 0.8 · x(n − 4 − 2k) plus independent noise at the error
/// microphone 30 dB below; planar x_1..x_4, d_1..d_4 at 48 kHz.
std::vector<double> node_specific_recording(std::size_t nodes, std::size_t frames) {
  anc::Rng rng(31);
  constexpr double fs = 48000.0, pi = std::numbers::pi;
  const double amp[] = {0.2, 0.1, 0.07, 0.05, 0.03};
  std::vector<double> src(frames);
  for (std::size_t n = 0; n < frames; ++n) {
    double v = 0.08 * rng.gaussian();
    for (int h = 0; h < 5; ++h) v += amp[h] * std::sin(2 * pi * 120.0 * (h + 1) * static_cast<double>(n) / fs + h);
    src[n] = v;
  }
  std::vector<double> s(2 * nodes * frames, 0.0);
  for (std::size_t k = 0; k < nodes; ++k) {
    const std::size_t delay = 4 + 2 * k;
    for (std::size_t n = 0; n < frames; ++n) {
      s[k * frames + n] = src[n];
      s[(nodes + k) * frames + n] = (n >= delay ? 0.8 * src[n - delay] : 0.0) + 0.0045 * rng.gaussian();
    }
  }
  return s;
}

std::string node_specific_config(const std::string& combination) {
  return "[audio]\nsample_rate = 48000\nblock_size = 64\n"
         "[network]\nnodes = 4\ntopology = \"ring\"\ncombination = \"" +
         combination +
         "\"\n"
         "[filter]\nfast_taps = 16\nslow_taps = 8\nmu_fast = 0.05\nmu_slow = 0.05\nnormalized = true\n"
         "[paths]\nsecondary = [0.0, 0.6, 0.3, -0.1]\n";
}

struct Outcome {
  Json j;
  std::string out, err;
};

Outcome process(const ScratchDir& dir, const std::string& config, const std::string& input) {
  write_text(dir / "c.toml", config);
  const RunResult r =
      run_anc({"process", "--config", dir / "c.toml", dir / input, dir / "out.wav", "--json", dir / "s.json"}, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return {Json::parse(read_text(dir / "s.json")), r.out, r.err};
}

TEST(ProcessFloors, NodeSpecificPathsWarnAndPredictBothResults) {
  ScratchDir dir;
  const std::size_t nodes = 4, frames = 4 * 48000;
  write_wav(dir / "in.wav", 2 * nodes, 48000, SF_FORMAT_FLOAT, node_specific_recording(nodes, frames));

  const Outcome diff = process(dir, node_specific_config("metropolis"), "in.wav");
  const Json& f = diff.j["floors"];
  ASSERT_TRUE(f.is_object()) << diff.j.dump(2);
  const double own = f["own_db"], common = f["common_db"];
  const double diffusion = diff.j["attenuation_tail_db"];
  std::printf("floors: own %.2f dB, common %.2f dB; diffusion (last 10%%) %.2f dB\n", own, common, diffusion);
  EXPECT_GT(common - own, 1.0);
  EXPECT_NEAR(diffusion, common, 1.0);
  EXPECT_NE(diff.out.find("Wiener floors"), std::string::npos) << diff.out;
  EXPECT_NE(diff.out.find("common [dB]"), std::string::npos) << diff.out;
  char want[160];
  std::snprintf(want, sizeof want, "diffusion can at best reach %.1f dB here, non-cooperative %.1f dB", common, own);
  EXPECT_NE(diff.err.find(std::string("anc: warning: the nodes need different controllers; ") + want),
            std::string::npos)
      << diff.err;
  EXPECT_NE(diff.err.find("try network.combination = \"none\" or filter.algorithm = \"adfxlms\""), std::string::npos);
  EXPECT_TRUE(f["warning"].is_string());
  EXPECT_EQ(f["node"].size(), nodes);
  EXPECT_EQ(f["frames"], frames - f["first_frame"].get<std::uint64_t>());

  const Outcome none = process(dir, node_specific_config("none"), "in.wav");
  const double noncoop = none.j["attenuation_tail_db"];
  std::printf("non-cooperative (last 10%%) %.2f dB\n", noncoop);
  EXPECT_NEAR(noncoop, none.j["floors"]["own_db"].get<double>(), 1.0);
  EXPECT_NEAR(none.j["floors"]["own_db"].get<double>(), own, 1e-9);  // the floors do not depend on the rule
}

TEST(ProcessFloors, E3FloorsAgreeAndStaySilent) {
  anc::AncScenarioOptions so;
  so.seed = 3;
  const anc::AncScenario sc = anc::make_anc_scenario(so);
  const std::size_t frames = 40000, n = sc.config.nodes;
  const anc::AncSignals sig = anc::make_anc_signals(sc, frames, 3, 0);
  // x only, d synthesized from paths.primary; at -20 dBFS (floors do not
  // depend on the scale), μ scaled by 1/0.1² to keep E3's μσ².
  std::vector<double> x(sig.x);
  for (double& v : x) v *= 0.1;
  ScratchDir dir;
  write_wav(dir / "e3.wav", static_cast<int>(n), 16000, SF_FORMAT_FLOAT, x);
  std::ostringstream cfg;
  cfg << "[network]\nnodes = " << n << "\ntopology = \"geometric\"\nradius = " << so.radius << "\nseed = " << so.seed
      << "\n[filter]\nmu_fast = 0.5\nmu_slow = 0.5\n[paths]\nsecondary = " << taps_text(sc.secondary)
      << "\nprimary = " << taps_text(sc.primary) << "\n";
  const Outcome r = process(dir, cfg.str(), "e3.wav");
  const Json& f = r.j["floors"];
  ASSERT_TRUE(f.is_object()) << r.j.dump(2);
  const double own = f["own_db"], common = f["common_db"];
  std::printf("E3 floors: own %.3f dB, common %.3f dB\n", own, common);
  EXPECT_LE(common - own, 0.2);
  EXPECT_GE(common - own, 0.0);
  EXPECT_TRUE(f["warning"].is_null());
  EXPECT_EQ(r.err.find("different controllers"), std::string::npos) << r.err;
}

}  // namespace
