// SPDX-License-Identifier: Apache-2.0
// Hardening, the engine's and simulator's part: a burst of
// non-finite input is one watchdog reset per block and node, not one per
// sample; a worker thread that cannot be created does not abort.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "anc/engine/engine.hpp"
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

}  // namespace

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
