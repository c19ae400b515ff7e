// `anc plant`: a virtual acoustic room as a JACK client.
//
// Per node k: a noise source s_k (white, pink, tonal hum with harmonics, or a
// looped sound file), a reference microphone x_k = s_k + sensor noise, the
// primary noise d_k = P_k ∗ s_k (P_k preceded by a bulk delay, which keeps
// broadband control causal despite the audio loop's latency), and an error
// microphone e_k = d_k − S_k ∗ y_k, where y_k arrives from the engine. Ports:
// x_1…x_N, e_1…e_N (outputs), y_1…y_N (inputs).
//
// The plant first runs alone for [plant] anc_off_seconds (ANC off: e = d, the
// reference levels), then connects itself to every engine client it finds
// (x, e to the engine's in_0…in_2N−1, its out_0…out_N−1 to y) and keeps
// doing so as engines come and go. The engine → plant connection is made
// last, so it is the one JACK treats as the feedback edge of the loop: the
// plant hears y one period late, a fixed, known delay.
//
// The JACK process callback allocates nothing and takes no lock; it pushes
// per-block powers to this thread over an SPSC queue. The report (JSON) has
// the attenuation per node and in total over time.
#include <jack/jack.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/dsp/fir.hpp"
#include "anc/engine/random.hpp"
#include "anc/engine/scenario.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/toml_section.hpp"
#include "anc/platform/spsc_queue.hpp"
#include "commands.hpp"
#include "live_common.hpp"

namespace anc::cli {
namespace {

constexpr std::size_t kMaxNodes = 32;
constexpr double kPi = 3.14159265358979323846;

enum class SourceType { white, pink, tonal, file };

struct PlantConfig {
  std::size_t nodes = 4;
  double sample_rate = 0.0;  // 0 = whatever the server runs at
  std::string client_name = "anc_plant";
  std::vector<std::string> engines = {"anc_live", "anc_identify"};
  double anc_off_seconds = 1.0;
  double report_interval = 0.5;
  double sensor_noise = 0.0;
  double nan_at_seconds = 0.0;
  std::uint64_t seed = 1;
  SourceType source = SourceType::tonal;
  std::string source_name = "tonal";
  double level = 0.1;
  double frequency = 150.0;
  std::size_t harmonics = 4;
  std::string file;
  std::vector<std::vector<double>> primary, secondary;  // without the bulk delays
  std::size_t primary_delay = 96, secondary_delay = 4;
};

PlantConfig load_plant_config(const std::string& path) {
  toml::table root = io::parse_toml_file(path);
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key != "plant" && key != "source" && key != "paths") throw io::ConfigError(path + ": unknown key " + key);
    if (!v.is_table()) throw io::ConfigError(path + ": " + key + " must be a table ([" + key + "])");
  }
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  PlantConfig c;
  io::TomlSection p(root["plant"].as_table(), "plant", path);
  c.nodes = static_cast<std::size_t>(p.integer("nodes", 4, 1, kMaxNodes));
  c.sample_rate = p.number("sample_rate", 0.0, 0.0, false, 1e6);
  c.client_name = p.string("client_name", c.client_name);
  c.engines = p.strings("engines", c.engines);
  c.anc_off_seconds = p.number("anc_off_seconds", c.anc_off_seconds, 0.0, false, 3600.0);
  c.report_interval = p.number("report_interval", c.report_interval, 0.01, false, 60.0);
  c.sensor_noise = p.number("sensor_noise", c.sensor_noise, 0.0, false, 10.0);
  c.nan_at_seconds = p.number("nan_at_seconds", 0.0, 0.0, false, 1e6);
  c.seed = static_cast<std::uint64_t>(p.integer("seed", 1, 0));
  p.reject_unknown();

  io::TomlSection s(root["source"].as_table(), "source", path);
  c.source_name = s.string("type", "tonal");
  if (c.source_name == "white") {
    c.source = SourceType::white;
  } else if (c.source_name == "pink") {
    c.source = SourceType::pink;
  } else if (c.source_name == "tonal") {
    c.source = SourceType::tonal;
  } else if (c.source_name == "file") {
    c.source = SourceType::file;
  } else {
    s.fail("type", "must be one of white, pink, tonal, file");
  }
  c.level = s.number("level", c.level, 0.0, true, 1.0);
  c.frequency = s.number("frequency", c.frequency, 0.0, true, 1e5);
  c.harmonics = static_cast<std::size_t>(s.integer("harmonics", 4, 1, 64));
  c.file = s.string("file", "");
  if (c.source == SourceType::file && c.file.empty()) s.fail("file", "is required with type = \"file\"");
  if (c.source != SourceType::file && !c.file.empty()) s.fail("file", "is only used with type = \"file\"");
  if (!c.file.empty() && std::filesystem::path(c.file).is_relative()) c.file = (base / c.file).string();
  s.reject_unknown();

  io::TomlSection t(root["paths"].as_table(), "paths", path);
  c.primary = io::taps_entry(t, "primary", "primary_file", base);
  c.secondary = io::taps_entry(t, "secondary", "secondary_file", base);
  c.primary_delay = static_cast<std::size_t>(t.integer("primary_delay", 96, 0, 1 << 16));
  c.secondary_delay = static_cast<std::size_t>(t.integer("secondary_delay", 4, 0, 1 << 16));
  t.reject_unknown();
  for (const auto* rows : {&c.primary, &c.secondary})
    if (!rows->empty() && rows->size() != 1 && rows->size() != c.nodes)
      throw io::ConfigError(path + ": paths." + (rows == &c.primary ? "primary" : "secondary") + " must have 1 row or one per node (" +
                      std::to_string(c.nodes) + "), got " + std::to_string(rows->size()));
  // Defaults: the E3 paths of the paper (random, exponential envelope, unit energy).
  if (c.primary.empty()) {
    Rng rng(c.seed, 1000);
    c.primary = {random_path(rng, 16)};
  }
  if (c.secondary.empty()) {
    Rng rng(c.seed, 1001);
    c.secondary = {random_path(rng, 8)};
  }
  return c;
}

/// One node's noise source, unit-free; scaled to the configured RMS.
class Source {
 public:
  Source(const PlantConfig& c, std::size_t k, double rate, const std::vector<float>* file)
      : type_(c.source), rng_(c.seed, 2000 + k), file_(file) {
    if (type_ == SourceType::tonal) {
      for (std::size_t h = 1; h <= c.harmonics; ++h) {
        const double f = c.frequency * static_cast<double>(h);
        if (f >= 0.45 * rate) break;
        step_.push_back(2.0 * kPi * f / rate);
        amp_.push_back(1.0 / static_cast<double>(h));
        phase_.push_back(2.0 * kPi * rng_.uniform());
      }
      if (step_.empty()) throw std::runtime_error("source.frequency is above the Nyquist band");
    }
    if (file_) pos_ = file_->size() * k / std::max<std::size_t>(c.nodes, 1);  // each node at another point
    // Scale to the configured RMS, measured on a copy of the generator.
    Source probe = *this;
    double acc = 0.0;
    const std::size_t count = 1 << 16;
    for (std::size_t i = 0; i < count; ++i) {
      const double v = probe.raw();
      acc += v * v;
    }
    const double rms = std::sqrt(acc / count);
    gain_ = rms > 0 ? c.level / rms : 0.0;
  }
  double next() noexcept { return gain_ * raw(); }

 private:
  double raw() noexcept {
    switch (type_) {
      case SourceType::white: return rng_.gaussian();
      case SourceType::pink: {  // Paul Kellet's refined pink filter
        const double w = rng_.gaussian();
        b_[0] = 0.99886 * b_[0] + w * 0.0555179;
        b_[1] = 0.99332 * b_[1] + w * 0.0750759;
        b_[2] = 0.96900 * b_[2] + w * 0.1538520;
        b_[3] = 0.86650 * b_[3] + w * 0.3104856;
        b_[4] = 0.55000 * b_[4] + w * 0.5329522;
        b_[5] = -0.7616 * b_[5] - w * 0.0168980;
        const double out = b_[0] + b_[1] + b_[2] + b_[3] + b_[4] + b_[5] + b_[6] + w * 0.5362;
        b_[6] = w * 0.115926;
        return out;
      }
      case SourceType::tonal: {
        double v = 0.0;
        for (std::size_t h = 0; h < step_.size(); ++h) {
          v += amp_[h] * std::sin(phase_[h]);
          phase_[h] += step_[h];
          if (phase_[h] > 2.0 * kPi) phase_[h] -= 2.0 * kPi;
        }
        return v;
      }
      case SourceType::file: {
        const double v = (*file_)[pos_];
        if (++pos_ == file_->size()) pos_ = 0;
        return v;
      }
    }
    return 0.0;
  }

  SourceType type_;
  Rng rng_;
  const std::vector<float>* file_;
  std::size_t pos_ = 0;
  std::vector<double> step_, amp_, phase_;
  std::array<double, 7> b_{};
  double gain_ = 1.0;
};

struct BlockPowers {
  std::uint64_t block = 0;
  std::uint32_t frames = 0;
  std::uint32_t nonfinite_y = 0;
  bool nan_injected = false;
  std::array<double, kMaxNodes> d2{}, e2{}, y2{};
};

/// The room: everything the JACK process callback touches.
class Room {
 public:
  Room(const PlantConfig& c, double rate, std::size_t period, const std::vector<float>* file)
      : c_(c), n_(c.nodes), blocks_(1 << 14), noise_(c.seed, 3000) {
    for (std::size_t k = 0; k < n_; ++k) {
      sources_.emplace_back(c, k, rate, file);
      p_taps_.push_back(with_delay(c.primary.size() == 1 ? c.primary[0] : c.primary[k], c.primary_delay));
      s_taps_.push_back(with_delay(c.secondary.size() == 1 ? c.secondary[0] : c.secondary[k], c.secondary_delay));
    }
    for (std::size_t k = 0; k < n_; ++k) {
      p_state_.emplace_back(dsp::Fir<double>::state_size(p_taps_[k].size()), 0.0);
      s_state_.emplace_back(dsp::Fir<double>::state_size(s_taps_[k].size()), 0.0);
    }
    for (std::size_t k = 0; k < n_; ++k) {
      p_fir_.emplace_back(std::span<const double>(p_taps_[k]), std::span<double>(p_state_[k]));
      s_fir_.emplace_back(std::span<const double>(s_taps_[k]), std::span<double>(s_state_[k]));
    }
    nan_block_ = c.nan_at_seconds > 0 ? static_cast<std::uint64_t>(c.nan_at_seconds * rate / static_cast<double>(period))
                                      : UINT64_MAX;
  }

  static std::vector<double> with_delay(const std::vector<double>& h, std::size_t delay) {
    std::vector<double> out(delay, 0.0);
    out.insert(out.end(), h.begin(), h.end());
    return out;
  }

  ANC_REALTIME void process(jack_nframes_t frames, float* const* x, float* const* e, const float* const* y) noexcept {
    BlockPowers b;
    b.block = block_;
    b.frames = frames;
    const bool inject = block_ == nan_block_;
    b.nan_injected = inject;
    for (std::size_t k = 0; k < n_; ++k) {
      double d2 = 0, e2 = 0, y2 = 0;
      for (jack_nframes_t i = 0; i < frames; ++i) {
        const double s = sources_[k].next();
        const double xv = s + (c_.sensor_noise > 0 ? c_.sensor_noise * noise_.gaussian() : 0.0);
        const double d = p_fir_[k].step(s);
        double yv = y[k][i];
        if (!std::isfinite(yv)) {
          yv = 0.0;
          ++b.nonfinite_y;
        }
        const double ev = d - s_fir_[k].step(yv);
        x[k][i] = inject ? NAN : static_cast<float>(xv);
        e[k][i] = inject ? NAN : static_cast<float>(ev);
        d2 += d * d;
        e2 += ev * ev;
        y2 += yv * yv;
      }
      b.d2[k] = d2;
      b.e2[k] = e2;
      b.y2[k] = y2;
    }
    ++block_;
    (void)blocks_.try_push(b);
  }

  platform::SpscQueue<BlockPowers>& blocks() noexcept { return blocks_; }
  const std::vector<double>& secondary_taps(std::size_t k) const { return s_taps_[k]; }
  const std::vector<double>& primary_taps(std::size_t k) const { return p_taps_[k]; }

 private:
  const PlantConfig& c_;
  std::size_t n_;
  platform::SpscQueue<BlockPowers> blocks_;
  Rng noise_;
  std::vector<Source> sources_;
  std::vector<std::vector<double>> p_taps_, s_taps_, p_state_, s_state_;
  std::vector<dsp::Fir<double>> p_fir_, s_fir_;
  std::uint64_t block_ = 0, nan_block_ = UINT64_MAX;
};

struct JackPlant {
  jack_client_t* client = nullptr;
  std::vector<jack_port_t*> x, e, y;
  std::array<float*, kMaxNodes> xb{}, eb{};
  std::array<const float*, kMaxNodes> yb{};
  Room* room = nullptr;
  std::atomic<std::uint64_t> xruns{0};
  std::atomic<bool> shutdown{false};
  ~JackPlant() {
    if (client) {
      jack_deactivate(client);
      jack_client_close(client);
    }
  }
};

int jack_process(jack_nframes_t frames, void* arg) {
  auto* p = static_cast<JackPlant*>(arg);
  const std::size_t n = p->x.size();
  for (std::size_t k = 0; k < n; ++k) {
    p->xb[k] = static_cast<float*>(jack_port_get_buffer(p->x[k], frames));
    p->eb[k] = static_cast<float*>(jack_port_get_buffer(p->e[k], frames));
    p->yb[k] = static_cast<const float*>(jack_port_get_buffer(p->y[k], frames));
  }
  p->room->process(frames, p->xb.data(), p->eb.data(), p->yb.data());
  return 0;
}
int jack_xrun(void* arg) {
  static_cast<JackPlant*>(arg)->xruns.fetch_add(1, std::memory_order_relaxed);
  return 0;
}
void jack_shutdown(void* arg) { static_cast<JackPlant*>(arg)->shutdown.store(true); }

std::vector<std::string> jack_port_list(jack_client_t* c, const std::string& pattern, unsigned long flags) {
  std::vector<std::string> out;
  if (const char** ports = jack_get_ports(c, pattern.c_str(), nullptr, flags)) {
    for (const char** p = ports; *p; ++p) out.emplace_back(*p);
    jack_free(ports);
  }
  return out;
}

/// Connects the plant to the engine client `engine` (idempotent); returns
/// false if the engine lacks ports.
bool wire_engine(JackPlant& jp, const std::string& engine, std::size_t n, std::string& problem) {
  jack_client_t* c = jp.client;
  // PortAudio's JACK ports are numbered from 0.
  const auto in_name = [&](std::size_t j) { return engine + ":in_" + std::to_string(j); };
  const auto out_name = [&](std::size_t j) { return engine + ":out_" + std::to_string(j); };
  for (std::size_t j = 0; j < 2 * n; ++j)
    if (!jack_port_by_name(c, in_name(j).c_str())) {
      problem = "client " + engine + " has no port in_" + std::to_string(j) + " (" + std::to_string(2 * n) +
                " inputs are needed)";
      return false;
    }
  for (std::size_t k = 0; k < n; ++k)
    if (!jack_port_by_name(c, out_name(k).c_str())) {
      problem = "client " + engine + " has no port out_" + std::to_string(k);
      return false;
    }
  // Plant → engine first; anything else feeding the engine's inputs (PortAudio
  // connects them to the system capture ports) is removed, since JACK sums.
  for (std::size_t j = 0; j < 2 * n; ++j) {
    const std::string dst = in_name(j);
    const std::string src = jack_port_name(j < n ? jp.x[j] : jp.e[j - n]);
    jack_port_t* dp = jack_port_by_name(c, dst.c_str());
    if (!dp) return false;  // the engine is leaving
    if (const char** conns = jack_port_get_all_connections(c, dp)) {
      for (const char** q = conns; *q; ++q)
        if (src != *q) jack_disconnect(c, *q, dst.c_str());
      jack_free(conns);
    }
    if (!jack_port_connected_to(jack_port_by_name(c, src.c_str()), dst.c_str())) jack_connect(c, src.c_str(), dst.c_str());
  }
  // Engine → plant last: the feedback edge (one period of delay).
  for (std::size_t k = 0; k < n; ++k) {
    const std::string src = out_name(k);
    const std::string dst = jack_port_name(jp.y[k]);
    jack_port_t* sp = jack_port_by_name(c, src.c_str());
    if (!sp) return false;
    if (const char** conns = jack_port_get_all_connections(c, sp)) {
      for (const char** q = conns; *q; ++q)
        if (dst != *q) jack_disconnect(c, src.c_str(), *q);
      jack_free(conns);
    }
    if (!jack_port_connected_to(sp, dst.c_str())) jack_connect(c, src.c_str(), dst.c_str());
  }
  return true;
}

struct Interval {
  double t = 0.0;
  std::string client;
  std::vector<double> d2, e2, y2;
  std::uint64_t xruns = 0;  // JACK xruns during the interval
};

struct PlantOptions {
  std::string config, report;
  double duration = 0.0;
};

void run_plant(const PlantOptions& o) {
  const PlantConfig c = load_plant_config(o.config);
  const std::size_t n = c.nodes;
  std::vector<float> file_samples;
  int file_rate = 0;
  if (c.source == SourceType::file) {
    io::SoundReader r(c.file);
    file_rate = r.sample_rate();
    const std::size_t ch = r.channels();
    std::vector<float> block(ch * 4096);
    for (;;) {
      const std::size_t got = r.read(block.data(), 4096, 4096);
      if (!got) break;
      for (std::size_t i = 0; i < got; ++i) file_samples.push_back(block[i]);  // first channel
    }
    if (file_samples.empty()) throw std::runtime_error(c.file + ": empty sound file");
  }

  JackPlant jp;
  jack_status_t status{};
  jp.client = jack_client_open(c.client_name.c_str(), JackNoStartServer, &status);
  if (!jp.client)
    throw std::runtime_error("anc plant: cannot connect to the JACK server (is jackd running? JACK_DEFAULT_SERVER=" +
                             std::string(std::getenv("JACK_DEFAULT_SERVER") ? std::getenv("JACK_DEFAULT_SERVER") : "default") + ")");
  const double rate = jack_get_sample_rate(jp.client);
  const std::size_t period = jack_get_buffer_size(jp.client);
  if (c.sample_rate > 0 && std::abs(c.sample_rate - rate) > 0.5)
    throw std::runtime_error(o.config + ": plant.sample_rate = " + std::to_string(c.sample_rate) +
                             " but the JACK server runs at " + std::to_string(rate) + " Hz");
  if (file_rate && std::abs(file_rate - rate) > 0.5)
    throw std::runtime_error(c.file + ": sample rate " + std::to_string(file_rate) + " Hz differs from the JACK server's " +
                             std::to_string(rate) + " Hz");
  Room room(c, rate, period, c.source == SourceType::file ? &file_samples : nullptr);
  jp.room = &room;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string i = std::to_string(k + 1);
    jp.x.push_back(jack_port_register(jp.client, ("x_" + i).c_str(), JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0));
    jp.e.push_back(jack_port_register(jp.client, ("e_" + i).c_str(), JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0));
    jp.y.push_back(jack_port_register(jp.client, ("y_" + i).c_str(), JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0));
    if (!jp.x.back() || !jp.e.back() || !jp.y.back()) throw std::runtime_error("anc plant: cannot register JACK ports");
  }
  jack_set_process_callback(jp.client, &jack_process, &jp);
  jack_set_xrun_callback(jp.client, &jack_xrun, &jp);
  jack_on_shutdown(jp.client, &jack_shutdown, &jp);
  if (jack_activate(jp.client)) throw std::runtime_error("anc plant: cannot activate the JACK client");
  install_stop_signals();
  const std::string self = jack_get_client_name(jp.client);
  std::fprintf(stderr, "anc plant: %s, %zu nodes, %s source (RMS %.3g), %.0f Hz, period %zu; ANC off for %.1f s\n",
               self.c_str(), n, c.source_name.c_str(), c.level, rate, period, c.anc_off_seconds);

  std::vector<Interval> timeline;
  Interval cur;
  cur.d2.assign(n, 0.0);
  cur.e2.assign(n, 0.0);
  cur.y2.assign(n, 0.0);
  std::vector<double> off_d2(n, 0.0);
  std::uint64_t off_samples = 0, samples = 0, interval_samples = 0, nonfinite_y = 0, nan_blocks = 0;
  const auto interval_len = static_cast<std::uint64_t>(c.report_interval * rate);
  std::string connected, problem_shown;
  std::uint64_t xruns_seen = 0;
  auto last_scan = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  int exit_code = 0;
  std::string stop_reason = "end of --duration";
  const auto wall0 = std::chrono::steady_clock::now();

  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    BlockPowers b;
    while (room.blocks().try_pop(b)) {
      nonfinite_y += b.nonfinite_y;
      nan_blocks += b.nan_injected;
      if (b.nan_injected) std::fprintf(stderr, "anc plant: injected NaN into x and e at %.2f s\n", static_cast<double>(samples) / rate);
      const double t = static_cast<double>(samples) / rate;
      for (std::size_t k = 0; k < n; ++k) {
        if (t < c.anc_off_seconds) off_d2[k] += b.d2[k];
        cur.d2[k] += b.d2[k];
        cur.e2[k] += b.e2[k];
        cur.y2[k] += b.y2[k];
      }
      if (t < c.anc_off_seconds) off_samples += b.frames;
      samples += b.frames;
      interval_samples += b.frames;
      if (interval_samples >= interval_len) {
        cur.t = static_cast<double>(samples) / rate;
        cur.client = connected;
        const std::uint64_t xr = jp.xruns.load();
        cur.xruns = xr - xruns_seen;
        xruns_seen = xr;
        for (std::size_t k = 0; k < n; ++k) {
          cur.d2[k] /= static_cast<double>(interval_samples);
          cur.e2[k] /= static_cast<double>(interval_samples);
          cur.y2[k] /= static_cast<double>(interval_samples);
        }
        timeline.push_back(cur);
        std::fill(cur.d2.begin(), cur.d2.end(), 0.0);
        std::fill(cur.e2.begin(), cur.e2.end(), 0.0);
        std::fill(cur.y2.begin(), cur.y2.end(), 0.0);
        interval_samples = 0;
      }
    }
    const double t = static_cast<double>(samples) / rate;
    const auto now = std::chrono::steady_clock::now();
    if (t >= c.anc_off_seconds && now - last_scan > std::chrono::milliseconds(50)) {
      last_scan = now;
      std::string found;
      for (const auto& prefix : c.engines) {
        for (const auto& port : jack_port_list(jp.client, "^" + prefix + "[^:]*:in_0$", JackPortIsInput)) {
          const std::string client = port.substr(0, port.find(':'));
          if (client == self) continue;
          std::string problem;
          if (wire_engine(jp, client, n, problem)) {
            found = client;
          } else if (problem != problem_shown) {
            std::fprintf(stderr, "anc plant: %s\n", problem.c_str());
            problem_shown = problem;
          }
        }
        if (!found.empty()) break;
      }
      if (found != connected) {
        if (!found.empty()) std::fprintf(stderr, "anc plant: connected to %s at %.2f s\n", found.c_str(), t);
        else std::fprintf(stderr, "anc plant: %s left at %.2f s\n", connected.c_str(), t);
        connected = found;
      }
    }
    if (g_stop_requested.load()) {
      stop_reason = "stopped by a signal";
      break;
    }
    if (jp.shutdown.load()) {
      stop_reason = "the JACK server shut down";
      exit_code = 1;
      break;
    }
    if (o.duration > 0 && t >= o.duration) break;
    const double wall = std::chrono::duration<double>(now - wall0).count();
    if (wall > 2.0 && wall > t + 3.0) {
      stop_reason = "JACK stopped calling the plant (3 s)";
      exit_code = 1;
      break;
    }
  }
  jack_deactivate(jp.client);

  // Report.
  std::vector<double> off_db(n);
  for (std::size_t k = 0; k < n; ++k)
    off_db[k] = off_samples ? power_db(off_d2[k] / static_cast<double>(off_samples)) : 0.0;
  std::ostringstream js;
  js << "{\n  \"ok\": " << (exit_code ? "false" : "true") << ",\n  \"stop_reason\": \"" << stop_reason
     << "\",\n  \"sample_rate\": " << rate << ",\n  \"period\": " << period << ",\n  \"nodes\": " << n
     << ",\n  \"source\": \"" << c.source_name << "\",\n  \"level\": " << c.level
     << ",\n  \"primary_delay\": " << c.primary_delay << ",\n  \"secondary_delay\": " << c.secondary_delay
     << ",\n  \"secondary_bulk_delay\": " << bulk_delay(room.secondary_taps(0)) << ",\n  \"secondary\": [";
  for (std::size_t k = 0; k < n; ++k) js << (k ? ", " : "") << json_array(room.secondary_taps(k), "%.17g");
  js << "],\n  \"anc_off\": {\"seconds\": " << c.anc_off_seconds << ", \"d_power_db\": " << json_array(off_db, "%.2f")
     << "},\n  \"xruns\": " << jp.xruns.load() << ",\n  \"nan_blocks\": " << nan_blocks
     << ",\n  \"nonfinite_y\": " << nonfinite_y << ",\n  \"timeline\": [";
  for (std::size_t i = 0; i < timeline.size(); ++i) {
    const Interval& iv = timeline[i];
    std::vector<double> att(n), d_db(n), e_db(n), y_db(n);
    double sd = 0, se = 0;
    for (std::size_t k = 0; k < n; ++k) {
      d_db[k] = power_db(iv.d2[k]);
      e_db[k] = power_db(iv.e2[k]);
      y_db[k] = power_db(iv.y2[k]);
      att[k] = e_db[k] - d_db[k];
      sd += iv.d2[k];
      se += iv.e2[k];
    }
    js << (i ? ",\n    " : "\n    ") << "{\"t\": " << iv.t << ", \"client\": \"" << iv.client
       << "\", \"xruns\": " << iv.xruns << ", \"attenuation_db\": " << json_array(att, "%.2f") << ", \"total_db\": " << power_db(se) - power_db(sd)
       << ", \"d_db\": " << json_array(d_db, "%.2f") << ", \"e_db\": " << json_array(e_db, "%.2f")
       << ", \"y_db\": " << json_array(y_db, "%.2f") << "}";
  }
  js << "\n  ]\n}\n";
  if (!o.report.empty()) write_file_atomically(o.report, js.str());
  std::printf("anc plant: %s after %.2f s (%s); xruns %llu, NaN blocks injected %llu, non-finite y %llu\n",
              exit_code ? "FAILED" : "done", static_cast<double>(samples) / rate, stop_reason.c_str(),
              static_cast<unsigned long long>(jp.xruns.load()), static_cast<unsigned long long>(nan_blocks),
              static_cast<unsigned long long>(nonfinite_y));
  if (exit_code) throw std::runtime_error("anc plant: " + stop_reason);
}

}  // namespace

void add_plant(CLI::App& app) {
  auto o = std::make_shared<PlantOptions>();
  CLI::App* cmd = app.add_subcommand("plant", "Virtual acoustic room as a JACK client (sources, primary and secondary paths)");
  cmd->add_option("--config", o->config, "plant TOML (see README.live.md)")->required();
  cmd->add_option("--duration", o->duration, "seconds to run (default: until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--report", o->report, "JSON report: attenuation per node over time");
  cmd->callback([o] { run_plant(*o); });
}

}  // namespace anc::cli
