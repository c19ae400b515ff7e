// `anc plant`: the virtual acoustic room (anc::Room, engine/room.hpp) as a
// JACK client (platform::JackClient). Ports: x_1…x_N, e_1…e_N (outputs),
// y_1…y_N (inputs).
//
// The plant first runs alone for [plant] anc_off_seconds (ANC off: e = d, the
// reference levels), then connects itself to every engine client it finds
// (x, e to the engine's in_0…in_2N−1, its out_0…out_N−1 to y) and keeps
// doing so as engines come and go. The engine → plant connection is made
// last, so it is the one JACK treats as the feedback edge of the loop: the
// plant hears y one period late, a fixed, known delay.
//
// The JACK process callback runs Room::process, allocates nothing and takes
// no lock; it pushes per-block powers to this thread over an SPSC queue. The
// report (JSON) has the attenuation per node and in total over time.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/engine/random.hpp"
#include "anc/engine/room.hpp"
#include "anc/engine/scenario.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/toml_section.hpp"
#include "anc/platform/jack_client.hpp"
#include "anc/platform/spsc_queue.hpp"
#include "commands.hpp"
#include "json_report.hpp"
#include "live_common.hpp"

namespace anc::cli {
namespace {

struct PlantConfig {
  RoomConfig room;           // nodes, source, sensor noise, paths, delays, seed
  double sample_rate = 0.0;  // 0 = whatever the server runs at
  std::string client_name = "anc_plant";
  std::vector<std::string> engines = {"anc_live", "anc_identify"};
  double anc_off_seconds = 1.0;
  double report_interval = 0.5;
  double nan_at_seconds = 0.0;
  std::string source_name = "tonal";
  std::string file;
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
  RoomConfig& r = c.room;
  io::TomlSection p(root["plant"].as_table(), "plant", path);
  r.nodes = static_cast<std::size_t>(p.integer("nodes", 4, 1, kRoomMaxNodes));
  c.sample_rate = p.number("sample_rate", 0.0, 0.0, false, 1e6);
  c.client_name = p.string("client_name", c.client_name);
  c.engines = p.strings("engines", c.engines);
  c.anc_off_seconds = p.number("anc_off_seconds", c.anc_off_seconds, 0.0, false, 3600.0);
  c.report_interval = p.number("report_interval", c.report_interval, 0.01, false, 60.0);
  r.sensor_noise = p.number("sensor_noise", 0.0, 0.0, false, 10.0);
  c.nan_at_seconds = p.number("nan_at_seconds", 0.0, 0.0, false, 1e6);
  r.seed = static_cast<std::uint64_t>(p.integer("seed", 1, 0));
  p.reject_unknown();

  io::TomlSection s(root["source"].as_table(), "source", path);
  c.source_name = s.string("type", "tonal");
  if (c.source_name == "white") {
    r.source = RoomSource::white;
  } else if (c.source_name == "pink") {
    r.source = RoomSource::pink;
  } else if (c.source_name == "tonal") {
    r.source = RoomSource::tonal;
  } else if (c.source_name == "file") {
    r.source = RoomSource::file;
  } else {
    s.fail("type", "must be one of white, pink, tonal, file");
  }
  r.level = s.number("level", 0.1, 0.0, true, 1.0);
  r.frequency = s.number("frequency", 150.0, 0.0, true, 1e5);
  r.harmonics = static_cast<std::size_t>(s.integer("harmonics", 4, 1, 64));
  c.file = s.string("file", "");
  if (r.source == RoomSource::file && c.file.empty()) s.fail("file", "is required with type = \"file\"");
  if (r.source != RoomSource::file && !c.file.empty()) s.fail("file", "is only used with type = \"file\"");
  if (!c.file.empty() && std::filesystem::path(c.file).is_relative()) c.file = (base / c.file).string();
  s.reject_unknown();

  io::TomlSection t(root["paths"].as_table(), "paths", path);
  r.primary = io::taps_entry(t, "primary", "primary_file", base);
  r.secondary = io::taps_entry(t, "secondary", "secondary_file", base);
  r.primary_delay = static_cast<std::size_t>(t.integer("primary_delay", 96, 0, 1 << 16));
  r.secondary_delay = static_cast<std::size_t>(t.integer("secondary_delay", 4, 0, 1 << 16));
  t.reject_unknown();
  for (const auto* rows : {&r.primary, &r.secondary})
    if (!rows->empty() && rows->size() != 1 && rows->size() != r.nodes)
      throw io::ConfigError(path + ": paths." + (rows == &r.primary ? "primary" : "secondary") +
                            " must have 1 row or one per node (" + std::to_string(r.nodes) + "), got " +
                            std::to_string(rows->size()));
  // Defaults: the E3 paths of the paper (random, exponential envelope, unit energy).
  if (r.primary.empty()) {
    Rng rng(r.seed, 1000);
    r.primary = {random_path(rng, 16)};
  }
  if (r.secondary.empty()) {
    Rng rng(r.seed, 1001);
    r.secondary = {random_path(rng, 8)};
  }
  return c;
}

/// The JACK callback's work: outputs x_1, e_1, x_2, e_2, … (registration
/// order), inputs y_1…y_N; one RoomBlock per period to the report thread.
class RoomProcessor final : public platform::JackProcessor {
 public:
  explicit RoomProcessor(Room& room) : room_(room), blocks_(1 << 14) {}
  ANC_REALTIME void process(std::span<const float* const> in, std::span<float* const> out,
                            std::size_t frames) noexcept override {
    const std::size_t n = room_.nodes();
    for (std::size_t k = 0; k < n; ++k) {
      x_[k] = out[2 * k];
      e_[k] = out[2 * k + 1];
    }
    RoomBlock b;
    room_.process(in.first(n), std::span<float* const>(x_.data(), n), std::span<float* const>(e_.data(), n), frames, b);
    (void)blocks_.try_push(b);
  }
  platform::SpscQueue<RoomBlock>& blocks() noexcept { return blocks_; }

 private:
  Room& room_;
  platform::SpscQueue<RoomBlock> blocks_;
  std::array<float*, kRoomMaxNodes> x_{}, e_{};
};

/// Connects the plant to the engine client `engine` (idempotent); returns
/// false if the engine lacks ports.
bool wire_engine(platform::JackClient& jc, const std::string& engine, std::size_t n, std::string& problem) {
  // PortAudio's JACK ports are numbered from 0.
  const auto in_name = [&](std::size_t j) { return engine + ":in_" + std::to_string(j); };
  const auto out_name = [&](std::size_t j) { return engine + ":out_" + std::to_string(j); };
  for (std::size_t j = 0; j < 2 * n; ++j)
    if (!jc.port_exists(in_name(j))) {
      problem = "client " + engine + " has no port in_" + std::to_string(j) + " (" + std::to_string(2 * n) +
                " inputs are needed)";
      return false;
    }
  for (std::size_t k = 0; k < n; ++k)
    if (!jc.port_exists(out_name(k))) {
      problem = "client " + engine + " has no port out_" + std::to_string(k);
      return false;
    }
  // Plant → engine first; anything else feeding the engine's inputs (PortAudio
  // connects them to the system capture ports) is removed, since JACK sums.
  for (std::size_t j = 0; j < 2 * n; ++j)
    if (!jc.connect_only_source(jc.output_name(j < n ? 2 * j : 2 * (j - n) + 1), in_name(j)))
      return false;  // the engine is leaving
  // Engine → plant last: the feedback edge (one period of delay).
  for (std::size_t k = 0; k < n; ++k)
    if (!jc.connect_only_destination(out_name(k), jc.input_name(k))) return false;
  return true;
}

struct PlantOptions {
  std::string config, report;
  double duration = 0.0;
};

void run_plant(const PlantOptions& o) {
  PlantConfig c = load_plant_config(o.config);
  const std::size_t n = c.room.nodes;
  int file_rate = 0;
  if (c.room.source == RoomSource::file) {
    io::SoundReader r(c.file);
    file_rate = r.sample_rate();
    const std::size_t ch = r.channels();
    std::vector<float> block(ch * 4096);
    for (;;) {
      const std::size_t got = r.read(block.data(), 4096, 4096);
      if (!got) break;
      for (std::size_t i = 0; i < got; ++i) c.room.file_samples.push_back(block[i]);  // first channel
    }
    if (c.room.file_samples.empty()) throw std::runtime_error(c.file + ": empty sound file");
  }

  std::unique_ptr<platform::JackClient> jc;
  try {
    jc = std::make_unique<platform::JackClient>(c.client_name);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("anc plant: ") + e.what());
  }
  const double rate = jc->sample_rate();
  const std::size_t period = jc->period();
  if (c.sample_rate > 0 && std::abs(c.sample_rate - rate) > 0.5)
    throw std::runtime_error(o.config + ": plant.sample_rate = " + std::to_string(c.sample_rate) +
                             " but the JACK server runs at " + std::to_string(rate) + " Hz");
  if (file_rate && std::abs(file_rate - rate) > 0.5)
    throw std::runtime_error(c.file + ": sample rate " + std::to_string(file_rate) + " Hz differs from the JACK server's " +
                             std::to_string(rate) + " Hz");
  c.room.sample_rate = rate;
  c.room.nan_block = c.nan_at_seconds > 0
                         ? static_cast<std::uint64_t>(c.nan_at_seconds * rate / static_cast<double>(period))
                         : UINT64_MAX;
  Room room(c.room);
  RoomProcessor proc(room);
  try {
    for (std::size_t k = 0; k < n; ++k) {
      const std::string i = std::to_string(k + 1);
      jc->add_output("x_" + i);
      jc->add_output("e_" + i);
      jc->add_input("y_" + i);
    }
    jc->activate(proc);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("anc plant: ") + e.what());
  }
  install_stop_signals();
  const std::string self = jc->name();
  std::fprintf(stderr, "anc plant: %s, %zu nodes, %s source (RMS %.3g), %.0f Hz, period %zu; ANC off for %.1f s\n",
               self.c_str(), n, c.source_name.c_str(), c.room.level, rate, period, c.anc_off_seconds);

  RoomStatistics stats(n, rate, c.report_interval, c.anc_off_seconds);
  std::vector<std::string> interval_client;      // per timeline entry
  std::vector<std::uint64_t> interval_xruns;     // JACK xruns during the interval
  std::string connected, problem_shown;
  std::uint64_t xruns_seen = 0;
  auto last_scan = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  int exit_code = 0;
  std::string stop_reason = "end of --duration";
  const auto wall0 = std::chrono::steady_clock::now();

  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    RoomBlock b;
    while (proc.blocks().try_pop(b)) {
      if (b.nan_injected) std::fprintf(stderr, "anc plant: injected NaN into x and e at %.2f s\n", stats.seconds());
      if (stats.add(b)) {
        const std::uint64_t xr = jc->xruns();
        interval_client.push_back(connected);
        interval_xruns.push_back(xr - xruns_seen);
        xruns_seen = xr;
      }
    }
    const double t = stats.seconds();
    const auto now = std::chrono::steady_clock::now();
    if (t >= c.anc_off_seconds && now - last_scan > std::chrono::milliseconds(50)) {
      last_scan = now;
      std::string found;
      for (const auto& prefix : c.engines) {
        for (const auto& port : jc->find_ports("^" + prefix + "[^:]*:in_0$", true)) {
          const std::string client = port.substr(0, port.find(':'));
          if (client == self) continue;
          std::string problem;
          if (wire_engine(*jc, client, n, problem)) {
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
    if (jc->server_shut_down()) {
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
  jc->deactivate();

  // Report.
  std::vector<double> off_db(n);
  const std::vector<double> off_d2 = stats.anc_off_d2();
  for (std::size_t k = 0; k < n; ++k) off_db[k] = stats.anc_off_samples() ? power_db(off_d2[k]) : 0.0;
  Json js;
  js["schema"] = kReportSchema;
  js["ok"] = exit_code == 0;
  js["stop_reason"] = stop_reason;
  js["sample_rate"] = json_number(rate);
  js["period"] = period;
  js["nodes"] = n;
  js["source"] = c.source_name;
  js["level"] = json_number(c.room.level);
  js["primary_delay"] = c.room.primary_delay;
  js["secondary_delay"] = c.room.secondary_delay;
  js["secondary_bulk_delay"] = bulk_delay(room.secondary_response(0));
  Json secondary = Json::array();
  for (std::size_t k = 0; k < n; ++k) secondary.push_back(json_array(room.secondary_response(k), "%.17g"));
  js["secondary"] = std::move(secondary);
  js["anc_off"] = {{"seconds", json_number(c.anc_off_seconds)}, {"d_power_db", json_array(off_db, "%.2f")}};
  js["xruns"] = jc->xruns();
  js["nan_blocks"] = stats.nan_blocks();
  js["nonfinite_y"] = stats.nonfinite_y();
  Json timeline = Json::array();
  for (std::size_t i = 0; i < stats.timeline().size(); ++i) {
    const RoomInterval& iv = stats.timeline()[i];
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
    timeline.push_back({{"t", json_number(iv.t)},
                        {"client", interval_client[i]},
                        {"xruns", interval_xruns[i]},
                        {"attenuation_db", json_array(att, "%.2f")},
                        {"total_db", json_number(power_db(se) - power_db(sd))},
                        {"d_db", json_array(d_db, "%.2f")},
                        {"e_db", json_array(e_db, "%.2f")},
                        {"y_db", json_array(y_db, "%.2f")}});
  }
  js["timeline"] = std::move(timeline);
  if (!o.report.empty()) write_file_atomically(o.report, json_text(js));
  std::printf("anc plant: %s after %.2f s (%s); xruns %llu, NaN blocks injected %llu, non-finite y %llu\n",
              exit_code ? "FAILED" : "done", stats.seconds(), stop_reason.c_str(),
              static_cast<unsigned long long>(jc->xruns()), static_cast<unsigned long long>(stats.nan_blocks()),
              static_cast<unsigned long long>(stats.nonfinite_y()));
  if (exit_code) throw std::runtime_error("anc plant: " + stop_reason);
}

}  // namespace

void add_plant(CLI::App& app) {
  auto o = std::make_shared<PlantOptions>();
  CLI::App* cmd = app.add_subcommand("plant", "Virtual acoustic room as a JACK client (sources, primary and secondary paths)");
  cmd->add_option("--config", o->config, "plant TOML (see README.md, section Live)")->required();
  cmd->add_option("--duration", o->duration, "seconds to run (default: until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--report", o->report, "JSON report: attenuation per node over time");
  cmd->callback([o] { run_plant(*o); });
}

}  // namespace anc::cli
