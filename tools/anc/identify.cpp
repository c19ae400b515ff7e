// `anc identify`: measures each secondary path ŝ_k through the audio system.
//
// Plays independent low-level white noise u_k on every output y_k, records
// the error microphones e_k and runs NLMS per node in the audio callback on
// t_k = −e_k (the plant is e = d − s ∗ y, so t = s ∗ u − d and the optimum is
// ŝ = s). The model therefore includes the audio path's bulk delay. The
// clock starts when the error microphones first carry signal (the plant may
// connect after the stream starts); the first half runs with [identify] mu,
// the second with mu_final for low misadjustment. Writes a taps file (one
// row per node) that `anc live --secondary-model` reads.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/engine/random.hpp"
#include "anc/io/taps_file.hpp"
#include "anc/platform/audio_stream.hpp"
#include "commands.hpp"
#include "live_common.hpp"
#include "live_config.hpp"

namespace anc::cli {
namespace {

struct IdentifyOptions {
  std::string config, out, device;
  double seconds = 0.0;  // 0 = [identify] seconds
};

class IdentifyProcessor final : public platform::BlockProcessor {
 public:
  IdentifyProcessor(std::size_t nodes, const IdentifySettings& s, std::uint64_t samples)
      : n_(nodes), taps_(s.taps), level_(s.level), mu_(s.mu), mu_final_(s.mu_final), total_(samples),
        w_(nodes * s.taps, 0.0), hist_(nodes * 2 * s.taps, 0.0), energy_(nodes, 0.0), pos_(nodes, 0),
        err2_(nodes, 0.0), tgt2_(nodes, 0.0) {
    for (std::size_t k = 0; k < nodes; ++k) rng_.emplace_back(s.seed, 7000 + k);
  }

  ANC_REALTIME void process(platform::PlanarIn in, platform::PlanarOut out, std::size_t frames) noexcept override {
    const std::uint64_t done = active_.load(std::memory_order_relaxed);
    if (done >= total_) {  // finished: silence, the model stays as it is
      for (std::size_t k = 0; k < n_; ++k)
        for (std::size_t i = 0; i < frames; ++i) out.data[k * out.stride + i] = 0.f;
      return;
    }
    bool signal = started_;
    for (std::size_t k = 0; k < n_ && !signal; ++k)
      for (std::size_t i = 0; i < frames; ++i)
        if (in.data[(n_ + k) * in.stride + i] != 0.f) signal = true;
    started_ = signal;
    const double mu = done < total_ / 2 ? mu_ : mu_final_;
    const std::size_t L = taps_;
    for (std::size_t k = 0; k < n_; ++k) {
      double* w = w_.data() + k * L;
      double* h = hist_.data() + k * 2 * L;
      const float* e = in.data + (n_ + k) * in.stride;
      float* y = out.data + k * out.stride;
      for (std::size_t i = 0; i < frames; ++i) {
        // The sample u(n) is output now; the plant answers with s ∗ u in e.
        const double u = level_ * rng_[k].gaussian();
        const std::size_t p = pos_[k] == 0 ? L - 1 : pos_[k] - 1;
        energy_[k] += u * u - h[p + L] * h[p + L];  // h[p + L] is the sample leaving the window
        h[p] = u;
        h[p + L] = u;
        pos_[k] = p;
        y[i] = static_cast<float>(u);
        const double target = std::isfinite(e[i]) ? -static_cast<double>(e[i]) : 0.0;
        if (!started_) continue;
        const double* win = h + p;
        double yh = 0.0;
        for (std::size_t j = 0; j < L; ++j) yh += w[j] * win[j];
        const double err = target - yh;
        const double g = mu * err / (1e-9 + std::max(energy_[k], 0.0));
        for (std::size_t j = 0; j < L; ++j) w[j] += g * win[j];
        err2_[k] += err * err;
        tgt2_[k] += target * target;
      }
    }
    if (started_) active_.store(done + frames, std::memory_order_relaxed);
  }

  std::uint64_t active_samples() const noexcept { return active_.load(std::memory_order_relaxed); }
  bool finished() const noexcept { return active_samples() >= total_; }
  std::vector<double> model(std::size_t k) const {
    return {w_.begin() + static_cast<std::ptrdiff_t>(k * taps_), w_.begin() + static_cast<std::ptrdiff_t>((k + 1) * taps_)};
  }
  double explained_db(std::size_t k) const { return power_db(err2_[k]) - power_db(tgt2_[k]); }

 private:
  std::size_t n_, taps_;
  double level_, mu_, mu_final_;
  std::uint64_t total_;
  std::vector<double> w_, hist_, energy_;
  std::vector<std::size_t> pos_;
  std::vector<double> err2_, tgt2_;
  std::vector<Rng> rng_;
  bool started_ = false;
  std::atomic<std::uint64_t> active_{0};
};

void run_identify(const IdentifyOptions& o) {
  LiveConfig lc = load_live_config(o.config);
  const IdentifySettings& s = lc.identify;
  const std::size_t n = lc.run.engine.nodes;
  const double seconds = o.seconds > 0 ? o.seconds : s.seconds;
  platform::AudioSystem audio(s.client_name);
  const std::string dev_spec = o.device.empty() ? lc.live.device : o.device;
  const int device = audio.find_device(dev_spec, static_cast<int>(2 * n), static_cast<int>(n));
  double rate = lc.sample_rate;
  for (const auto& d : audio.devices())
    if (d.index == device && rate <= 0.0) rate = d.default_rate;
  const auto total = static_cast<std::uint64_t>(seconds * rate);
  IdentifyProcessor proc(n, s, total);
  platform::StreamOptions so;
  so.device = device;
  so.sample_rate = rate;
  so.inputs = static_cast<int>(2 * n);
  so.outputs = static_cast<int>(n);
  so.frames_per_block = lc.live.frames_per_block;
  platform::DuplexStream stream(audio, so, proc);
  install_stop_signals();
  std::fprintf(stderr, "anc identify: %zu outputs, probe %.3g RMS, %zu taps, %.1f s at %.0f Hz; waiting for signal on the error inputs\n",
               n, s.level, s.taps, seconds, rate);
  stream.start();
  const auto t0 = std::chrono::steady_clock::now();
  bool announced = false;
  while (!proc.finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    platform::CallbackRecord r;
    while (stream.records().try_pop(r)) {
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!announced && proc.active_samples() > 0) {
      std::fprintf(stderr, "anc identify: error inputs live after %.2f s, measuring\n", wall);
      announced = true;
    }
    if (g_stop_requested.load()) throw std::runtime_error("anc identify: interrupted; no model written");
    if (!stream.active()) throw std::runtime_error("anc identify: the audio stream stopped (server gone?); no model written");
    if (wall > seconds + 30.0)
      throw std::runtime_error(proc.active_samples() == 0
                                   ? "anc identify: the error inputs stayed silent for 30 s (is the plant running and connected?)"
                                   : "anc identify: the audio stream stalled");
  }
  stream.stop();
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 0; k < n; ++k) {
    rows.push_back(proc.model(k));
    const std::size_t dly = bulk_delay(rows.back());
    double energy = 0.0;
    for (double v : rows.back()) energy += v * v;
    std::printf("anc identify: node %zu: bulk delay %zu samples (%.2f ms), energy %.3f, residual %.1f dB of e\n", k + 1,
                dly, 1e3 * static_cast<double>(dly) / rate, energy, proc.explained_db(k));
  }
  const std::string tmp = o.out + ".tmp";
  io::write_taps_file(tmp, rows);
  std::error_code ec;
  std::filesystem::rename(tmp, o.out, ec);
  if (ec) throw std::runtime_error(o.out + ": cannot rename the temporary file into place");
  std::printf("anc identify: wrote %s (%zu rows of %zu taps)\n", o.out.c_str(), n, s.taps);
}

}  // namespace

void add_identify(CLI::App& app) {
  auto o = std::make_shared<IdentifyOptions>();
  CLI::App* cmd = app.add_subcommand("identify", "Measure the secondary paths (incl. audio I/O delay) with white noise");
  cmd->add_option("--config", o->config, "TOML configuration (see README.live.md)")->required();
  cmd->add_option("--out", o->out, "taps file to write (one row per node)")->required();
  cmd->add_option("--seconds", o->seconds, "length of the measurement (default [identify] seconds)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--device", o->device, "device name, name substring or index (see `anc devices`)");
  cmd->callback([o] { run_identify(*o); });
}

}  // namespace anc::cli
