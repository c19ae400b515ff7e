// SPDX-License-Identifier: Apache-2.0
// `anc identify`: measures each secondary path ŝ_k through the audio system.
//
// Runs anc::PathIdentifier (engine/path_identifier.hpp: white-noise probe on
// every output y_k, NLMS per node on −e_k) in the PortAudio callback, so the
// model includes the audio path's bulk delay, then writes a taps file (one
// row per node) that `anc live --secondary-model` reads.
//
// identify.matrix (the coupled plant, SPEC §12): every speaker's probe is
// independent white noise, all at once, and each mic's multichannel NLMS
// identifies every ŝ_lk; the file then has N² rows, row l·N + k = ŝ_lk
// (paths.secondary_model_matrix_file's format).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/audio/audio_stream.hpp"
#include "anc/io/outputs.hpp"
#include "anc/sim/path_identifier.hpp"
#include "commands.hpp"
#include "live_common.hpp"
#include "live_config.hpp"
#include "stream_watch.hpp"

namespace anc::cli {
namespace {

struct IdentifyOptions {
  std::string config, out, device;
  double seconds = 0.0;  // 0 = [identify] seconds
};

/// Runs the identifier in the PortAudio callback: inputs x_1…x_N (unused)
/// then e_1…e_N, outputs y_1…y_N.
class IdentifyProcessor final : public audio::BlockProcessor {
 public:
  IdentifyProcessor(std::size_t nodes, const IdentifySettings& s, std::uint64_t samples)
      : id_({nodes, s.taps, s.level, s.mu, s.mu_final, s.seed, samples, s.matrix}), n_(nodes), e_(nodes), y_(nodes) {}

  ANC_REALTIME void process(audio::PlanarIn in, audio::PlanarOut out, std::size_t frames) noexcept override {
    for (std::size_t k = 0; k < n_; ++k) {
      e_[k] = in.data + (n_ + k) * in.stride;
      y_[k] = out.data + k * out.stride;
    }
    id_.process(e_, y_, frames);
  }
  const PathIdentifier& identifier() const noexcept { return id_; }

 private:
  PathIdentifier id_;
  std::size_t n_;
  std::vector<const float*> e_;  // channel pointers, sized once
  std::vector<float*> y_;
};

void run_identify(const IdentifyOptions& o) {
  LiveConfig lc = load_live_config(o.config);
  {  // --out is never the configuration or a taps file it reads (by identity), checked before measuring
    std::vector<io::NamedPath> inputs = {{o.config, "--config"}};
    for (const auto& [path, key] : lc.run.taps_files) inputs.push_back({path, key + " (taps file)"});
    if (!lc.model_file.empty()) inputs.push_back({lc.model_file, "live.secondary_model_file (taps file)"});
    const io::NamedPath outputs[] = {{o.out, "--out"}};
    io::check_outputs(inputs, outputs);
  }
  const IdentifySettings& s = lc.identify;
  const std::size_t n = lc.run.engine.nodes;
  const double seconds = o.seconds > 0 ? o.seconds : s.seconds;
  audio::AudioSystem audio(s.client_name);
  const std::string dev_spec = o.device.empty() ? lc.live.device : o.device;
  const int device = audio.find_device(dev_spec, static_cast<int>(2 * n), static_cast<int>(n));
  double rate = lc.sample_rate;
  for (const auto& d : audio.devices())
    if (d.index == device && rate <= 0.0) rate = d.default_rate;
  const auto total = static_cast<std::uint64_t>(seconds * rate);
  IdentifyProcessor proc(n, s, total);
  audio::StreamOptions so;
  so.device = device;
  so.sample_rate = rate;
  so.inputs = static_cast<int>(2 * n);
  so.outputs = static_cast<int>(n);
  so.frames_per_block = lc.live.frames_per_block;
  audio::DuplexStream stream(audio, so, proc);
  install_stop_signals();
  std::fprintf(stderr,
               "anc identify: %zu outputs, probe %.3g RMS, %zu taps, %.1f s at %.0f Hz%s; waiting for signal on the "
               "error inputs\n",
               n, s.level, s.taps, seconds, rate,
               s.matrix ? ", every speaker into every mic (N x N, multichannel NLMS)" : "");
  stream.start();
  const auto t0 = std::chrono::steady_clock::now();
  StreamWatch watch(stream);
  bool announced = false;
  std::uint32_t frames = 0;  // per callback
  while (!proc.identifier().finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    audio::CallbackRecord r;
    while (stream.records().try_pop(r)) frames = r.frames;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!announced && proc.identifier().active_samples() > 0) {
      std::fprintf(stderr, "anc identify: error inputs live after %.2f s, measuring\n", wall);
      announced = true;
    }
    if (g_stop_requested.load()) throw std::runtime_error("anc identify: interrupted; no model written");
    if (const std::string lost = watch.lost(); !lost.empty()) {
      stream.abandon();  // PortAudio's stop would wait on the lost server for good
      throw std::runtime_error("anc identify: " + lost + "; no model written");
    }
    if (wall > seconds + 30.0)
      throw std::runtime_error(
          proc.identifier().active_samples() == 0
              ? "anc identify: the error inputs stayed silent for 30 s (is the plant running and connected?)"
              : "anc identify: the audio stream stalled");
  }
  if (!stream.stop())
    throw std::runtime_error(
        "anc identify: the audio stream did not stop within 2 s (JACK server gone?); no model "
        "written");
  std::vector<std::vector<double>> rows;
  const auto energy_of = [](const std::vector<double>& r) {
    double e = 0.0;
    for (double v : r) e += v * v;
    return e;
  };
  for (std::size_t k = 0; k < n; ++k) {
    const std::vector<double> own = proc.identifier().model(k);
    const std::size_t dly = bulk_delay(own);
    std::printf("anc identify: node %zu: bulk delay %zu samples (%.2f ms), energy %.3f, residual %.1f dB of e\n", k + 1,
                dly, 1e3 * static_cast<double>(dly) / rate, energy_of(own), proc.identifier().residual_db(k));
    if (!s.matrix) rows.push_back(own);
  }
  if (s.matrix) {
    for (std::size_t l = 0; l < n; ++l) {
      double cross = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        rows.push_back(proc.identifier().model(l, k));
        if (k != l) cross += energy_of(rows.back());
      }
      std::printf("anc identify: mic %zu: cross paths (every other speaker) energy %.4g, %.1f dB of its own path\n",
                  l + 1, cross, power_db(cross) - power_db(energy_of(rows[l * n + l])));
    }
  }
  // The loop the model was measured in, for anc live's loop-delay check
  // (a comment: the taps reader skips it).
  const LoopFigures loop{rate, frames, stream_latency_frames(stream)};
  std::string text = model_header(loop) + "\n";
  for (const auto& row : rows) {
    char buf[32];
    for (std::size_t i = 0; i < row.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.17g", i ? " " : "", row[i]);
      text += buf;
    }
    text += "\n";
  }
  write_file_atomically(o.out, text);
  std::printf("anc identify: wrote %s (%zu rows of %zu taps%s)\n", o.out.c_str(), rows.size(), s.taps,
              s.matrix ? "; row l*N + k: speaker k -> mic l" : "");
}

}  // namespace

void add_identify(CLI::App& app) {
  auto o = std::make_shared<IdentifyOptions>();
  CLI::App* cmd =
      app.add_subcommand("identify", "Measure the secondary paths (incl. audio I/O delay) with white noise");
  cmd->add_option("--config", o->config, "TOML configuration (see docs/live.md)")->required();
  cmd->add_option("--out", o->out, "taps file to write (one row per node; identify.matrix: N² rows, l·N + k)")
      ->required();
  cmd->add_option("--seconds", o->seconds, "length of the measurement (default [identify] seconds)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--device", o->device, "device name, name substring or index (see `anc devices`)");
  cmd->callback([o] { run_identify(*o); });
}

}  // namespace anc::cli
