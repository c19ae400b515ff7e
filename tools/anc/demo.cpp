// SPDX-License-Identifier: Apache-2.0
// `anc demo`: the README's main job on a built-in default, end to end through
// the offline path. Synthesizes the E3 ANC scenario of the paper (10 nodes,
// 16 kHz) as a multichannel recording, writes the matching configuration,
// processes the recording with the same code as `anc process`, and reports
// the per-node attenuation beside the Wiener floor. The recording is
// synthesized and written in blocks, and processed as a stream: memory does
// not grow with --seconds.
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

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"
#include "anc/io/outputs.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/stream_pipeline.hpp"
#include "anc/sim/scenario.hpp"
#include "anc/sim/wiener.hpp"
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
  int post_shift = io::kDefaultPostShift;
};

constexpr double kQ15Gain = 0.1;  // −20 dBFS for q15 (see the file comment)
// filter.output_limit of the float kernels: E3's d peaks near ±6 (σ² up to
// 1.5, unit-energy P), the anti-noise a few times that while converging.
constexpr double kFloatOutputLimit = 100.0;
// --seconds at most: memory is flat in the length (the recording is
// streamed), but the files grow by 2.6 MB per second (recording, residual,
// anti-noise), 9 GB for an hour.
constexpr double kMaxSeconds = 3600.0;
// The Wiener floor is estimated over at most this much of the recording.
constexpr double kFloorSeconds = 10.0;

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
  if (!q15)
    t << "# E3's unit-variance noise is not scaled to full scale: a safe output limit above it\n"
      << "output_limit = " << kFloatOutputLimit << "\n";
  if (q15)
    t << "# recording at -20 dBFS (x, d scaled by " << kQ15Gain << "): mu = " << so.mu << " / " << kQ15Gain
      << "^2 keeps E3's mu*sigma^2\npost_shift = " << o.post_shift << "\n";
  t << "\n"
    << "[paths]\n# S, common to all nodes; the model is S itself\nsecondary = " << taps_text(sc.secondary) << "\n";
  return t.str();
}

void write_text(const std::filesystem::path& p, const std::string& text) { io::write_text_file(p.string(), text); }

/// The E3 recording generated in chunks, sample for sample what
/// make_anc_signals(sc, frames, seed, 0) gives: one generator draws node 0's
/// whole x, then node 1's, ...; each node's stream starts from a copy of the
/// generator taken where the previous node's ends (one pass of draws, no
/// samples kept), and d_k = P ∗ x_k keeps the last taps − 1 samples of x_k.
class RecordingSource {
 public:
  RecordingSource(const AncScenario& sc, std::size_t frames, std::uint64_t seed) : primary_(sc.primary) {
    Rng rng(seed, 0);
    const std::size_t n = sc.config.nodes;
    for (std::size_t k = 0; k < n; ++k) {
      node_.push_back({rng, std::sqrt(sc.variance[k]), std::vector<double>(primary_.size(), 0.0)});
      for (std::size_t t = 0; t < frames; ++t) (void)rng.gaussian();
    }
  }
  std::size_t nodes() const { return node_.size(); }

  /// The next `count` frames: x_k into x + k·stride, d_k into d + k·stride.
  void next(std::size_t count, double* x, double* d, std::size_t stride) {
    const std::size_t taps = primary_.size();
    for (std::size_t k = 0; k < node_.size(); ++k) {
      Node& nd = node_[k];
      for (std::size_t i = 0; i < count; ++i) {
        const double v = nd.sd * nd.rng.gaussian();
        // hist holds x[t], x[t-1], ..., x[t-taps+1] after the shift.
        std::copy_backward(nd.hist.begin(), nd.hist.end() - 1, nd.hist.end());
        nd.hist[0] = v;
        double acc = 0.0;
        for (std::size_t j = 0; j < taps; ++j) acc += primary_[j] * nd.hist[j];
        x[k * stride + i] = v;
        d[k * stride + i] = acc;
      }
    }
  }

 private:
  struct Node {
    Rng rng;
    double sd;
    std::vector<double> hist;
  };
  std::vector<double> primary_;
  std::vector<Node> node_;
};

/// The recording, streamed in blocks: x_1..x_N then d_1..d_N, float WAV
/// (|x| may exceed 1), or for q15 a PCM16 WAV at −20 dBFS.
void write_recording(const std::string& rec_path, RecordingSource src, std::size_t frames, const DemoOptions& o) {
  const std::size_t n = src.nodes(), block = 4096;
  const bool q15 = o.kernel == "q15";
  const int rate = static_cast<int>(o.rate);
  io::SoundWriter w(rec_path, 2 * n, rate,
                    io::output_format(0, q15 ? io::SampleFormat::pcm16 : io::SampleFormat::float32, rec_path, 2 * n,
                                      rate, static_cast<std::int64_t>(frames)));
  std::vector<double> planar(2 * n * block);
  std::vector<std::int16_t> pcm(q15 ? planar.size() : 0);
  std::size_t saturated = 0;
  for (std::size_t t = 0; t < frames; t += block) {
    if (g_cancel.load()) throw PipelineCancelled();
    const std::size_t count = std::min(block, frames - t);
    src.next(count, planar.data(), planar.data() + n * block, block);
    if (q15) {
      for (std::size_t i = 0; i < planar.size(); ++i) {
        const double v = std::round(planar[i] * kQ15Gain * 32768.0);
        saturated += v > 32767.0 || v < -32768.0;
        pcm[i] = static_cast<std::int16_t>(std::clamp(v, -32768.0, 32767.0));
      }
      w.write(pcm.data(), block, count);
    } else {
      w.write(planar.data(), block, count);
    }
  }
  if (saturated) std::fprintf(stderr, "anc demo: warning: %zu sample(s) saturated in the PCM16 recording\n", saturated);
  w.commit();
}

void run_demo(const DemoOptions& o) {
  install_cancel_signals();  // Ctrl-C, SIGTERM, SIGHUP, SIGPIPE: no temporary file left
  AncScenarioOptions so;
  so.seed = o.seed;
  const AncScenario sc = make_anc_scenario(so);
  const auto frames = static_cast<std::size_t>(o.seconds * o.rate);
  if (frames == 0) throw std::runtime_error("--seconds: too short for one frame");
  const RecordingSource source(sc, frames, o.seed);
  const std::size_t n = sc.config.nodes;

  const std::filesystem::path dir(o.out);
  std::filesystem::create_directories(dir);
  const std::string cfg_path = (dir / "config.toml").string();
  const std::string rec_path = (dir / "recording.wav").string();
  const std::string text = default_config(sc, so, o);
  write_text(cfg_path, text);

  try {
    write_recording(rec_path, source, frames, o);
  } catch (const PipelineCancelled&) {
    std::fprintf(stderr, "anc demo: interrupted; no recording written\n");
    throw CLI::RuntimeError(130);
  }

  std::printf(
      "anc demo: E3 FxDMLMS, %zu nodes (geometric r = %.2f, seed %llu), M1 = %zu, M2 = %zu, "
      "delta = %zu, mu = %g, %.1f s at %.0f Hz, kernel %s%s\n",
      n, so.radius, static_cast<unsigned long long>(sc.graph.seed_used), sc.config.fast_taps, sc.config.slow_taps,
      sc.config.decimation, sc.config.mu_fast, o.seconds, o.rate, o.kernel.c_str(),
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

  // Steady state (last 10 %) against the Wiener floor of the same lengths,
  // estimated over the first kFloorSeconds at most (memory stays flat; the
  // default 10 s demo uses all of it).
  const std::size_t floor_frames = std::min(frames, static_cast<std::size_t>(kFloorSeconds * o.rate));
  RecordingSource prefix = source;
  std::vector<double> fx(n * floor_frames), fd(n * floor_frames);
  prefix.next(floor_frames, fx.data(), fd.data(), floor_frames);
  std::printf("\n%7s %16s %12s\n", "node", "last 10% [dB]", "floor [dB]");
  double sum_floor = 0.0, sum_d = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const WienerResult w = anc_wiener_floor({fx.data() + k * floor_frames, floor_frames},
                                            {fd.data() + k * floor_frames, floor_frames}, sc.secondary, rc.engine, 64);
    sum_floor += w.floor_power;
    sum_d += w.d_power;
    std::printf("%7zu %16.2f %12.2f\n", k + 1, s.node[k].attenuation_tail_db(), w.attenuation_db());
  }
  std::printf("%7s %16.2f %12.2f\n", "network", s.attenuation_tail_db(), db(sum_floor / sum_d));
  std::printf(
      "\nnetwork attenuation: %.2f dB over the last 10 %% (%.2f dB over the whole file); Wiener floor %.2f dB\n",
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
