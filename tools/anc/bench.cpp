// SPDX-License-Identifier: Apache-2.0
// `anc bench`: the quick performance answer — the engine on the E3 network
// (FxDMLMS, geometric radius 0.45, Metropolis, Δ = 2) at the given sizes,
// timed for about --seconds, then the per-call latency distribution at the
// same block size; --kernel f32 | f64 (Engine, SoA path) or q15 (EngineQ15);
// --algorithm: the coupled plant of SPEC §12 with that controller.
// Prints `ns_per_sample:`, `ns_per_node_sample:`,
// `realtime_factor_48k:`, `latency_p99_us:` first, then more detail.
// --transport zeromq: networked nodes instead (bench_net.cpp).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "anc/engine/engine_q15.hpp"
#include "anc/platform/denormals.hpp"
#include "bench_net.hpp"
#include "bench_setup.hpp"
#include "cli_checks.hpp"
#include "commands.hpp"
#include "peak_fma.hpp"

namespace anc::cli {
namespace {

struct BenchOptions {
  std::string kernel = "f32";
  std::size_t nodes = 10, block = 1, m1 = 16, m2 = 8, ls = 8;
  double seconds = 2.0;
  bool reference = false, exact = false, peak = false;
  std::string layout = "auto";
  std::string transport = "inproc";
  std::vector<std::size_t> combine_every{1, 16};
  std::string algorithm;  // empty: the decoupled plant; else the coupled one with this controller
};

/// The coupled plant of SPEC §12 on the bench network: s_kk the E3 path,
/// s_lk (l != k) the same path at 0.3 delayed by 1 + (l + k) % 5 samples
/// (within Ls), one shared reference.
void make_coupled(EngineConfig& c, const std::string& algorithm) {
  const std::vector<double> own = c.secondary.at(0);
  const std::size_t n = c.nodes, ls = own.size();
  c.secondary_matrix.clear();
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> row(ls, 0.0);
      const std::size_t shift = l == k ? 0 : std::min(ls - 1, 1 + (l + k) % 5);
      for (std::size_t j = 0; j + shift < ls; ++j) row[j + shift] = (l == k ? 1.0 : 0.3) * own[j];
      c.secondary_matrix.push_back(std::move(row));
    }
  c.secondary.clear();
  c.secondary_model.clear();
  c.algorithm = parse_algorithm(algorithm);
}

/// The analytic flops per node-sample of the coupled plant: with P the
/// filtered pairs the controller reads (fxdmlms, none: N; adfxlms: the
/// combination's non-zeros; multichannel: N²) and m = M1 + M2, per sample
/// the decimator 2·L_d/Δ, the filtering 4·Ls·P, the outputs 2·m·N, the plant
/// 2·Ls·N² + N, the adaptation 2·m·P (+ NLMS 4·m·P) and the combine
/// (fxdmlms, adfxlms) 2·m·(non-zeros).
double coupled_flops_per_node_sample(const EngineConfig& c) {
  const double n = static_cast<double>(c.nodes), m = static_cast<double>(c.fast_taps + c.slow_taps);
  const double ls = static_cast<double>(c.secondary_matrix.at(0).size());
  const double nz = bench::mean_neighbourhood(c) * n;
  double pairs = n, combine = 0.0;
  switch (c.algorithm) {
    case Algorithm::fxdmlms:
      combine = nz;
      break;
    case Algorithm::adfxlms:
      pairs = nz;
      combine = nz;
      break;
    case Algorithm::multichannel:
      pairs = n * n;
      break;
    case Algorithm::none:
      break;
  }
  double f = c.slow_taps > 0
                 ? 2.0 * static_cast<double>(decimator_taps_for(c).size()) / static_cast<double>(c.decimation)
                 : 0.0;
  f += 4.0 * ls * pairs + 2.0 * m * n + 2.0 * ls * n * n + n;
  f += 2.0 * m * pairs * (c.normalized ? 3.0 : 1.0) + 2.0 * m * combine;
  return f / n;
}

template <class Eng, class T>
void run_bench(const BenchOptions& o) {
  // FTZ/DAZ for the whole run, as an audio callback thread has it (platform/
  // sets it before calling the engine), so Engine::process skips the MXCSR write.
  platform::ScopedNoDenormals thread_mode;
  bench::Sizes sz{o.m1, o.m2, o.ls};
  EngineConfig c = bench::bench_config(o.nodes, sz, o.reference);
  c.bit_exact = o.exact;
  c.layout = parse_layout(o.layout);  // validated by CLI11 (IsMember)
  if (!o.algorithm.empty()) make_coupled(c, o.algorithm);
  Eng engine(c);
  // At least two blocks of signal, so that a block never runs past its end.
  bench::Signals<T> sig = bench::make_signals<T>(o.nodes, std::max<std::size_t>(8192, 2 * o.block));
  std::size_t t = 0;
  auto next = [&] {
    if (t + o.block > sig.frames) t = 0;
    const BlockIo<T> io = bench::block_at(sig, t, o.block);
    t += o.block;
    return io;
  };
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  // Throughput: 80 % of the time, in rounds of about 1/20 of it, the best
  // round counts (the machine may be shared); latency: the rest, as many
  // calls as fit (at least 100, at most 1e7). Each part is sized from a
  // timed warm-up so that --seconds holds for any block size.
  const double budget = 0.8 * o.seconds;
  const auto warm0 = Clock::now();
  std::size_t warm_calls = 0;
  for (; warm_calls < 8192 / o.block + 1 && since(warm0) < 0.1 * o.seconds; ++warm_calls) engine.process(next());
  const double warm_call_s = since(warm0) / static_cast<double>(std::max<std::size_t>(1, warm_calls));
  const std::size_t calls =
      std::clamp<std::size_t>(static_cast<std::size_t>(budget / 20.0 / std::max(warm_call_s, 1e-9)), 1, 1024);
  double best_ns = 1e300;
  const auto start = Clock::now();
  do {
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < calls; ++i) engine.process(next());
    const double ns = since(t0) * 1e9 / static_cast<double>(calls * o.block);
    best_ns = std::min(best_ns, ns);
  } while (since(start) < budget);
  const double per_call_s = best_ns * 1e-9 * static_cast<double>(o.block);
  const auto fit = static_cast<std::size_t>(std::min(1e7, 0.2 * o.seconds / std::max(per_call_s, 1e-9)));
  const std::size_t lat_calls = std::max<std::size_t>(100, fit);
  const bench::Latency lat =
      bench::measure_latency(engine, sig, o.block, lat_calls, std::min<std::size_t>(10000, lat_calls / 10));

  const double flops =
      (c.coupled() ? coupled_flops_per_node_sample(c) : bench::flops_per_node_sample(c)) * static_cast<double>(o.nodes);
  const double gflops = flops / best_ns;
  std::printf("ns_per_sample: %.2f\n", best_ns);
  std::printf("ns_per_node_sample: %.2f\n", best_ns / static_cast<double>(o.nodes));
  std::printf("realtime_factor_48k: %.1f\n", 1e9 / 48000.0 / best_ns);
  std::printf("latency_p99_us: %.3f\n", lat.p99_us);
  std::printf("realtime_factor_16k: %.1f\n", 1e9 / 16000.0 / best_ns);
  std::printf("latency_p50_us: %.3f\nlatency_p999_us: %.3f\nlatency_max_us: %.3f\nlatency_calls: %zu\n", lat.p50_us,
              lat.p999_us, lat.max_us, lat.calls);
  constexpr bool q15 = std::is_integral_v<T>;
  std::printf("%s: %.2f (analytic %.0f %s per node-sample)\n", q15 ? "gops" : "gflops", gflops,
              flops / static_cast<double>(o.nodes), q15 ? "integer operations" : "flops");
  if (o.peak && !q15) {
    const bench::Peak p = sizeof(T) == 4 ? bench::peak_fma_f32() : bench::peak_fma_f64();
    std::printf("peak_gflops: %.1f (%s)\nfraction_of_peak: %.3f\n", p.gflops, p.isa, gflops / p.gflops);
  }
  const char* impl = "q15";
  if constexpr (!q15) impl = engine.kernel_name();
  std::printf("kernel: %s %s, nodes %zu, block %zu, M1 %zu, M2 %zu, Ls %zu, delta %zu\n", o.kernel.c_str(), impl,
              o.nodes, o.block, o.m1, o.m2, o.ls, c.decimation);
  if (c.coupled())
    std::printf("plant: coupled (N x N paths, one shared reference), algorithm %s\n", to_string(c.algorithm));
}

}  // namespace

void add_bench(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* sub = app.add_subcommand("bench", "Time the engine: ns per sample, real-time factor, per-call latency");
  sub->add_option("--kernel", o->kernel, "Sample type: f32, f64 or q15 (the fixed-point EngineQ15)")
      ->check(CLI::IsMember({"f32", "f64", "q15"}))
      ->capture_default_str();
  sub->add_option("--nodes", o->nodes, "Number of nodes N")->check(CLI::Range(1, 4096))->capture_default_str();
  sub->add_option("--block", o->block, "Block size B in frames")->check(CLI::Range(1, 65536))->capture_default_str();
  sub->add_option("--fast-taps", o->m1, "M1")->check(CLI::Range(1, 65536))->capture_default_str();
  sub->add_option("--slow-taps", o->m2, "M2")->check(CLI::Range(1, 65536))->capture_default_str();
  sub->add_option("--secondary-taps", o->ls, "Ls (secondary path and its model)")
      ->check(CLI::Range(1, 65536))
      ->capture_default_str();
  sub->add_option("--seconds", o->seconds, "Approximate run time")
      ->check(FiniteRange(0.1, 3600.0))
      ->capture_default_str();
  sub->add_flag("--reference", o->reference, "Time the scalar reference path instead of the optimized one (f32, f64)");
  sub->add_flag("--exact", o->exact,
                "Time the bit-exact SoA variant (reference summation order, no FMA) instead of the fast one");
  sub->add_option(
         "--layout", o->layout,
         "Optimized path layout: auto (taps from an M1 + M2 that grows with the fraction of the "
         "vector lanes the nodes fill; docs/performance.md, \"Layout policy\"), lanes (nodes in vector lanes), "
         "taps (node-major, taps in lanes; diffusion, fast variant)")
      ->check(CLI::IsMember({"auto", "lanes", "taps"}))
      ->capture_default_str();
  sub->add_option("--algorithm", o->algorithm,
                  "Run the coupled plant (N x N secondary paths, one shared reference) with this controller: "
                  "fxdmlms, adfxlms, multichannel or none (f32, f64; the scalar coupled path)")
      ->check(CLI::IsMember({"fxdmlms", "adfxlms", "multichannel", "none"}));
  sub->add_flag("--peak", o->peak, "Also measure the single-core FMA peak and print the fraction of it");
  sub->add_option("--transport", o->transport,
                  "inproc: the engine in this process; zeromq: lockstep nodes as processes over ZeroMQ on "
                  "127.0.0.1 against anc process (docs/networking.md, \"Cost\")")
      ->check(CLI::IsMember({"inproc", "zeromq"}))
      ->capture_default_str();
  sub->add_option("--combine-every", o->combine_every, "zeromq: the combine_every values to run")
      ->check(CLI::Range(1, 65536))
      ->capture_default_str();
  sub->callback([o] {
    if (o->transport == "zeromq") {
      NetBenchOptions n;
      n.nodes = o->nodes;
      n.seconds = o->seconds;
      n.combine_every = o->combine_every;
      if (o->block != 1) n.block = o->block;
      run_bench_zeromq(n);
      return;
    }
    if (o->kernel == "q15") {
      if (o->reference || o->exact || o->layout != "auto" || !o->algorithm.empty())
        throw CLI::ValidationError("--reference/--exact/--layout/--algorithm", "apply to f32 and f64 only");
      run_bench<EngineQ15, std::int16_t>(*o);
    } else if (o->kernel == "f64") {
      run_bench<Engine<double>, double>(*o);
    } else {
      run_bench<Engine<float>, float>(*o);
    }
  });
}

}  // namespace anc::cli
