// SPDX-License-Identifier: Apache-2.0
// Google Benchmark suite of the engine (issue: performance). Run with
// tools/bench. Rows:
//   BM_Peak/<f32|f64>                 single-core FMA peak of this machine
//   BM_Fir, BM_Decimator, BM_Adapt, BM_Combine   the dsp kernels (scalar reference kernels)
//   BM_Engine<T>/<impl>/<size>/N/B    the whole engine, impl = soa (optimized) or
//                                     reference (scalar path); size = paper | large
//   BM_Liquid/<size>/N/B              the liquid-dsp peer composition (f32)
//   BM_Latency<T>/<size>/N/B          per-call latency distribution (p50/p99/p99.9/max)
// Counters: ns_per_sample, ns_per_node_sample, rtf_16k, rtf_48k, GFLOPs (analytic
// count, bench_setup.hpp), frac_peak (GFLOP/s over the measured FMA peak).
//   BM_EngineQ15/<size>/N/B           the Q15 fixed-point engine (EngineQ15), same network;
//                                     GFLOPs there counts the same analytic operations
//                                     (integer multiply-adds), no fraction of peak
//   BM_LatencyQ15/<size>/N/B          its per-call latency
// (This replaces the separate q15_bench of the Q15 issue.)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "anc/dsp/decimator.hpp"
#include "anc/dsp/fir.hpp"
#include "anc/dsp/kernels.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/platform/denormals.hpp"
#include "bench_setup.hpp"
#include "peak_fma.hpp"
#ifdef ANC_BENCH_LIQUID
#  include "peer_liquid.hpp"
#endif

using namespace anc;
using namespace anc::bench;

namespace {

Peak g_peak32, g_peak64;

const Sizes& size_of(int s) { return s == 0 ? kPaper : kLarge; }
const char* size_name(int s) { return s == 0 ? "paper" : "large"; }

void set_counters(benchmark::State& st, double samples, std::size_t nodes, double flops_per_sample, double peak) {
  using C = benchmark::Counter;
  st.counters["ns_per_sample"] = C(samples * 1e-9, C::kIsRate | C::kInvert);
  st.counters["ns_per_node_sample"] = C(samples * static_cast<double>(nodes) * 1e-9, C::kIsRate | C::kInvert);
  st.counters["rtf_16k"] = C(samples / 16000.0, C::kIsRate);
  st.counters["rtf_48k"] = C(samples / 48000.0, C::kIsRate);
  st.counters["GFLOPs"] = C(samples * flops_per_sample * 1e-9, C::kIsRate);
  if (peak > 0) st.counters["frac_peak"] = C(samples * flops_per_sample * 1e-9 / peak, C::kIsRate);
}

// --- peak ---------------------------------------------------------------------
void BM_Peak(benchmark::State& st) {
  const bool f64 = st.range(0) == 1;
  Peak p;
  for (auto _ : st) p = f64 ? peak_fma_f64(0.3) : peak_fma_f32(0.3);
  (f64 ? g_peak64 : g_peak32) = p;
  st.counters["GFLOPs"] = p.gflops;
  st.SetLabel(p.isa);
}

// --- kernels ------------------------------------------------------------------
template <class T>
void BM_Fir(benchmark::State& st) {
  const auto taps_n = static_cast<std::size_t>(st.range(0));
  std::vector<T> taps(taps_n, T(0.1)), state(dsp::Fir<T>::state_size(taps_n)), buf(256, T(0.5));
  dsp::Fir<T> fir(taps, state);
  for (auto _ : st) {
    fir.process(buf, buf);
    benchmark::DoNotOptimize(buf.data());
  }
  set_counters(st, static_cast<double>(st.iterations()) * 256, 1, 2.0 * static_cast<double>(taps_n), 0);
}
template <class T>
void BM_Decimator(benchmark::State& st) {
  const auto taps_n = static_cast<std::size_t>(st.range(0));
  std::vector<T> taps(taps_n, T(0.03)), state(dsp::PolyphaseDecimator<T>::state_size(taps_n)), in(256, T(0.5)),
      out(128);
  dsp::PolyphaseDecimator<T> dec(taps, 2, 0, state);
  for (auto _ : st) {
    benchmark::DoNotOptimize(dec.process(in, out));
    benchmark::ClobberMemory();
  }
  set_counters(st, static_cast<double>(st.iterations()) * 256, 1, static_cast<double>(taps_n), 0);
}
template <class T>
void BM_Adapt(benchmark::State& st) {
  const auto m = static_cast<std::size_t>(st.range(0));
  std::vector<T> w(m, T(0.1)), r(m, T(0.2));
  for (auto _ : st) {
    dsp::lms_adapt(w.data(), w.data(), r.data(), T(1), T(1e-3), m);
    benchmark::DoNotOptimize(w.data());
  }
  set_counters(st, static_cast<double>(st.iterations()), 1, 3.0 * static_cast<double>(m), 0);
}
/// The combine of all nodes: w_k = Σ_l c_lk φ_l over the E3 graph (CSR, axpy).
template <class T>
void BM_Combine(benchmark::State& st) {
  const auto n = static_cast<std::size_t>(st.range(0));
  const Sizes& s = size_of(static_cast<int>(st.range(1)));
  const std::size_t m = s.m1 + s.m2;
  const EngineConfig c = bench_config(n, s);
  std::vector<std::uint32_t> row(n + 1, 0), col;
  std::vector<T> cv;
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t l = 0; l < n; ++l)
      if (c.combination(l, k) != 0.0)
        col.push_back(static_cast<std::uint32_t>(l)), cv.push_back(T(c.combination(l, k)));
    row[k + 1] = static_cast<std::uint32_t>(col.size());
  }
  std::vector<T> phi(n * m, T(0.1)), w(n * m);
  for (auto _ : st) {
    for (std::size_t k = 0; k < n; ++k) {
      T* wo = &w[k * m];
      std::fill_n(wo, m, T{});
      for (std::uint32_t j = row[k]; j < row[k + 1]; ++j) dsp::axpy(wo, &phi[col[j] * m], cv[j], m);
    }
    benchmark::DoNotOptimize(w.data());
  }
  set_counters(st, static_cast<double>(st.iterations()), n, 2.0 * static_cast<double>(col.size() * m), 0);
  st.SetLabel(size_name(static_cast<int>(st.range(1))));
}

// --- the whole engine ---------------------------------------------------------
template <class Eng, class T>
void run_engine(benchmark::State& st, Eng& engine, const EngineConfig& c, std::size_t block, double peak) {
  Signals<T> sig = make_signals<T>(c.nodes, 4096);
  std::size_t t = 0;
  for (std::size_t i = 0; i < 4096 / block; ++i) engine.process(block_at(sig, i * block, block));  // warm-up
  for (auto _ : st) {
    if (t + block > sig.frames) t = 0;
    engine.process(block_at(sig, t, block));
    t += block;
  }
  benchmark::DoNotOptimize(sig.e.data());
  set_counters(st, static_cast<double>(st.iterations() * block), c.nodes,
               flops_per_node_sample(c) * static_cast<double>(c.nodes), peak);
}

template <class T>
void BM_Engine(benchmark::State& st) {
  const bool reference = st.range(0) == 1;
  const int size = static_cast<int>(st.range(1));
  const auto n = static_cast<std::size_t>(st.range(2));
  const auto block = static_cast<std::size_t>(st.range(3));
  const EngineConfig c = bench_config(n, size_of(size), reference);
  Engine<T> engine(c);
  run_engine<Engine<T>, T>(st, engine, c, block, std::is_same_v<T, float> ? g_peak32.gflops : g_peak64.gflops);
  st.SetLabel(std::string(engine.kernel_name()) + " " + size_name(size));
}

void BM_EngineQ15(benchmark::State& st) {
  const int size = static_cast<int>(st.range(0));
  const auto n = static_cast<std::size_t>(st.range(1));
  const auto block = static_cast<std::size_t>(st.range(2));
  const EngineConfig c = bench_config(n, size_of(size));
  EngineQ15 engine(c);
  run_engine<EngineQ15, std::int16_t>(st, engine, c, block, 0.0);
  st.SetLabel(std::string("q15 ") + size_name(size));
}

void set_latency_counters(benchmark::State& st, const Latency& l) {
  st.counters["p50_us"] = l.p50_us;
  st.counters["p99_us"] = l.p99_us;
  st.counters["p999_us"] = l.p999_us;
  st.counters["max_us"] = l.max_us;
  st.counters["calls"] = static_cast<double>(l.calls);
}

void BM_LatencyQ15(benchmark::State& st) {
  const auto n = static_cast<std::size_t>(st.range(1));
  const auto block = static_cast<std::size_t>(st.range(2));
  const EngineConfig c = bench_config(n, size_of(static_cast<int>(st.range(0))));
  EngineQ15 engine(c);
  Signals<std::int16_t> sig = make_signals<std::int16_t>(n, 4096);
  Latency l;
  for (auto _ : st) l = measure_latency(engine, sig, block, 100000, 10000);
  set_latency_counters(st, l);
  st.SetLabel("q15");
}

#ifdef ANC_BENCH_LIQUID
void BM_Liquid(benchmark::State& st) {
  const int size = static_cast<int>(st.range(0));
  const auto n = static_cast<std::size_t>(st.range(1));
  const auto block = static_cast<std::size_t>(st.range(2));
  const EngineConfig c = bench_config(n, size_of(size));
  LiquidNetwork net(c);
  run_engine<LiquidNetwork, float>(st, net, c, block, g_peak32.gflops);
  st.SetLabel(std::string("liquid-dsp ") + size_name(size));
}
#endif

template <class T>
void BM_Latency(benchmark::State& st) {
  const int size = static_cast<int>(st.range(0));
  const auto n = static_cast<std::size_t>(st.range(1));
  const auto block = static_cast<std::size_t>(st.range(2));
  const EngineConfig c = bench_config(n, size_of(size));
  Engine<T> engine(c);
  Signals<T> sig = make_signals<T>(n, 4096);
  Latency l;
  for (auto _ : st) l = measure_latency(engine, sig, block, 100000, 10000);
  set_latency_counters(st, l);
  st.SetLabel(std::string(engine.kernel_name()) + " " + size_name(size));
}

/// Engine rows for one sample type: {soa, reference} × {paper, large} × N × B.
/// The reference rows run at B = 64 only (block size barely matters there).
template <class T>
void engine_rows(const char* name) {
  auto* b = benchmark::RegisterBenchmark(name, BM_Engine<T>);
  b->ArgNames({"ref", "size", "N", "B"});
  for (long size : {0L, 1L})
    for (long n : {1L, 10L, 20L, 100L}) {
      for (long block : {1L, 16L, 64L, 256L}) b->Args({0, size, n, block});
      b->Args({1, size, n, 64});
    }
  b->MinTime(0.05)->UseRealTime();
}

}  // namespace

int main(int argc, char** argv) {
  // The benchmark thread runs with FTZ/DAZ set, as the audio callbacks of
  // platform/ do before they call the engine: Engine::process's own guard then
  // finds the mode set and does not write MXCSR (see denormals.hpp).
  anc::platform::ScopedNoDenormals thread_mode;
  benchmark::Initialize(&argc, argv);
  benchmark::RegisterBenchmark("BM_Peak", BM_Peak)->ArgName("f64")->Arg(0)->Arg(1)->Iterations(1);
  for (long taps : {8L, 128L}) {
    benchmark::RegisterBenchmark("BM_Fir<f32>", BM_Fir<float>)->Arg(taps)->MinTime(0.02);
    benchmark::RegisterBenchmark("BM_Fir<f64>", BM_Fir<double>)->Arg(taps)->MinTime(0.02);
  }
  benchmark::RegisterBenchmark("BM_Decimator<f32>", BM_Decimator<float>)->Arg(33)->MinTime(0.02);
  benchmark::RegisterBenchmark("BM_Decimator<f64>", BM_Decimator<double>)->Arg(33)->MinTime(0.02);
  for (long m : {24L, 320L}) {
    benchmark::RegisterBenchmark("BM_Adapt<f32>", BM_Adapt<float>)->Arg(m)->MinTime(0.02);
    benchmark::RegisterBenchmark("BM_Adapt<f64>", BM_Adapt<double>)->Arg(m)->MinTime(0.02);
  }
  for (long size : {0L, 1L})
    for (long n : {10L, 100L}) {
      benchmark::RegisterBenchmark("BM_Combine<f32>", BM_Combine<float>)->Args({n, size})->MinTime(0.02);
      benchmark::RegisterBenchmark("BM_Combine<f64>", BM_Combine<double>)->Args({n, size})->MinTime(0.02);
    }
  engine_rows<float>("BM_Engine<f32>");
  engine_rows<double>("BM_Engine<f64>");
  {
    auto* q = benchmark::RegisterBenchmark("BM_EngineQ15", BM_EngineQ15);
    q->ArgNames({"size", "N", "B"});
    for (long size : {0L, 1L})
      for (long n : {1L, 10L, 20L, 100L})
        for (long block : {1L, 16L, 64L, 256L}) q->Args({size, n, block});
    q->MinTime(0.05)->UseRealTime();
  }
#ifdef ANC_BENCH_LIQUID
  auto* lq = benchmark::RegisterBenchmark("BM_Liquid<f32>", BM_Liquid);
  lq->ArgNames({"size", "N", "B"});
  for (long size : {0L, 1L})
    for (long n : {1L, 10L, 20L, 100L}) lq->Args({size, n, 64});
  lq->Args({0, 10, 1});
  lq->MinTime(0.05)->UseRealTime();
#endif
  for (long block : {1L, 64L}) {
    benchmark::RegisterBenchmark("BM_Latency<f32>", BM_Latency<float>)
        ->ArgNames({"size", "N", "B"})
        ->Args({0, 10, block})
        ->Iterations(1)
        ->UseRealTime();
    benchmark::RegisterBenchmark("BM_Latency<f64>", BM_Latency<double>)
        ->ArgNames({"size", "N", "B"})
        ->Args({0, 10, block})
        ->Iterations(1)
        ->UseRealTime();
    if (block == 1)  // (B = 64: 10⁵ calls of the Q15 engine take ~15 s)
      benchmark::RegisterBenchmark("BM_LatencyQ15", BM_LatencyQ15)
          ->ArgNames({"size", "N", "B"})
          ->Args({0, 10, block})
          ->Iterations(1)
          ->UseRealTime();
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
