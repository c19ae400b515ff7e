// SPDX-License-Identifier: Apache-2.0
// anc::Room (the virtual room of `anc plant`) against a naive model: e_k =
// P_k ∗ s_k (after the primary bulk delay) − S_k ∗ y_k (after the secondary
// one) computed by direct double-precision convolution, exact delays, source
// and sensor-noise levels, block-split invariance, NaN injection and the
// per-interval statistics; the coupled room (e_l = d_l − Σ_k S_lk ∗ y_k,
// one shared reference) against the same naive sum.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/sim/room.hpp"

namespace {

using anc::Room;
using anc::RoomBlock;
using anc::RoomConfig;
using anc::RoomSource;

struct RoomRun {
  std::vector<std::vector<float>> x, e;
  std::vector<RoomBlock> blocks;
};

/// Runs `room` over planar y (nodes × total) in blocks of `block` samples.
RoomRun run(Room& room, const std::vector<std::vector<float>>& y, std::size_t block) {
  const std::size_t n = room.nodes(), total = y[0].size();
  RoomRun r;
  r.x.assign(n, std::vector<float>(total));
  r.e.assign(n, std::vector<float>(total));
  std::vector<const float*> yp(n);
  std::vector<float*> xp(n), ep(n);
  for (std::size_t i = 0; i < total; i += block) {
    const std::size_t len = std::min(block, total - i);
    for (std::size_t k = 0; k < n; ++k) {
      yp[k] = y[k].data() + i;
      xp[k] = r.x[k].data() + i;
      ep[k] = r.e[k].data() + i;
    }
    RoomBlock b;
    room.process(yp, xp, ep, len, b);
    r.blocks.push_back(b);
  }
  return r;
}

std::vector<std::vector<float>> noise(std::size_t n, std::size_t total, double rms, std::uint64_t seed) {
  anc::Rng rng(seed, 1);
  std::vector<std::vector<float>> y(n, std::vector<float>(total));
  for (auto& row : y)
    for (float& v : row) v = static_cast<float>(rms * rng.gaussian());
  return y;
}

double rms(const std::vector<float>& v, std::size_t from = 0) {
  double acc = 0.0;
  for (std::size_t i = from; i < v.size(); ++i) acc += static_cast<double>(v[i]) * v[i];
  return std::sqrt(acc / static_cast<double>(v.size() - from));
}

double db(double ratio) { return 20.0 * std::log10(ratio); }

RoomConfig base_config() {
  RoomConfig c;
  c.nodes = 3;
  c.sample_rate = 16000.0;
  c.source = RoomSource::white;
  c.level = 0.2;
  c.primary = {{0.5, -0.3, 0.2, 0.1, -0.05}, {1.0, 0.25}, {0.3, 0.3, -0.2}};
  c.secondary = {{0.8, 0.1, -0.2}};
  c.primary_delay = 13;
  c.secondary_delay = 7;
  return c;
}

TEST(Room, ErrorMicEqualsNaivePrimaryMinusSecondaryConvolution) {
  const RoomConfig c = base_config();
  Room room(c);
  const std::size_t total = 4000;
  const auto y = noise(c.nodes, total, 0.1, 5);
  const RoomRun r = run(room, y, 64);
  for (std::size_t k = 0; k < c.nodes; ++k) {
    // With no sensor noise x = s (rounded to float, ~-150 dB relative).
    const auto& P = c.primary[k];
    const auto& S = c.secondary[0];
    double err2 = 0.0, ref2 = 0.0;
    for (std::size_t t = 0; t < total; ++t) {
      double d = 0.0, sy = 0.0;
      for (std::size_t j = 0; j < P.size(); ++j)
        if (t >= c.primary_delay + j) d += P[j] * r.x[k][t - c.primary_delay - j];
      for (std::size_t j = 0; j < S.size(); ++j)
        if (t >= c.secondary_delay + j) sy += S[j] * y[k][t - c.secondary_delay - j];
      const double ref = d - sy;
      err2 += (r.e[k][t] - ref) * (r.e[k][t] - ref);
      ref2 += ref * ref;
    }
    EXPECT_LT(10.0 * std::log10(err2 / ref2), -120.0) << "node " << k;
  }
}

TEST(Room, PathChangeSwitchesToTheNewSecondaryPath) {
  // At change_at = 0.1 s (sample 1600) S_k becomes −0.7 × (S_k behind 3 more
  // samples); the naive model applies the new response to the whole past of y.
  RoomConfig c = base_config();
  c.change_at = 0.1;
  c.change_delay = 3;
  c.change_gain = -0.7;
  Room room(c);
  const std::size_t total = 4000, at = 1600;
  const auto y = noise(c.nodes, total, 0.1, 6);
  const RoomRun r = run(room, y, 37);
  EXPECT_EQ(room.secondary_response_after(0).size(), c.secondary_delay + 3 + c.secondary[0].size());
  for (std::size_t k = 0; k < c.nodes; ++k) {
    const auto& P = c.primary[k];
    const auto& S = c.secondary[0];
    double err2 = 0.0, ref2 = 0.0;
    for (std::size_t t = 0; t < total; ++t) {
      const bool after = t >= at;
      const std::size_t delay = c.secondary_delay + (after ? 3 : 0);
      const double gain = after ? -0.7 : 1.0;
      double d = 0.0, sy = 0.0;
      for (std::size_t j = 0; j < P.size(); ++j)
        if (t >= c.primary_delay + j) d += P[j] * r.x[k][t - c.primary_delay - j];
      for (std::size_t j = 0; j < S.size(); ++j)
        if (t >= delay + j) sy += gain * S[j] * y[k][t - delay - j];
      const double ref = d - sy;
      err2 += (r.e[k][t] - ref) * (r.e[k][t] - ref);
      ref2 += ref * ref;
    }
    EXPECT_LT(10.0 * std::log10(err2 / ref2), -120.0) << "node " << k;
  }
  RoomConfig bad = base_config();
  bad.change_at = 1.0;
  bad.change_secondary = {{1.0}, {1.0}};
  EXPECT_THROW(Room{bad}, std::invalid_argument);
}

TEST(Room, BulkDelaysAreExact) {
  RoomConfig c = base_config();
  c.nodes = 1;
  c.primary = {{1.0}};
  c.secondary = {{1.0}};
  c.primary_delay = 37;
  c.secondary_delay = 11;
  {
    Room room(c);
    const auto y = std::vector<std::vector<float>>(1, std::vector<float>(500, 0.f));
    const RoomRun r = run(room, y, 50);
    for (std::size_t t = 0; t < 500; ++t) EXPECT_EQ(r.e[0][t], t < 37 ? 0.f : r.x[0][t - 37]) << t;
  }
  c.primary = {{0.0}};
  Room room(c);
  std::vector<std::vector<float>> y(1, std::vector<float>(200, 0.f));
  y[0][20] = 1.f;
  const RoomRun r = run(room, y, 16);
  for (std::size_t t = 0; t < 200; ++t) EXPECT_EQ(r.e[0][t], t == 31 ? -1.f : 0.f) << t;
  EXPECT_EQ(room.secondary_response(0).size(), 12u);
  EXPECT_EQ(room.secondary_response(0)[11], 1.0);
}

TEST(Room, SourcesHaveTheConfiguredRms) {
  const std::size_t total = 1 << 18, skip = 1 << 16;  // measured after the 2^16 samples the gain was set on
  for (const RoomSource src : {RoomSource::white, RoomSource::pink, RoomSource::tonal, RoomSource::file}) {
    RoomConfig c = base_config();
    c.source = src;
    c.level = 0.05;
    c.frequency = 110.0;
    c.harmonics = 5;
    if (src == RoomSource::file) {
      anc::Rng rng(9, 0);
      c.file_samples.resize(10007);
      for (std::size_t i = 0; i < c.file_samples.size(); ++i)
        c.file_samples[i] = static_cast<float>(0.3 * std::sin(0.01 * static_cast<double>(i)) + 0.1 * rng.gaussian());
    }
    Room room(c);
    const RoomRun r = run(room, std::vector<std::vector<float>>(c.nodes, std::vector<float>(total, 0.f)), 256);
    const double tol_db = src == RoomSource::pink ? 0.5 : 0.1;
    for (std::size_t k = 0; k < c.nodes; ++k)
      EXPECT_NEAR(db(rms(r.x[k], skip) / c.level), 0.0, tol_db) << "source " << static_cast<int>(src) << " node " << k;
  }
}

TEST(Room, SensorNoiseHasTheConfiguredRms) {
  RoomConfig c = base_config();
  c.primary = {{1.0}};
  c.primary_delay = 0;
  c.sensor_noise = 0.01;
  Room room(c);
  const std::size_t total = 1 << 17;
  const RoomRun r = run(room, std::vector<std::vector<float>>(c.nodes, std::vector<float>(total, 0.f)), 128);
  for (std::size_t k = 0; k < c.nodes; ++k) {
    std::vector<float> diff(total);  // e = d = s here, so x − e is the sensor noise
    for (std::size_t t = 0; t < total; ++t) diff[t] = r.x[k][t] - r.e[k][t];
    EXPECT_NEAR(db(rms(diff) / c.sensor_noise), 0.0, 0.1) << k;
  }
}

TEST(Room, AnyBlockSplitGivesIdenticalOutput) {
  const std::size_t total = 2100;
  RoomConfig c = base_config();
  c.source = RoomSource::pink;
  c.sensor_noise = 0.01;
  const auto y = noise(c.nodes, total, 0.05, 3);
  Room ref_room(c);
  const RoomRun ref = run(ref_room, y, total);
  for (const std::size_t block : {1u, 7u, 64u, 300u}) {
    Room room(c);
    const RoomRun r = run(room, y, block);
    EXPECT_EQ(r.x, ref.x) << block;
    EXPECT_EQ(r.e, ref.e) << block;
  }
}

TEST(Room, NanBlockAndNonFiniteYAreHandled) {
  RoomConfig c = base_config();
  c.nan_block = 2;
  Room room(c);
  auto y = noise(c.nodes, 64 * 5, 0.05, 4);
  y[1][10] = NAN;
  y[2][200] = INFINITY;
  const RoomRun r = run(room, y, 64);
  for (std::size_t b = 0; b < r.blocks.size(); ++b) {
    EXPECT_EQ(r.blocks[b].nan_injected, b == 2);
    for (std::size_t k = 0; k < c.nodes; ++k)
      for (std::size_t i = 0; i < 64; ++i) {
        EXPECT_EQ(std::isnan(r.x[k][64 * b + i]), b == 2);
        EXPECT_EQ(std::isnan(r.e[k][64 * b + i]), b == 2);
      }
  }
  EXPECT_EQ(r.blocks[0].nonfinite_y, 1u);
  EXPECT_EQ(r.blocks[3].nonfinite_y, 1u);
  for (const RoomBlock& b : r.blocks) EXPECT_TRUE(std::isfinite(b.e2[0] + b.e2[1] + b.e2[2]));
}

TEST(RoomStatistics, IntervalsAreMeanSquaresOfTheBlocks) {
  const RoomConfig c = base_config();
  Room room(c);
  const std::size_t block = 100, total = 3000;
  const auto y = noise(c.nodes, total, 0.05, 6);
  const RoomRun r = run(room, y, block);
  // 0.05 s at 16 kHz = 800 samples: intervals close after 800, 1600, 2400 (blocks of 100).
  anc::RoomStatistics stats(c.nodes, c.sample_rate, 0.05, 0.03);
  std::size_t closed = 0;
  for (const RoomBlock& b : r.blocks) closed += stats.add(b);
  ASSERT_EQ(closed, 3u);
  ASSERT_EQ(stats.timeline().size(), 3u);
  for (std::size_t iv = 0; iv < 3; ++iv) {
    EXPECT_DOUBLE_EQ(stats.timeline()[iv].t, 0.05 * static_cast<double>(iv + 1));
    for (std::size_t k = 0; k < c.nodes; ++k) {
      double e2 = 0.0, y2 = 0.0, peak = 0.0;
      for (std::size_t t = 800 * iv; t < 800 * (iv + 1); ++t) {
        e2 += static_cast<double>(r.e[k][t]) * r.e[k][t];
        y2 += static_cast<double>(y[k][t]) * y[k][t];
        peak = std::max(peak, std::abs(static_cast<double>(y[k][t])));
      }
      EXPECT_NEAR(stats.timeline()[iv].e2[k], e2 / 800.0, 1e-6 * e2 / 800.0);
      EXPECT_NEAR(stats.timeline()[iv].y2[k], y2 / 800.0, 1e-6 * y2 / 800.0);
      EXPECT_EQ(stats.timeline()[iv].y_peak[k], peak);  // the loudspeaker's peak, exactly
    }
  }
  // Over the whole run, the largest |y| of every block (also the last, unclosed interval's).
  for (std::size_t k = 0; k < c.nodes; ++k) {
    double peak = 0.0;
    for (std::size_t t = 0; t < total; ++t) peak = std::max(peak, std::abs(static_cast<double>(y[k][t])));
    EXPECT_EQ(stats.y_peak()[k], peak);
  }
  // ANC off: blocks starting before 0.03 s = 480 samples, i.e. the first 5.
  EXPECT_EQ(stats.anc_off_samples(), 500u);
  EXPECT_DOUBLE_EQ(stats.seconds(), 3000.0 / 16000.0);
}

/// The coupled room of SPEC §12: 3 mics, 3 speakers, S_lk all different.
RoomConfig coupled_config() {
  RoomConfig c = base_config();
  c.secondary.clear();
  for (std::size_t l = 0; l < c.nodes; ++l)
    for (std::size_t k = 0; k < c.nodes; ++k) {
      const double a = l == k ? 0.8 : 0.2 + 0.05 * static_cast<double>(l + 2 * k);
      std::vector<double> row(1 + (l + k) % 3, 0.0);
      row.push_back(a);
      row.push_back(-0.3 * a);
      c.secondary_matrix.push_back(row);
    }
  return c;
}

TEST(Room, CoupledErrorMicEqualsNaiveSumOverEverySpeaker) {
  const RoomConfig c = coupled_config();
  Room room(c);
  const std::size_t n = c.nodes, total = 3000;
  const auto y = noise(n, total, 0.1, 9);
  const RoomRun r = run(room, y, 37);
  for (std::size_t l = 0; l < n; ++l) {
    for (std::size_t t = 0; t < total; ++t) ASSERT_EQ(r.x[l][t], r.x[0][t]) << "the shared reference, mic " << l;
    const auto& P = c.primary[l];
    double err2 = 0.0, ref2 = 0.0;
    for (std::size_t t = 0; t < total; ++t) {
      double d = 0.0, sy = 0.0;
      for (std::size_t j = 0; j < P.size(); ++j)
        if (t >= c.primary_delay + j) d += P[j] * r.x[0][t - c.primary_delay - j];
      for (std::size_t k = 0; k < n; ++k) {
        const auto& S = c.secondary_matrix[l * n + k];
        for (std::size_t j = 0; j < S.size(); ++j)
          if (t >= c.secondary_delay + j) sy += S[j] * y[k][t - c.secondary_delay - j];
      }
      const double ref = d - sy;
      err2 += (r.e[l][t] - ref) * (r.e[l][t] - ref);
      ref2 += ref * ref;
    }
    EXPECT_LT(10.0 * std::log10(err2 / ref2), -120.0) << "mic " << l;
  }
  const std::vector<double> s21 = room.secondary_response(2, 1);
  ASSERT_EQ(s21.size(), c.secondary_delay + c.secondary_matrix[2 * n + 1].size());
  EXPECT_EQ(s21[c.secondary_delay + 1], c.secondary_matrix[2 * n + 1][1]);
  // Any block split gives the same output.
  Room again(c);
  const RoomRun r1 = run(again, y, 1);
  for (std::size_t l = 0; l < n; ++l) EXPECT_EQ(r1.e[l], r.e[l]) << "mic " << l;
}

TEST(Room, InvalidSetupsAreRejected) {
  RoomConfig c = base_config();
  c.secondary = {{1.0}, {1.0}};
  EXPECT_THROW(Room{c}, std::invalid_argument);
  c = base_config();
  c.source = RoomSource::tonal;
  c.frequency = 7900.0;
  EXPECT_THROW(Room{c}, std::invalid_argument);
  c = base_config();
  c.nodes = anc::kRoomMaxNodes + 1;
  EXPECT_THROW(Room{c}, std::invalid_argument);
  c = coupled_config();
  c.secondary_matrix.pop_back();  // N² - 1 rows
  EXPECT_THROW(Room{c}, std::invalid_argument);
  c = coupled_config();
  c.secondary = {{1.0}};  // both plants
  EXPECT_THROW(Room{c}, std::invalid_argument);
}

}  // namespace

// anc::PathIdentifier (`anc identify`'s NLMS) against a known plant: the
// error input answers the probe one block late, e = −(s ∗ y) delayed by B,
// so the model must converge to s shifted by B samples.
#include "anc/sim/path_identifier.hpp"

namespace {

TEST(PathIdentifier, ConvergesToTheDelayedSecondaryPath) {
  const std::vector<double> s = {0.0, 0.6, -0.4, 0.25, 0.1, -0.05};
  const std::size_t B = 16, L = 48, blocks = 3000;
  anc::PathIdentifier id({1, L, 0.05, 0.05, 0.005, 3, blocks * B / 2});
  std::vector<float> y_all, e(B, 0.f), y(B);
  // Nothing to identify until the error input carries signal.
  const float* ep[1] = {e.data()};
  float* yp[1] = {y.data()};
  for (std::size_t b = 0; b < blocks && !id.finished(); ++b) {
    for (std::size_t i = 0; i < B; ++i) {  // e for this block: response to what was played up to one block ago
      const std::size_t n = b * B + i;
      double v = 0.0;
      for (std::size_t j = 0; j < s.size(); ++j)
        if (n >= B + j) v += s[j] * y_all[n - B - j];
      e[i] = static_cast<float>(-v);
    }
    if (b == 0) e[0] = 1e-3f;  // a first sign of life
    id.process(std::span<const float* const>(ep, 1), std::span<float* const>(yp, 1), B);
    y_all.insert(y_all.end(), y.begin(), y.end());
  }
  ASSERT_TRUE(id.finished());
  const std::vector<double> w = id.model(0);
  double err2 = 0.0, ref2 = 0.0;
  for (std::size_t j = 0; j < L; ++j) {
    const double ref = j >= B && j - B < s.size() ? s[j - B] : 0.0;
    err2 += (w[j] - ref) * (w[j] - ref);
    ref2 += ref * ref;
  }
  EXPECT_LT(10.0 * std::log10(err2 / ref2), -30.0);  // misalignment
  EXPECT_LT(id.residual_db(0), -10.0);               // averaged over the whole run, convergence included
  // Finished: the probe stops.
  id.process(std::span<const float* const>(ep, 1), std::span<float* const>(yp, 1), B);
  for (float v : y) EXPECT_EQ(v, 0.f);
}

// The coupled plant: all N probes at once, e_l = d_l − Σ_k s_lk ∗ y_k one
// block late, with a tonal primary noise d_l on every mic; every ŝ_lk must
// converge to s_lk shifted by B (checked pair by pair against the truth).
TEST(PathIdentifier, MatrixModeIdentifiesEveryPathAtOnce) {
  const std::size_t n = 3, B = 16, L = 40, blocks = 6000;
  std::vector<std::vector<double>> s(n * n);
  anc::Rng rng(11, 5);
  for (std::size_t lk = 0; lk < n * n; ++lk) {
    const bool own = lk / n == lk % n;
    s[lk].assign(1 + lk % 4, 0.0);  // bulk delays 0..3
    for (int j = 0; j < 6; ++j) s[lk].push_back((own ? 0.6 : 0.15) * rng.gaussian() * std::exp(-0.4 * j));
  }
  anc::PathIdentifierConfig pc{n, L, 0.05, 0.3, 0.01, 3, blocks * B / 2};
  pc.matrix = true;
  anc::PathIdentifier id(pc);
  std::vector<std::vector<float>> y_all(n);
  std::vector<std::vector<float>> e(n, std::vector<float>(B, 0.f)), y(n, std::vector<float>(B));
  std::vector<const float*> ep(n);
  std::vector<float*> yp(n);
  for (std::size_t k = 0; k < n; ++k) {
    ep[k] = e[k].data();
    yp[k] = y[k].data();
  }
  for (std::size_t b = 0; b < blocks && !id.finished(); ++b) {
    for (std::size_t l = 0; l < n; ++l)
      for (std::size_t i = 0; i < B; ++i) {
        const std::size_t t = b * B + i;
        double v = 0.0;
        for (std::size_t k = 0; k < n; ++k)
          for (std::size_t j = 0; j < s[l * n + k].size(); ++j)
            if (t >= B + j) v += s[l * n + k][j] * y_all[k][t - B - j];
        const double d = 0.005 * std::sin(0.05 * static_cast<double>(t) + static_cast<double>(l));
        e[l][i] = static_cast<float>(d - v);
      }
    id.process(ep, yp, B);
    for (std::size_t k = 0; k < n; ++k) y_all[k].insert(y_all[k].end(), y[k].begin(), y[k].end());
  }
  ASSERT_TRUE(id.finished());
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < n; ++k) {
      const std::vector<double> w = id.model(l, k);
      ASSERT_EQ(w.size(), L);
      double err2 = 0.0, ref2 = 0.0;
      for (std::size_t j = 0; j < L; ++j) {
        const auto& sk = s[l * n + k];
        const double ref = j >= B && j - B < sk.size() ? sk[j - B] : 0.0;
        err2 += (w[j] - ref) * (w[j] - ref);
        ref2 += ref * ref;
      }
      EXPECT_LT(10.0 * std::log10(err2 / ref2), -30.0) << "s_" << l << k;
    }
  EXPECT_EQ(id.model(1), id.model(1, 1));
}

}  // namespace
