// SPDX-License-Identifier: Apache-2.0
// Hardening, the engine's and simulator's part: a burst of
// non-finite input is one watchdog reset per block and node, not one per
// sample; a forced divergence never writes an e or y sample beyond the
// output limit (f32, f64 on every backend, Q15), and the limit leaves a run
// that stays within it bit for bit unchanged; a worker thread that cannot be
// created does not abort.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"
#include "anc/sim/experiment.hpp"
#include "engine_harness.hpp"

using namespace anc;
using namespace anc::test;

namespace {

EngineConfig burst_config() {
  EngineConfig c;
  c.mode = Mode::anc_offline;
  c.nodes = 3;
  c.fast_taps = 8;
  c.slow_taps = 4;
  c.mu_fast = c.mu_slow = 0.01;
  c.combination = combination_matrix(make_ring(3), Combination::metropolis);
  c.secondary = {{0.9, 0.3, -0.1}};
  c.telemetry_capacity = 4096;
  return c;
}

template <class T>
void burst_counts_once_per_block(bool reference) {
  EngineConfig c = burst_config();
  c.reference = reference;
  Rng rng(11);
  const std::size_t frames = 64 * 20, block = 64;
  auto x = cast_vector<T>(gaussian_signal(rng, c.nodes * frames, 0.3));
  auto d = cast_vector<T>(gaussian_signal(rng, c.nodes * frames, 0.3));
  // Node 1: a whole block of NaN (block 10) and 11 Inf samples in block 11;
  // node 2: one NaN in block 3.
  for (std::size_t t = 640; t < 704; ++t) x[1 * frames + t] = std::numeric_limits<T>::quiet_NaN();
  for (std::size_t t = 710; t < 721; ++t) d[1 * frames + t] = std::numeric_limits<T>::infinity();
  x[2 * frames + 200] = std::numeric_limits<T>::quiet_NaN();
  Engine<T> engine(c);
  const auto out = run_blocks(engine, x, d, frames, block);
  for (T v : out.e) ASSERT_TRUE(std::isfinite(v));
  for (T v : out.y) ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(engine.watchdog_resets(0), 0u);
  EXPECT_EQ(engine.watchdog_resets(1), 2u);  // blocks 10 and 11
  EXPECT_EQ(engine.watchdog_resets(2), 1u);
  std::size_t records[3] = {0, 0, 0};
  TelemetryRecord r;
  while (engine.telemetry().try_pop(r))
    if (r.kind == TelemetryRecord::Kind::divergence) ++records[r.node];
  EXPECT_EQ(records[1], 2u);
  EXPECT_EQ(records[2], 1u);
}

/// A run that diverges: μ far beyond stability and a loud secondary path
/// (gain 2.7), so that e = d − s ∗ y exceeds the limit even while |y| is
/// under it.
EngineConfig diverging_config(double limit) {
  EngineConfig c = burst_config();
  c.mu_fast = c.mu_slow = 40.0;
  c.secondary = {{2.5, 1.0, -0.5}};
  c.watchdog_output_limit = limit;
  return c;
}

struct Peaks {
  double e = 0.0, y = 0.0;
  std::uint64_t limited = 0, resets = 0;
};

template <class T, class EngineT>
Peaks peaks(const EngineT& engine, const RunResult<T>& out, double scale) {
  Peaks p;
  for (T v : out.e) p.e = std::max(p.e, std::abs(static_cast<double>(v)) * scale);
  for (T v : out.y) p.y = std::max(p.y, std::abs(static_cast<double>(v)) * scale);
  for (std::size_t k = 0; k < engine.config().nodes; ++k) {
    p.limited += engine.limited_samples(k);
    p.resets += engine.watchdog_resets(k);
  }
  return p;
}

template <class T>
void divergence_stays_within_limit(bool reference, EngineConfig::Layout layout) {
  const double limit = 0.5;
  EngineConfig c = diverging_config(limit);
  c.reference = reference;
  c.layout = layout;
  Rng rng(21);
  const std::size_t frames = 64 * 40;
  const auto x = cast_vector<T>(gaussian_signal(rng, c.nodes * frames, 0.3));
  const auto d = cast_vector<T>(gaussian_signal(rng, c.nodes * frames, 0.3));
  Engine<T> engine(c);
  const Peaks p = peaks(engine, run_blocks(engine, x, d, frames, 64), 1.0);
  EXPECT_LE(p.e, limit);
  EXPECT_LE(p.y, limit);
  EXPECT_GT(p.resets, 0u) << "the run did not diverge";
  EXPECT_GT(p.limited, 0u) << "nothing reached the limit: the test proves nothing";
  EXPECT_EQ(p.e, limit) << "a clamped sample is the limit itself";

  // Without the limit (10^6) the same run writes samples far beyond 0.5.
  c.watchdog_output_limit = 1e6;
  Engine<T> open(c);
  const Peaks q = peaks(open, run_blocks(open, x, d, frames, 64), 1.0);
  EXPECT_GT(q.e, 10 * limit);
}

/// A converging run whose outputs stay within the limit is unchanged by it.
template <class T>
void limit_leaves_quiet_run_unchanged() {
  EngineConfig c = burst_config();
  Rng rng(22);
  const std::size_t frames = 64 * 20;
  const auto x = cast_vector<T>(gaussian_signal(rng, c.nodes * frames, 0.1));
  const auto d = cast_vector<T>(gaussian_signal(rng, c.nodes * frames, 0.1));
  c.watchdog_output_limit = 1.0;
  Engine<T> limited(c);
  const auto a = run_blocks(limited, x, d, frames, 64);
  c.watchdog_output_limit = 1e6;
  Engine<T> open(c);
  const auto b = run_blocks(open, x, d, frames, 64);
  const Peaks p = peaks(limited, a, 1.0);
  ASSERT_LT(p.e, 1.0);
  EXPECT_EQ(p.limited, 0u);
  EXPECT_EQ(a.e, b.e);
  EXPECT_EQ(a.y, b.y);
}

RunResult<std::int16_t> run_q15(EngineQ15& engine, const std::vector<std::int16_t>& x,
                                const std::vector<std::int16_t>& d, std::size_t frames) {
  const std::size_t n = engine.config().nodes;
  RunResult<std::int16_t> r;
  r.e.assign(n * frames, 0);
  r.y.assign(n * frames, 0);
  for (std::size_t t = 0; t < frames; t += 64) {
    BlockIoQ15 io;
    io.frames = std::min<std::size_t>(64, frames - t);
    io.x = {x.data() + t, frames};
    io.d = {d.data() + t, frames};
    io.e = {r.e.data() + t, frames};
    io.y = {r.y.data() + t, frames};
    engine.process(io);
  }
  return r;
}

std::vector<std::int16_t> q15_signal(Rng& rng, std::size_t count, double sd) {
  std::vector<std::int16_t> v(count);
  for (auto& s : v)
    s = static_cast<std::int16_t>(std::clamp(std::lround(sd * rng.gaussian() * 32768.0), -32768L, 32767L));
  return v;
}

}  // namespace

TEST(OutputLimit, FloatReferenceDivergenceStaysWithin) {
  divergence_stays_within_limit<float>(true, EngineConfig::Layout::automatic);
}
TEST(OutputLimit, FloatNodeLanesDivergenceStaysWithin) {
  divergence_stays_within_limit<float>(false, EngineConfig::Layout::node_lanes);
}
TEST(OutputLimit, FloatTapLanesDivergenceStaysWithin) {
  divergence_stays_within_limit<float>(false, EngineConfig::Layout::tap_lanes);
}
TEST(OutputLimit, DoubleReferenceDivergenceStaysWithin) {
  divergence_stays_within_limit<double>(true, EngineConfig::Layout::automatic);
}
TEST(OutputLimit, DoubleOptimizedDivergenceStaysWithin) {
  divergence_stays_within_limit<double>(false, EngineConfig::Layout::automatic);
}
TEST(OutputLimit, FloatQuietRunUnchanged) { limit_leaves_quiet_run_unchanged<float>(); }
TEST(OutputLimit, DoubleQuietRunUnchanged) { limit_leaves_quiet_run_unchanged<double>(); }

TEST(OutputLimit, Q15DivergenceStaysWithin) {
  const double limit = 0.25;  // 8192 LSB
  EngineConfig c = diverging_config(limit);
  c.mu_fast = c.mu_slow = 0.9;
  c.normalized = false;
  c.secondary = {{0.9, 0.5, -0.4}};  // Q15 taps lie in [−1, 1)
  Rng rng(23);
  const std::size_t frames = 64 * 40;
  const auto x = q15_signal(rng, c.nodes * frames, 0.3);
  const auto d = q15_signal(rng, c.nodes * frames, 0.3);
  EngineQ15 engine(c);
  const Peaks p = peaks(engine, run_q15(engine, x, d, frames), 1.0);
  EXPECT_LE(p.e, 8192.0);
  EXPECT_LE(p.y, 8192.0);
  EXPECT_EQ(p.e, 8192.0);
  EXPECT_GT(p.limited, 0u);

  // At full scale (1.0) nothing is clamped beyond the int16 saturation: the
  // same outputs as a limit far above it, except where the watchdog trips.
  c.watchdog_output_limit = 1.0;
  c.mu_fast = c.mu_slow = 0.001;
  EngineQ15 full(c);
  const auto a = run_q15(full, x, d, frames);
  c.watchdog_output_limit = 1e6;
  EngineQ15 open(c);
  const auto b = run_q15(open, x, d, frames);
  EXPECT_EQ(full.limited_samples(0) + full.watchdog_resets(0), 0u);
  EXPECT_EQ(a.e, b.e);
  EXPECT_EQ(a.y, b.y);
}

TEST(WatchdogBurst, FloatOptimizedCountsOncePerBlockAndNode) { burst_counts_once_per_block<float>(false); }
TEST(WatchdogBurst, FloatReferenceCountsOncePerBlockAndNode) { burst_counts_once_per_block<float>(true); }
TEST(WatchdogBurst, DoubleOptimizedCountsOncePerBlockAndNode) { burst_counts_once_per_block<double>(false); }

// `anc experiment` when a worker thread cannot be created: the address space
// is capped in a child process so that thread stacks cannot be mapped; the
// trials must still all run (on fewer threads) instead of std::terminate.
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#  if defined(__has_feature)
#    if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#      define ANC_TEST_NO_RLIMIT_AS
#    endif
#  endif
#else
#  define ANC_TEST_NO_RLIMIT_AS
#endif

TEST(ExperimentThreads, WorkerThatCannotStartIsNotACrash) {
#ifdef ANC_TEST_NO_RLIMIT_AS
  GTEST_SKIP() << "the sanitizers reserve more address space than the cap allows";
#else
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    long vm_kb = 0;
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmSize:", 0) == 0) vm_kb = std::stol(line.substr(7));
    const rlim_t cap = static_cast<rlim_t>(vm_kb + 24 * 1024) * 1024;  // room for ~2 thread stacks
    const struct rlimit rl{cap, cap};
    if (vm_kb == 0 || ::setrlimit(RLIMIT_AS, &rl) != 0) ::_exit(4);
    const std::size_t trials = 64;
    const auto mean = experiment::mean_over_trials(
        trials, trials, 1, [](std::uint64_t t, std::span<double> out) { out[0] = static_cast<double>(t); }, {});
    ::_exit(mean.size() == 1 && mean[0] == 31.5 ? 0 : 3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 0);
#endif
}
