// SPDX-License-Identifier: Apache-2.0
// `anc demo`: the README's main job on a built-in default, end to end through
// the offline path. Synthesizes the E3 ANC scenario of the paper (10 nodes,
// 16 kHz) as a multichannel recording, writes the matching configuration,
// processes the recording with the same code as `anc process`, and reports
// the per-node attenuation beside the Wiener floor.
//
// --kernel f32|f64|q15 picks the arithmetic. For q15 the recording is PCM16
// at −20 dBFS (x and d scaled by kQ15Gain = 0.1: Q15 signals must lie in
// [−1, 1) and E3's unit-variance noise would clip) and μ is scaled by
// 1/kQ15Gain² so that μσ², hence convergence speed and misadjustment, is E3's;
// ANC is linear, so the attenuation is directly comparable with f32/f64.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/sim/scenario.hpp"
#include "anc/sim/wiener.hpp"
#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/outputs.hpp"
#include "anc/io/stream_pipeline.hpp"
#include "cancel_signals.hpp"
#include "cli_checks.hpp"
#include "commands.hpp"

namespace anc::cli {
namespace {

struct DemoOptions {
  double seconds = 10.0;
  double rate = 16000.0;
  std::uint64_t seed = 7;
  std::size_t block = 64;
  std::string out = "anc-demo";
  std::string kernel = "f32";
  int post_shift = 0;
};

constexpr double kQ15Gain = 0.1;  // −20 dBFS for q15 (see the file comment)
// --seconds at most: the recording and the Wiener floor are computed in
// memory (about 6 MB per second of the 10-node scenario).
constexpr double kMaxSeconds = 600.0;

double db(double ratio) { return 10.0 * std::log10(ratio); }

std::string taps_text(const std::vector<double>& taps) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (std::size_t i = 0; i < taps.size(); ++i) o << (i ? ", " : "") << taps[i];
  o << "]";
  return o.str();
}

/// The built-in default: the E3 set-up as a configuration file.
std::string default_config(const AncScenario& sc, const AncScenarioOptions& so, const DemoOptions& o) {
  const bool q15 = o.kernel == "q15";
  const double mu = q15 ? so.mu / (kQ15Gain * kQ15Gain) : so.mu;
  std::ostringstream t;
  t << "# anc demo: the E3 ANC scenario (Lu, Yang, Zhang 2020), seed " << so.seed << "\n"
    << "[audio]\nsample_rate = " << static_cast<long>(o.rate) << "\nblock_size = " << o.block << "\n\n"
    << "[rates]\ndecimation = " << so.decimation << "\nphase = " << so.phase << "\n\n"
    << "[network]\nnodes = " << so.nodes << "\ntopology = \"geometric\"\nradius = " << so.radius
    << "\nseed = " << so.seed << "\ncombination = \"metropolis\"\n\n"
    << "[filter]\nkernel = \"" << o.kernel << "\"\nfast_taps = " << so.fast_taps << "\nslow_taps = " << so.slow_taps
    << "\nmu_fast = " << mu << "\nmu_slow = " << mu << "\n";
  if (q15)
    t << "# recording at -20 dBFS (x, d scaled by " << kQ15Gain << "): mu = " << so.mu << " / " << kQ15Gain
      << "^2 keeps E3's mu*sigma^2\npost_shift = " << o.post_shift << "\n";
  t << "\n"
    << "[paths]\n# S, common to all nodes; the model is S itself\nsecondary = " << taps_text(sc.secondary) << "\n";
  return t.str();
}

void write_text(const std::filesystem::path& p, const std::string& text) { io::write_text_file(p.string(), text); }

/// The recording: x_1..x_N then d_1..d_N, float WAV (|x| may exceed 1), or
/// for q15 a PCM16 WAV at −20 dBFS.
void write_recording(const std::string& rec_path, const AncSignals& sig, std::size_t n, std::size_t frames,
                     const DemoOptions& o) {
  if (o.kernel == "q15") {
    std::vector<std::int16_t> planar(2 * n * frames);
    std::size_t saturated = 0;
    const auto quantize = [&](double v) {
      const double s = std::round(v * kQ15Gain * 32768.0);
      saturated += s > 32767.0 || s < -32768.0;
      return static_cast<std::int16_t>(std::clamp(s, -32768.0, 32767.0));
    };
    for (std::size_t i = 0; i < n * frames; ++i) {
      planar[i] = quantize(sig.x[i]);
      planar[n * frames + i] = quantize(sig.d[i]);
    }
    if (saturated) std::fprintf(stderr, "anc demo: warning: %zu sample(s) saturated in the PCM16 recording\n", saturated);
    io::SoundWriter w(rec_path, 2 * n, static_cast<int>(o.rate),
                      io::output_format(0, io::SampleFormat::pcm16, rec_path, 2 * n, static_cast<int>(o.rate)));
    for (std::size_t t = 0; t < frames; t += 4096) w.write(planar.data() + t, frames, std::min<std::size_t>(4096, frames - t));
    w.commit();
  } else {
    std::vector<double> planar(sig.x);
    planar.insert(planar.end(), sig.d.begin(), sig.d.end());
    io::SoundWriter w(rec_path, 2 * n, static_cast<int>(o.rate),
                      io::output_format(0, io::SampleFormat::float32, rec_path, 2 * n, static_cast<int>(o.rate)));
    for (std::size_t t = 0; t < frames; t += 4096) w.write(planar.data() + t, frames, std::min<std::size_t>(4096, frames - t));
    w.commit();
  }
}

void run_demo(const DemoOptions& o) {
  install_cancel_signals();  // Ctrl-C, SIGTERM, SIGHUP, SIGPIPE: no temporary file left
  AncScenarioOptions so;
  so.seed = o.seed;
  const AncScenario sc = make_anc_scenario(so);
  const auto frames = static_cast<std::size_t>(o.seconds * o.rate);
  if (frames == 0) throw std::runtime_error("--seconds: too short for one frame");
  const AncSignals sig = make_anc_signals(sc, frames, o.seed, 0);
  const std::size_t n = sc.config.nodes;

  const std::filesystem::path dir(o.out);
  std::filesystem::create_directories(dir);
  const std::string cfg_path = (dir / "config.toml").string();
  const std::string rec_path = (dir / "recording.wav").string();
  const std::string text = default_config(sc, so, o);
  write_text(cfg_path, text);

  write_recording(rec_path, sig, n, frames, o);

  std::printf("anc demo: E3 FxDMLMS, %zu nodes (geometric r = %.2f, seed %llu), M1 = %zu, M2 = %zu, "
              "delta = %zu, mu = %g, %.1f s at %.0f Hz, kernel %s%s\n",
              n, so.radius, static_cast<unsigned long long>(sc.graph.seed_used), sc.config.fast_taps,
              sc.config.slow_taps, sc.config.decimation, sc.config.mu_fast, o.seconds, o.rate, o.kernel.c_str(),
              o.kernel == "q15" ? " (PCM16 recording at -20 dBFS, mu scaled by 100)" : "");
  std::printf("wrote %s and %s; processing as: anc process --config %s %s %s --anti-noise %s\n\n", cfg_path.c_str(),
              rec_path.c_str(), cfg_path.c_str(), rec_path.c_str(), (dir / "residual.wav").string().c_str(),
              (dir / "anti_noise.wav").string().c_str());

  const io::RunConfig rc = io::parse_config(text, cfg_path);
  io::OfflineJob job;
  job.input = rec_path;
  job.output = (dir / "residual.wav").string();
  job.anti_noise = (dir / "anti_noise.wav").string();
  job.json = (dir / "summary.json").string();
  job.cancel = &g_cancel;
  io::OfflineSummary s;
  try {
    s = io::process_offline(rc, job);
  } catch (const PipelineCancelled&) {
    std::fprintf(stderr, "anc demo: interrupted; no output written\n");
    throw CLI::RuntimeError(130);
  }
  const std::string table = io::summary_table(s);
  std::fputs(table.c_str(), stdout);
  write_text(dir / "summary.txt", table);

  // Steady state (last 10 %) against the Wiener floor of the same lengths.
  std::printf("\n%7s %16s %12s\n", "node", "last 10% [dB]", "floor [dB]");
  double sum_floor = 0.0, sum_d = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const WienerResult w = anc_wiener_floor({sig.x.data() + k * frames, frames}, {sig.d.data() + k * frames, frames},
                                            sc.secondary, rc.engine, 64);
    sum_floor += w.floor_power;
    sum_d += w.d_power;
    std::printf("%7zu %16.2f %12.2f\n", k + 1, s.node[k].attenuation_tail_db(), w.attenuation_db());
  }
  std::printf("%7s %16.2f %12.2f\n", "network", s.attenuation_tail_db(), db(sum_floor / sum_d));
  std::printf("\nnetwork attenuation: %.2f dB over the last 10 %% (%.2f dB over the whole file); Wiener floor %.2f dB\n",
              s.attenuation_tail_db(), s.attenuation_db(), db(sum_floor / sum_d));
  std::printf("outputs in %s: recording.wav, config.toml, residual.wav, anti_noise.wav, summary.txt, summary.json\n",
              dir.string().c_str());
}

}  // namespace

void add_demo(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand(
      "demo", "Synthesize the E3 ANC scenario (10 nodes, 16 kHz), process it offline, report the attenuation");
  sub->add_option("--out", opt->out, "Output folder")->capture_default_str();
  sub->add_option("--seconds", opt->seconds, "Length of the synthesized recording")
      ->check(FiniteRange(0.01, kMaxSeconds))
      ->capture_default_str();
  sub->add_option("--seed", opt->seed, "Scenario seed")->capture_default_str();
  sub->add_option("--block", opt->block, "Block size in frames")->check(CLI::Range(1, 65536))->capture_default_str();
  sub->add_option("--kernel", opt->kernel, "Arithmetic of the controller (filter.kernel)")
      ->check(CLI::IsMember({"f32", "f64", "q15"}))
      ->capture_default_str();
  sub->add_option("--post-shift", opt->post_shift, "Q15 weight headroom (filter.post_shift), with --kernel q15")
      ->check(CLI::Range(0, 7))
      ->capture_default_str();
  sub->callback([opt] { run_demo(*opt); });
}

}  // namespace anc::cli
