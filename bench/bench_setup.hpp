// SPDX-License-Identifier: Apache-2.0
// Shared set-up of the performance measurements (Google Benchmark suite in
// bench/ and `anc bench`): the benchmark network, its signals, the analytic
// flop count and the per-call latency distribution.
//
// Flop count per node-sample (one multiply or one add = 1 flop; update every
// sample, combine every adaptation), with L_d decimator taps, Δ, M1, M2, model
// length L_s, plant length L_p and n̄ the mean closed-neighbourhood size
// (non-zeros per column of the combination matrix):
//   decimator       2·L_d/Δ          (one output per Δ fast samples; M2 > 0)
//   filtered x′     2·L_s            (FxDMLMS modes)
//   filtered f      2·L_s            (FxDMLMS modes, M2 > 0)
//   output y        2·(M1 + M2)
//   plant s ∗ y     2·L_p            (anc_offline)
//   error           1
//   adapt φ, ψ      2·(M1 + M2) + 2  (+ (M1 + M2) with leakage; +4·(M1+M2)+3 with NLMS)
//   combine         2·n̄·(M1 + M2)
// Paper sizes (M1 16, M2 8, L_s = L_p = 8, Δ 2, L_d 33): 180 + 48·n̄.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/sim/scenario.hpp"

namespace anc::bench {

struct Sizes {
  std::size_t m1 = 16, m2 = 8, ls = 8;
};
inline constexpr Sizes kPaper{16, 8, 8};
inline constexpr Sizes kLarge{256, 64, 128};

/// The E3 network (geometric radius 0.45, Metropolis, FxDMLMS anc_offline,
/// Δ = 2, ŝ = s) at the given sizes and node count.
inline EngineConfig bench_config(std::size_t nodes, const Sizes& s, bool reference = false) {
  AncScenarioOptions o;
  o.nodes = nodes;
  o.fast_taps = s.m1;
  o.slow_taps = s.m2;
  o.secondary_taps = s.ls;
  o.primary_taps = std::max<std::size_t>(16, s.ls);
  o.seed = 1;
  EngineConfig c = make_anc_scenario(o).config;
  c.reference = reference;
  return c;
}

inline double mean_neighbourhood(const EngineConfig& c) {
  if (c.combination.nodes == 0) return 1.0;
  std::size_t nz = 0;
  for (double v : c.combination.c) nz += v != 0.0;
  return static_cast<double>(nz) / static_cast<double>(c.nodes);
}

inline double flops_per_node_sample(const EngineConfig& c) {
  const double m = static_cast<double>(c.fast_taps + c.slow_taps);
  const bool filtered = c.mode != Mode::estimation;
  const double ld = static_cast<double>(decimator_taps_for(c).size());
  const double ls =
      filtered ? static_cast<double>(c.secondary_model.empty() ? c.secondary[0].size() : c.secondary_model[0].size())
               : 0.0;
  const double lp = c.mode == Mode::anc_offline ? static_cast<double>(c.secondary[0].size()) : 0.0;
  double f = 0.0;
  if (c.slow_taps > 0) f += 2.0 * ld / static_cast<double>(c.decimation);
  f += 2.0 * ls;
  if (filtered && c.slow_taps > 0) f += 2.0 * ls;
  f += 2.0 * m + 2.0 * lp + 1.0;
  f += 2.0 * m + 2.0 + (c.leakage > 0.0 ? m : 0.0) + (c.normalized ? 4.0 * m + 3.0 : 0.0);
  f += 2.0 * mean_neighbourhood(c) * m;
  return f;
}

/// Planar white-noise inputs x, d of `frames` samples per node.
template <class T>
struct Signals {
  std::size_t frames = 0;
  std::vector<T> x, d, e, y;
};
template <class T>
Signals<T> make_signals(std::size_t nodes, std::size_t frames, std::uint64_t seed = 7) {
  Rng rng(seed);
  Signals<T> s;
  s.frames = frames;
  s.x.resize(nodes * frames);
  s.d.resize(nodes * frames);
  s.e.assign(nodes * frames, T{});
  s.y.assign(nodes * frames, T{});
  if constexpr (std::is_integral_v<T>) {
    // Q15 samples: the same noise at 0.25 of full scale, clipped.
    auto q = [&] {
      const double v = std::round(0.25 * rng.gaussian() * 32768.0);
      return static_cast<T>(std::clamp(v, -32768.0, 32767.0));
    };
    for (auto& v : s.x) v = q();
    for (auto& v : s.d) v = q();
  } else {
    for (auto& v : s.x) v = static_cast<T>(0.5 * rng.gaussian());
    for (auto& v : s.d) v = static_cast<T>(0.5 * rng.gaussian());
  }
  return s;
}

/// The io of the block starting at frame t (t + frames <= s.frames).
template <class T>
BlockIo<T> block_at(Signals<T>& s, std::size_t t, std::size_t frames) {
  BlockIo<T> io;
  io.frames = frames;
  io.x = {s.x.data() + t, s.frames};
  io.d = {s.d.data() + t, s.frames};
  io.e = {s.e.data() + t, s.frames};
  io.y = {s.y.data() + t, s.frames};
  return io;
}

struct Latency {
  double p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
  std::size_t calls = 0;
};

/// Times `calls` process() calls of `block` frames each after `warmup` calls
/// (steady_clock around each call; the clock read itself, ~20 ns, is included).
template <class Eng, class T>
Latency measure_latency(Eng& engine, Signals<T>& s, std::size_t block, std::size_t calls, std::size_t warmup) {
  std::vector<double> us(calls);
  std::size_t t = 0;
  auto next = [&] {
    if (t + block > s.frames) t = 0;
    const BlockIo<T> io = block_at(s, t, block);
    t += block;
    return io;
  };
  for (std::size_t i = 0; i < warmup; ++i) engine.process(next());
  for (std::size_t i = 0; i < calls; ++i) {
    const BlockIo<T> io = next();
    const auto t0 = std::chrono::steady_clock::now();
    engine.process(io);
    const auto t1 = std::chrono::steady_clock::now();
    us[i] = std::chrono::duration<double, std::micro>(t1 - t0).count();
  }
  std::sort(us.begin(), us.end());
  auto q = [&](double p) { return us[std::min(calls - 1, static_cast<std::size_t>(p * static_cast<double>(calls)))]; };
  Latency l;
  l.p50_us = q(0.5);
  l.p99_us = q(0.99);
  l.p999_us = q(0.999);
  l.max_us = us.back();
  l.calls = calls;
  return l;
}

}  // namespace anc::bench
