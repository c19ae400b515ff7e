// `anc demo`: the E3 ANC scenario of the paper (10 nodes, FxDMLMS) on
// simulated audio, with per-node attenuation and the Wiener floor.
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/scenario.hpp"
#include "anc/engine/wiener.hpp"
#include "commands.hpp"

namespace anc::cli {
namespace {

struct DemoOptions {
  double seconds = 5.0;
  double rate = 16000.0;
  std::uint64_t seed = 1;
  std::size_t block = 64;
};

double db(double ratio) { return 10.0 * std::log10(ratio); }

void run_demo(const DemoOptions& o) {
  AncScenarioOptions so;
  so.seed = o.seed;
  const AncScenario sc = make_anc_scenario(so);
  const auto frames = static_cast<std::size_t>(o.seconds * o.rate);
  const AncSignals sig = make_anc_signals(sc, frames, o.seed, 0);
  const std::size_t n = sc.config.nodes;

  std::printf("anc demo: E3 FxDMLMS, %zu nodes (geometric r = 0.45, seed %llu), M1 = %zu, M2 = %zu, "
              "delta = %zu, mu = %g, %.1f s at %.0f Hz\n",
              n, static_cast<unsigned long long>(sc.graph.seed_used), sc.config.fast_taps, sc.config.slow_taps,
              sc.config.decimation, sc.config.mu_fast, o.seconds, o.rate);

  Engine<double> engine(sc.config);
  std::vector<double> e(n * frames);
  for (std::size_t t = 0; t < frames; t += o.block) {
    BlockIo<double> io;
    io.frames = std::min(o.block, frames - t);
    io.x = {sig.x.data() + t, frames};
    io.d = {sig.d.data() + t, frames};
    io.e = {e.data() + t, frames};
    engine.process(io);
  }

  // Attenuation over the last second (steady state) and the Wiener floor.
  const std::size_t tail = std::min(frames, static_cast<std::size_t>(o.rate));
  const auto tail_len = static_cast<double>(tail);
  double sum_e = 0.0, sum_d = 0.0, sum_floor = 0.0;
  std::printf("%5s %12s %12s %12s %12s\n", "node", "d [dB]", "e [dB]", "atten [dB]", "floor [dB]");
  for (std::size_t k = 0; k < n; ++k) {
    double pe = 0.0, pd = 0.0;
    for (std::size_t t = frames - tail; t < frames; ++t) {
      pe += e[k * frames + t] * e[k * frames + t];
      pd += sig.d[k * frames + t] * sig.d[k * frames + t];
    }
    const WienerResult w = anc_wiener_floor({sig.x.data() + k * frames, frames}, {sig.d.data() + k * frames, frames},
                                            sc.secondary, sc.config, 64);
    sum_e += pe / tail_len;
    sum_d += pd / tail_len;
    sum_floor += w.floor_power;
    std::printf("%5zu %12.2f %12.2f %12.2f %12.2f\n", k, db(pd / tail_len), db(pe / tail_len), db(pe / pd),
                w.attenuation_db());
  }
  std::printf("network attenuation: %.2f dB (Wiener floor %.2f dB)\n", db(sum_e / sum_d), db(sum_floor / sum_d));
}

}  // namespace

void add_demo(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo", "Run the E3 ANC scenario (10 nodes) and print the attenuation");
  sub->add_option("--seconds", opt->seconds, "Simulated audio length")->check(CLI::PositiveNumber)->capture_default_str();
  sub->add_option("--seed", opt->seed, "Scenario seed")->capture_default_str();
  sub->add_option("--block", opt->block, "Block size in frames")->check(CLI::PositiveNumber)->capture_default_str();
  sub->callback([opt] { run_demo(*opt); });
}

}  // namespace anc::cli
