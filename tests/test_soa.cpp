// SPDX-License-Identifier: Apache-2.0
// The optimized structure-of-arrays engine path against the scalar reference
// path (EngineConfig::reference = true), for every mode, strategy, update
// schedule, combine_every, NLMS/leakage option, slow-channel source, block
// split, node count (one and several vector chunks, with padding lanes),
// non-finite inputs, output-watchdog trips, and every instruction-set variant
// the CPU runs, for both optimized layouts: nodes in lanes (SoA, both
// variants below) and taps in lanes (node-major, EngineConfig::Layout::
// tap_lanes; fast variant only, diffusion only: centralized falls back to
// SoA, which the test checks by the kernel name). The "_long" cases (37 + 19
// taps, 20-tap paths, Δ = 3) span several 64-byte pad units per row:
//
// - bit_exact = true: the kernels sum every per-node quantity in the
//   reference's order and are compiled without FP contraction, so on the
//   portable build (ANC_NATIVE=OFF, the reference then has no FMA either) the
//   outputs must be bit-identical. With ANC_NATIVE the reference may be
//   contracted to FMAs by the compiler; then the tolerance below applies.
// - bit_exact = false (the default, fast): partial sums and FMAs. Tolerance:
//   max |opt − ref| over a stream of 1500 frames ≤ 1e-4 (float) / 1e-10
//   (double) of the RMS of the reference stream, for e, y, w and h, i.e. an
//   error-to-signal ratio below −80 dB (float) / −200 dB (double); the float
//   bound is ~1000 ulps of accumulated rounding through the adaptive feedback.
//   Watchdog resets and divergence records must be the same events. The fast
//   path must also be bit-identical to itself across block splits wherever
//   the reference is (the block-rate weight watchdog makes some splits differ).
//   Exception: the unstable-μ cases (μ = 3) diverge exponentially, so any
//   rounding difference grows until a watchdog trip and the two paths trip at
//   different instants. There the fast variant must agree to the tolerance up
//   to the reference's first trip, trip too, and keep its outputs finite.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "layout_policy.hpp"  // engine/src: the internal layout policy

using namespace anc;

namespace {

struct Case {
  std::string name;
  Mode mode = Mode::anc_offline;
  Strategy strategy = Strategy::diffusion;
  Update update = Update::every_sample;
  std::size_t combine_every = 1;
  bool normalized = false;
  double leakage = 0.0;
  bool separate_slow = false;
  std::size_t nodes = 5;
  std::size_t m1 = 6, m2 = 3, decimation = 2, phase = 0;
  double mu = 0.02;
  bool nan_inputs = false;  // non-finite samples at slow instants (watchdog, input side)
  bool long_paths = false;  // 20-tap secondary paths, 33-tap decimator
  double radius = 0.5;      // of the geometric graph
};

EngineConfig config_for(const Case& cs, Rng& rng) {
  EngineConfig c;
  c.mode = cs.mode;
  c.nodes = cs.nodes;
  c.fast_taps = cs.m1;
  c.slow_taps = cs.m2;
  c.decimation = cs.decimation;
  c.phase = cs.phase;
  c.decimator_taps = cs.long_paths ? 33 : 9;
  c.mu_fast = cs.normalized ? 0.3 : cs.mu;
  c.mu_slow = cs.normalized ? 0.2 : 0.75 * cs.mu;
  c.normalized = cs.normalized;
  c.leakage = cs.leakage;
  c.update = cs.update;
  c.combine_every = cs.combine_every;
  c.strategy = cs.strategy;
  c.separate_slow_input = cs.separate_slow;
  c.combination = combination_matrix(make_geometric(cs.nodes, cs.radius, 7), Combination::metropolis);
  c.telemetry_capacity = 4096;
  if (cs.mode != Mode::estimation) {
    for (std::size_t k = 0; k < c.nodes; ++k) {
      std::vector<double> s(cs.long_paths ? 18 + k % 3 : 2 + k % 3);
      for (std::size_t i = 0; i < s.size(); ++i) s[i] = 0.5 * rng.gaussian() / (1.0 + 0.3 * static_cast<double>(i));
      s[0] = 1.0;
      c.secondary.push_back(s);
    }
    if (cs.mode == Mode::anc_live) c.secondary_model = c.secondary;
  }
  return c;
}

template <class T>
struct RunOut {
  std::vector<T> e, y, w, h;
  std::vector<std::uint32_t> resets;
  std::vector<TelemetryRecord> telemetry;  // per-block records (the 64-frame split only)
  std::vector<std::uint32_t> divergences;  // nodes of the divergence records, in order
};

template <class T>
RunOut<T> run(const EngineConfig& c, const std::vector<T>& x, const std::vector<T>& d, const std::vector<T>& s,
              std::size_t frames, const std::vector<std::size_t>& blocks) {
  Engine<T> engine(c);
  RunOut<T> r;
  const std::size_t n = c.nodes;
  r.e.assign(n * frames, T{});
  r.y.assign(n * frames, T{});
  std::size_t t = 0, b = 0;
  // The control messages act at an instant n with n mod Δ == 0 (see the
  // docs/performance.md, "Known differences from the reference path").
  const std::size_t mid = frames / 2 - (frames / 2) % c.decimation;
  while (t < frames) {
    if (t == mid) {  // control in the middle: a node reset and a new step size
      (void)engine.control().try_push({ControlMessage::Kind::reset, 1, 0.0});
      (void)engine.control().try_push({ControlMessage::Kind::set_mu_fast, -1, 0.5 * c.mu_fast});
    }
    BlockIo<T> io;
    io.frames = std::min(blocks[b++ % blocks.size()], frames - t);
    if (t < mid && t + io.frames > mid) io.frames = mid - t;
    io.x = {x.data() + t, frames};
    io.d = {d.data() + t, frames};
    if (c.separate_slow_input) io.slow = {s.data() + t, frames};
    io.e = {r.e.data() + t, frames};
    io.y = {r.y.data() + t, frames};
    engine.process(io);
    t += io.frames;
  }
  for (std::size_t k = 0; k < n; ++k) {
    for (T v : engine.fast_weights(k)) r.w.push_back(v);
    for (T v : engine.slow_weights(k)) r.h.push_back(v);
    r.resets.push_back(engine.watchdog_resets(k));
  }
  TelemetryRecord rec;
  while (engine.telemetry().try_pop(rec))
    if (rec.kind == TelemetryRecord::Kind::divergence) {
      r.divergences.push_back(rec.node);
    } else if (blocks.size() == 1 && blocks[0] == 64) {
      r.telemetry.push_back(rec);
    }
  return r;
}

template <class T>
double max_rel_diff(const std::vector<T>& a, const std::vector<T>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double ref = static_cast<double>(a[i]);
    const double diff = std::abs(static_cast<double>(b[i]) - ref) / std::max(1.0, std::abs(ref));
    m = std::max(m, diff);
  }
  return m;
}

/// max |b − a| / RMS(a): the error-to-signal ratio in amplitude.
template <class T>
double max_diff_over_rms(const std::vector<T>& a, const std::vector<T>& b) {
  double m = 0.0, p = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    m = std::max(m, std::abs(static_cast<double>(b[i]) - static_cast<double>(a[i])));
    p += static_cast<double>(a[i]) * static_cast<double>(a[i]);
  }
  const double rms = a.empty() ? 0.0 : std::sqrt(p / static_cast<double>(a.size()));
  return rms > 0.0 ? m / rms : m;
}

/// The first frame after which the reference has reset a node (block size 1).
template <class T>
std::size_t first_trip(EngineConfig c, const std::vector<T>& x, const std::vector<T>& d, std::size_t frames) {
  c.reference = true;
  Engine<T> engine(c);
  std::vector<T> e(c.nodes);
  for (std::size_t t = 0; t < frames; ++t) {
    BlockIo<T> io;
    io.frames = 1;
    io.x = {x.data() + t, frames};
    io.d = {d.data() + t, frames};
    io.e = {e.data(), 1};
    engine.process(io);
    for (std::size_t k = 0; k < c.nodes; ++k)
      if (engine.watchdog_resets(k) != 0) return t;
  }
  return frames;
}

/// max_diff_over_rms over frames [0, upto) of every node.
template <class T>
double prefix_diff(const std::vector<T>& a, const std::vector<T>& b, std::size_t nodes, std::size_t frames,
                   std::size_t upto) {
  std::vector<T> pa, pb;
  for (std::size_t k = 0; k < nodes; ++k)
    for (std::size_t t = 0; t < upto; ++t) pa.push_back(a[k * frames + t]), pb.push_back(b[k * frames + t]);
  return max_diff_over_rms(pa, pb);
}

template <class T>
bool same(const RunOut<T>& a, const RunOut<T>& b) {
  return a.e == b.e && a.y == b.y && a.w == b.w && a.h == b.h && a.resets == b.resets;
}

template <class T>
void check_case(const Case& cs) {
  Rng rng(11, 3);
  EngineConfig c = config_for(cs, rng);
  const std::size_t frames = 1500;
  std::vector<T> x(c.nodes * frames), d(c.nodes * frames), s(c.nodes * frames);
  for (auto& v : x) v = static_cast<T>(0.7 * rng.gaussian());
  for (auto& v : d) v = static_cast<T>(0.7 * rng.gaussian());
  for (auto& v : s) v = static_cast<T>(0.7 * rng.gaussian());
  if (cs.nan_inputs) {
    // At instants n with (n − δ) mod Δ == 0 (see docs/performance.md, "Known differences from the reference path", on
    // the decimator phase after a reset).
    x[2 * frames + 400] = std::numeric_limits<T>::quiet_NaN();
    d[0 * frames + 600] = std::numeric_limits<T>::infinity();
    if (cs.separate_slow) s[(c.nodes - 1) * frames + 800] = -std::numeric_limits<T>::infinity();
  }
  // The weight-norm watchdog acts per block, so each split has its own reference run.
  const std::vector<std::vector<std::size_t>> splits = {{1}, {7}, {64}, {300}, {13, 1, 64, 2}};
  std::vector<RunOut<T>> refs;
  c.reference = true;
  for (const auto& blocks : splits) refs.push_back(run(c, x, d, s, frames, blocks));
  const double tol = std::is_same_v<T, float> ? 1e-4 : 1e-10;
  const bool chaotic = cs.mu > 1.0;
  const std::size_t trip0 = chaotic ? first_trip(c, x, d, frames) : frames;
  double worst = 0.0;  // of the fast variants, reported below
  std::size_t split_checks = 0;
  using Layout = EngineConfig::Layout;
  for (Layout layout : {Layout::node_lanes, Layout::tap_lanes})
    for (auto simd : {EngineConfig::Simd::generic, EngineConfig::Simd::avx2, EngineConfig::Simd::best})
      for (bool exact : {true, false}) {
        if (layout == Layout::tap_lanes && exact) continue;  // the node-major layout has no exact variant
        c.reference = false;
        c.simd = simd;
        c.bit_exact = exact;
        c.layout = layout;
        Engine<T> probe(c);
        const std::string variant = probe.kernel_name();
        if (layout == Layout::tap_lanes) {
          // Diffusion runs node-major; centralized falls back to the SoA layout (tested above).
          ASSERT_EQ(variant.rfind(cs.strategy == Strategy::diffusion ? "taps-" : "soa-", 0), 0u) << variant;
          if (cs.strategy != Strategy::diffusion) continue;
        }
        std::vector<RunOut<T>> opts;
        for (std::size_t b = 0; b < splits.size(); ++b) {
          const std::vector<std::size_t>& blocks = splits[b];
          const RunOut<T>& ref = refs[b];
          opts.push_back(run(c, x, d, s, frames, blocks));
          const RunOut<T>& opt = opts.back();
          SCOPED_TRACE(cs.name + " " + variant + " first block " + std::to_string(blocks[0]));
#ifdef ANC_TEST_SOA_EXACT
          const bool identical = exact;  // portable build: the exact variant is the reference bit for bit
#else
          const bool identical = false;  // ANC_NATIVE: the reference itself may be contracted
#endif
          if (chaotic && !identical) {
            ASSERT_GT(trip0, 10u);
            ASSERT_LT(trip0, frames);
            EXPECT_LE(prefix_diff(ref.e, opt.e, c.nodes, frames, trip0), tol);
            EXPECT_LE(prefix_diff(ref.y, opt.y, c.nodes, frames, trip0), tol);
            std::uint32_t total = 0;
            for (auto r : opt.resets) total += r;
            EXPECT_GT(total, 0u);
            for (T v : opt.e) ASSERT_TRUE(std::isfinite(v));
            for (T v : opt.y) ASSERT_TRUE(std::isfinite(v));
            if (same(refs[0], ref)) {
              EXPECT_TRUE(same(opts[0], opt)) << "block split changes the " << variant << " result";
            }
            continue;
          }
          ASSERT_EQ(ref.resets, opt.resets);
          ASSERT_EQ(ref.divergences, opt.divergences);
          if (!opt.telemetry.empty()) {
            ASSERT_EQ(ref.telemetry.size(), opt.telemetry.size());
          }
#ifdef ANC_TEST_SOA_EXACT
          if (exact) {
            for (std::size_t i = 0; i < ref.e.size(); ++i)
              if (ref.e[i] != opt.e[i]) {
                ADD_FAILURE() << "first difference at node " << i / frames << " frame " << i % frames << ": "
                              << ref.e[i] << " vs " << opt.e[i] << " (max relative " << max_rel_diff(ref.e, opt.e)
                              << ")";
                break;
              }
            EXPECT_TRUE(ref.e == opt.e);
            EXPECT_TRUE(ref.y == opt.y);
            EXPECT_TRUE(ref.w == opt.w);
            EXPECT_TRUE(ref.h == opt.h);
            for (std::size_t i = 0; i < opt.telemetry.size(); ++i) {  // same split: the block sums agree
              EXPECT_EQ(ref.telemetry[i].error_power, opt.telemetry[i].error_power);
              EXPECT_EQ(ref.telemetry[i].weight_norm, opt.telemetry[i].weight_norm);
            }
          }
#endif
          const double de = max_diff_over_rms(ref.e, opt.e), dy = max_diff_over_rms(ref.y, opt.y),
                       dw = max_diff_over_rms(ref.w, opt.w), dh = max_diff_over_rms(ref.h, opt.h);
          EXPECT_LE(de, tol);
          EXPECT_LE(dy, tol);
          EXPECT_LE(dw, tol);
          EXPECT_LE(dh, tol);
          if (!exact) worst = std::max({worst, de, dy, dw, dh});
          for (T v : opt.e) ASSERT_TRUE(std::isfinite(v));
          for (T v : opt.y) ASSERT_TRUE(std::isfinite(v));
          // Block-split invariance of the SoA path itself.
          if (same(refs[0], ref)) {
            EXPECT_TRUE(same(opts[0], opt)) << "block split changes the " << variant << " result";
            ++split_checks;
          }
        }
      }
  if (!chaotic) {
    EXPECT_GT(split_checks, 0u);  // the invariance check must not be vacuous
  }
  std::printf("%s: fast variants, max |opt - ref| / RMS(ref) = %.2e (tolerance %.0e)\n", cs.name.c_str(), worst, tol);
}

std::vector<Case> cases() {
  std::vector<Case> v;
  auto add = [&](Case c) { v.push_back(c); };
  for (Mode m : {Mode::estimation, Mode::anc_offline, Mode::anc_live}) {
    const std::string mn = m == Mode::estimation ? "est" : m == Mode::anc_offline ? "offline" : "live";
    Case c;
    c.mode = m;
    c.name = mn;
    add(c);
    Case s = c;
    s.update = Update::slow_rate, s.phase = 1, s.name = mn + "_slowrate_phase1";
    add(s);
    Case k = c;
    k.combine_every = 3, k.name = mn + "_combine3";
    add(k);
    Case nl = c;
    nl.normalized = true, nl.leakage = 0.01, nl.name = mn + "_nlms_leak";
    add(nl);
    Case cz = c;
    cz.strategy = Strategy::centralized, cz.name = mn + "_central";
    add(cz);
    Case sep = c;
    sep.separate_slow = true, sep.decimation = 3, sep.name = mn + "_separate_d3";
    add(sep);
    Case one = c;
    one.nodes = 1, one.name = mn + "_one_node";
    add(one);
    Case many = c;
    many.nodes = 21, many.name = mn + "_21_nodes";  // two float chunks, three double chunks
    add(many);
    // Sparser graphs in one float lane vector (10 nodes, neighbourhoods of 2
    // to 8; 15 nodes, one padding lane): the fast SoA kernel's slot combine
    // with helper lanes and extra broadcasts (soa_core.cpp plan_slots;
    // double needs two vectors). Skipping the helper fold fails 62 cases.
    Case sparse = c;
    sparse.nodes = 10, sparse.radius = 0.45, sparse.name = mn + "_10_nodes_sparse";
    add(sparse);
    Case sparse15 = c;
    sparse15.nodes = 15, sparse15.radius = 0.4, sparse15.name = mn + "_15_nodes_sparse";
    add(sparse15);
    Case sr = c;
    sr.m2 = 0, sr.name = mn + "_single_rate";
    add(sr);
    // Several pad units per row (and partial ones): 37 + 19 taps, a 20-tap
    // secondary path, a 33-tap decimator (Δ = 3).
    Case lg = c;
    lg.m1 = 37, lg.m2 = 19, lg.decimation = 3, lg.long_paths = true, lg.mu = 0.004, lg.name = mn + "_long";
    add(lg);
    Case lgn = lg;
    lgn.normalized = true, lgn.combine_every = 2, lgn.name = mn + "_long_nlms_combine2";
    add(lgn);
    Case nan = c;
    nan.nan_inputs = true, nan.separate_slow = true, nan.name = mn + "_nan_inputs";
    add(nan);
    Case nanc = nan;
    // Δ = 1: a centralized trip resets nodes already stepped in that sample,
    // which shifts the reference's per-node decimator phase (docs/performance.md, "Known differences from the reference
    // path").
    nanc.strategy = Strategy::centralized, nanc.decimation = 1, nanc.name = mn + "_nan_inputs_central";
    add(nanc);
  }
  // Output-side watchdog trips (unstable μ) at Δ = 1, where the per-node
  // decimator of the reference stays aligned after a reset.
  for (Strategy st : {Strategy::diffusion, Strategy::centralized}) {
    Case u;
    u.mode = Mode::anc_offline;
    u.strategy = st;
    u.decimation = 1;
    u.mu = 3.0;
    u.name = st == Strategy::diffusion ? "unstable_diffusion" : "unstable_central";
    add(u);
  }
  return v;
}

}  // namespace

class SoaVsReference : public ::testing::TestWithParam<Case> {};

TEST_P(SoaVsReference, Float) { check_case<float>(GetParam()); }
TEST_P(SoaVsReference, Double) { check_case<double>(GetParam()); }

INSTANTIATE_TEST_SUITE_P(AllModes, SoaVsReference, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& p) { return p.param.name; });

// The unstable cases must really exercise the output watchdog.
TEST(SoaWatchdog, UnstableStepSizeTripsTheSameNodes) {
  EngineConfig c;
  c.mode = Mode::anc_offline;
  c.nodes = 5;
  c.fast_taps = 6;
  c.slow_taps = 3;
  c.decimation = 1;
  c.mu_fast = c.mu_slow = 3.0;
  c.combination = combination_matrix(make_ring(5), Combination::metropolis);
  c.secondary = {{1.0, 0.4}};
  Rng rng(5);
  const std::size_t frames = 800;
  std::vector<float> x(c.nodes * frames), d(c.nodes * frames);
  for (auto& v : x) v = static_cast<float>(rng.gaussian());
  for (auto& v : d) v = static_cast<float>(rng.gaussian());
  const RunOut<float> opt = run(c, x, d, x, frames, {64});
  std::uint32_t total = 0;
  for (auto r : opt.resets) total += r;
  EXPECT_GT(total, 0u);
}

// Layout::automatic picks the node-major layout exactly from the filter length
// detail::tap_lanes_min_taps() gives for the node count and the vector width the
// kernels run (one tap below it: nodes in lanes), for both sample types and
// every instruction set this CPU runs; and the rule's thresholds are the
// crossovers docs/performance.md lists (f32: 16 lanes of 64 bytes,
// 8 of 32; f64: 8 of 64).
template <class T>
void check_automatic_layout() {
  for (auto simd : {EngineConfig::Simd::generic, EngineConfig::Simd::avx2, EngineConfig::Simd::best})
    for (std::size_t nodes : {1, 2, 3, 4, 6, 8, 10, 13, 16, 17, 24}) {
      const std::size_t taps = detail::tap_lanes_min_taps(nodes, simd_vector_bytes(simd), sizeof(T));
      for (std::size_t total : {taps - 1, taps}) {
        EngineConfig c;
        c.mode = Mode::anc_offline;
        c.nodes = nodes;
        c.slow_taps = total / 4;
        c.fast_taps = total - c.slow_taps;
        c.decimation = 2;
        c.combination = combination_matrix(make_ring(nodes), Combination::metropolis);
        c.secondary = {{1.0, 0.4}};
        c.simd = simd;
        Engine<T> engine(c);
        const std::string name = engine.kernel_name();
        SCOPED_TRACE(name + ", " + std::to_string(nodes) + " nodes, M1 + M2 = " + std::to_string(total));
        EXPECT_EQ(name.rfind(total >= taps ? "taps-" : "soa-", 0), 0u);
        // The resolved instruction set is the one both layouts run (below
        // AVX2: a 128-bit or scalar Highway target, the policy's generic row).
        const std::size_t bytes = simd_vector_bytes(simd);
        if (bytes != 0) {
          EXPECT_NE(name.find(bytes == 64 ? "avx512" : "avx2"), std::string::npos);
        } else {
          EXPECT_EQ(name.find("avx"), std::string::npos);
        }
      }
    }
}

TEST(SoaLayout, AutomaticFollowsTheLaneUtilizationRule) {
  check_automatic_layout<float>();
  check_automatic_layout<double>();
  // f32, AVX-512 (16 lanes): 1, 2, 4, 8, 10, 16 nodes fill 1/8, 2/8, 4/8, 4/8, 5/8, 8/8; 17 nodes need two vectors.
  const std::size_t f = sizeof(float);
  EXPECT_EQ(detail::tap_lanes_min_taps(1, 64, f), 48u);
  EXPECT_EQ(detail::tap_lanes_min_taps(2, 64, f), 48u);
  EXPECT_EQ(detail::tap_lanes_min_taps(4, 64, f), 56u);
  EXPECT_EQ(detail::tap_lanes_min_taps(8, 64, f), 160u);
  EXPECT_EQ(detail::tap_lanes_min_taps(10, 64, f), 280u);
  EXPECT_EQ(detail::tap_lanes_min_taps(16, 64, f), 700u);
  EXPECT_EQ(detail::tap_lanes_min_taps(17, 64, f), 128u);
  // AVX2 (8 f32 lanes), and f64 on AVX-512 (8 lanes): 10 nodes are more than one vector.
  EXPECT_EQ(detail::tap_lanes_min_taps(4, 32, f), 24u);
  EXPECT_EQ(detail::tap_lanes_min_taps(8, 32, f), 48u);
  EXPECT_EQ(detail::tap_lanes_min_taps(10, 32, f), 64u);
  // f64 on AVX-512 (8 lanes, a row of its own): one node per eighth; 10 nodes are two vectors.
  const std::size_t d = sizeof(double);
  EXPECT_EQ(detail::tap_lanes_min_taps(1, 64, d), 16u);
  EXPECT_EQ(detail::tap_lanes_min_taps(4, 64, d), 112u);
  EXPECT_EQ(detail::tap_lanes_min_taps(8, 64, d), 700u);
  EXPECT_EQ(detail::tap_lanes_min_taps(10, 64, d), 96u);
  EXPECT_EQ(detail::tap_lanes_min_taps(4, 32, d), 48u);  // AVX2 f64: 4 lanes all in use, the 32-byte row
  // The generic kernels: 160, and 48 for one node.
  EXPECT_EQ(detail::tap_lanes_min_taps(1, 0, f), 48u);
  EXPECT_EQ(detail::tap_lanes_min_taps(10, 0, f), 160u);
}
