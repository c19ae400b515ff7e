// Q15 engine beside f32 on the E3 scenario: ns per node-sample and the
// real-time factor at 48 kHz (Google Benchmark). Blocks of 64 frames.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/scenario.hpp"

namespace {

constexpr std::size_t kBlock = 64;

template <class Eng, class T>
void run(benchmark::State& state, double scale) {
  auto sc = anc::make_anc_scenario({});
  sc.config.mu_fast = sc.config.mu_slow = 0.05;
  const std::size_t n = sc.config.nodes;
  auto sig = anc::make_anc_signals(sc, kBlock, 3, 0);
  std::vector<T> x(n * kBlock), d(n * kBlock), e(n * kBlock);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = static_cast<T>(0.1 * sig.x[i] * scale);
    d[i] = static_cast<T>(0.1 * sig.d[i] * scale);
  }
  Eng eng(sc.config);
  anc::BlockIo<T> io;
  io.frames = kBlock;
  io.x = {x.data(), kBlock};
  io.d = {d.data(), kBlock};
  io.e = {e.data(), kBlock};
  for (auto _ : state) {
    eng.process(io);
    benchmark::DoNotOptimize(e.data());
  }
  const double samples = static_cast<double>(state.iterations()) * kBlock * static_cast<double>(n);
  state.counters["ns/node-sample"] = benchmark::Counter(samples * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["x_realtime_48k"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * kBlock / 48000.0, benchmark::Counter::kIsRate);
}

void BM_E3_f32(benchmark::State& s) { run<anc::Engine<float>, float>(s, 1.0); }
void BM_E3_q15(benchmark::State& s) { run<anc::EngineQ15, std::int16_t>(s, 32768.0); }

}  // namespace

BENCHMARK(BM_E3_f32);
BENCHMARK(BM_E3_q15);
BENCHMARK_MAIN();
