// SPDX-License-Identifier: Apache-2.0
// `anc plant`: the virtual acoustic room (anc::Room, engine/room.hpp) as a
// JACK client (audio::JackClient). Ports: x_1…x_N, e_1…e_N (outputs),
// y_1…y_N (inputs).
//
// The plant first runs alone for [plant] anc_off_seconds (ANC off: e = d, the
// reference levels), then connects itself to every engine client it finds
// (x, e to the engine's in_0…in_2N−1, its out_0…out_N−1 to y) and keeps
// doing so as engines come and go. The engine → plant connection is made
// last, so it is the one JACK treats as the feedback edge of the loop: the
// plant hears y one period late, a fixed, known delay.
//
// The coupled room (SPEC §12; a [room] table, the image-source model, or
// paths.secondary_matrix_file): one source, every loudspeaker into every
// error microphone, and the one shared reference on every x_k port.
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
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/audio/jack_client.hpp"
#include "anc/dsp/random.hpp"
#include "anc/io/config.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/toml_section.hpp"
#include "anc/platform/spsc_queue.hpp"
#include "anc/sim/image_source.hpp"
#include "anc/sim/room.hpp"
#include "anc/sim/scenario.hpp"
#include "commands.hpp"
#include "json_report.hpp"
#include "live_common.hpp"
#include "live_config.hpp"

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
  /// [room]: the coupled room's paths from the image-source model, computed
  /// at the server's rate (resolve_room_model).
  std::optional<io::RoomSettings> room_model;
};

PlantConfig load_plant_config(const std::string& path) {
  toml::table root = io::parse_toml_file(path);
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key != "plant" && key != "source" && key != "paths" && key != "room")
      throw io::ConfigError(path + ": unknown key " + key);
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
  r.secondary_matrix = io::taps_entry(t, "secondary_matrix", "secondary_matrix_file", base);
  r.primary_delay = static_cast<std::size_t>(t.integer("primary_delay", 96, 0, 1 << 16));
  r.secondary_delay = static_cast<std::size_t>(t.integer("secondary_delay", 4, 0, 1 << 16));
  // The paths' change (tests of online modelling, docs/online-modelling.md).
  r.change_at = t.number("change_at", -1.0, -1.0, false, 1e6);
  r.change_delay = static_cast<std::size_t>(t.integer("change_delay", 0, 0, 1 << 16));
  r.change_gain = t.number("change_gain", 1.0, -1e3, false, 1e3);
  r.change_secondary = io::taps_entry(t, "change_secondary", "change_secondary_file", base);
  t.reject_unknown();
  check_float_taps(r.change_secondary, path, "paths.change_secondary");
  check_float_taps(r.primary, path, "paths.primary");  // the room's signals are floats
  check_float_taps(r.secondary, path, "paths.secondary");
  check_float_taps(r.secondary_matrix, path, "paths.secondary_matrix");
  for (const auto* rows : {&r.primary, &r.secondary})
    if (!rows->empty() && rows->size() != 1 && rows->size() != r.nodes)
      throw io::ConfigError(path + ": paths." + (rows == &r.primary ? "primary" : "secondary") +
                            " must have 1 row or one per node (" + std::to_string(r.nodes) + "), got " +
                            std::to_string(rows->size()));
  if (!r.secondary_matrix.empty() && r.secondary_matrix.size() != r.nodes * r.nodes)
    throw io::ConfigError(path + ": paths.secondary_matrix must have N² = " + std::to_string(r.nodes * r.nodes) +
                          " rows (row l·N + k: speaker k -> mic l), got " + std::to_string(r.secondary_matrix.size()));
  if (!r.secondary_matrix.empty() && !r.secondary.empty())
    throw io::ConfigError(path + ": paths.secondary_matrix and paths.secondary are both given; use one");

  if (root.contains("room")) {
    io::TomlSection m(root["room"].as_table(), "room", path);
    if (m.has("primary_delay"))
      m.fail("primary_delay", "is paths.primary_delay in a plant file (the bulk delay on top of the room's response)");
    c.room_model = io::read_room_settings(m, r.nodes);
    m.reject_unknown();
    if (!r.primary.empty() || !r.secondary.empty() || !r.secondary_matrix.empty())
      throw io::ConfigError(path +
                            ": [room] computes the primary and secondary paths; [paths] then holds only "
                            "primary_delay and secondary_delay");
    return c;
  }
  // Defaults: the E3 paths of the paper (random, exponential envelope, unit energy).
  if (r.primary.empty()) {
    Rng rng(r.seed, 1000);
    r.primary = {random_path(rng, 16)};
  }
  if (r.secondary.empty() && r.secondary_matrix.empty()) {
    Rng rng(r.seed, 1001);
    r.secondary = {random_path(rng, 8)};
  }
  return c;
}

/// [room]: the coupled room's primary rows p_l and secondary matrix s_lk
/// from the image-source model at the server's rate (SPEC §12). The default
/// layout: the nodes on the ring's circle in the unit square scaled to the
/// floor plan, as for a run configuration with network.topology = "ring".
void resolve_room_model(PlantConfig& c, const std::string& path) {
  if (!c.room_model) return;
  const io::RoomSettings& r = *c.room_model;
  ShoeboxRoom room;
  room.size = r.size;
  room.beta = r.beta;
  room.order = r.order;
  room.sample_rate = c.room.sample_rate;
  const Point3 source = r.source.value_or(Point3{0.5 * r.size[0], 0.5 * r.size[1], 0.5 * r.size[2]});
  try {
    RoomLayout layout = default_room_layout(room, make_ring(c.room.nodes), source);
    if (!r.speakers.empty()) layout.speakers = r.speakers;
    if (!r.mics.empty()) {
      layout.mics = r.mics;
    } else if (!r.speakers.empty()) {  // 0.1 m from each given speaker, towards the centre
      for (std::size_t k = 0; k < layout.speakers.size(); ++k) {
        Point3 m = layout.speakers[k];
        m[0] += m[0] < 0.5 * r.size[0] ? 0.1 : -0.1;
        layout.mics[k] = m;
      }
    }
    RoomPaths paths = room_paths(room, layout, r.primary_taps, r.secondary_taps, 0, r.coupling);
    c.room.primary = std::move(paths.primary);
    c.room.secondary_matrix = std::move(paths.secondary);
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(path + ": " + e.what());
  }
}

/// The JACK callback's work: outputs x_1, e_1, x_2, e_2, … (registration
/// order), inputs y_1…y_N; one RoomBlock per period to the report thread.
class RoomProcessor final : public audio::JackProcessor {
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
bool wire_engine(audio::JackClient& jc, const std::string& engine, std::size_t n, std::string& problem) {
  // PortAudio's JACK ports are numbered from 0.
  const auto in_name = [&](std::size_t j) { return engine + ":in_" + std::to_string(j); };
  const auto out_name = [&](std::size_t j) { return engine + ":out_" + std::to_string(j); };
  // The engine's node count from its ports (2N inputs, N outputs) must be
  // the plant's: with any other, x_k, e_k and y_k would land on other nodes'
  // channels.
  const std::size_t ins = jc.find_ports("^" + engine + ":in_[0-9]+$", true).size();
  const std::size_t outs = jc.find_ports("^" + engine + ":out_[0-9]+$", false).size();
  if (ins != 2 * n || outs != n) {
    problem = "client " + engine + " has " + std::to_string(ins) + " inputs and " + std::to_string(outs) +
              " outputs; the plant's " + std::to_string(n) + " nodes (plant.nodes) need " + std::to_string(2 * n) +
              " and " + std::to_string(n) + ": not connected (the engine's network.nodes must equal plant.nodes)";
    return false;
  }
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

/// [source] type = "file": the file's first channel becomes the source
/// signal; returns the file's rate (0 for the other sources).
int load_source_file(PlantConfig& c) {
  if (c.room.source != RoomSource::file) return 0;
  io::SoundReader r(c.file);
  const std::size_t ch = r.channels();
  std::vector<float> block(ch * 4096);
  for (;;) {
    const std::size_t got = r.read(block.data(), 4096, 4096);
    if (!got) break;
    for (std::size_t i = 0; i < got; ++i) c.room.file_samples.push_back(block[i]);  // first channel
  }
  if (c.room.file_samples.empty()) throw std::runtime_error(c.file + ": empty sound file");
  return r.sample_rate();
}

/// The JACK client, its rate checked against plant.sample_rate and the file's.
std::unique_ptr<audio::JackClient> open_client(const PlantConfig& c, const std::string& config_path, int file_rate) {
  std::unique_ptr<audio::JackClient> jc;
  try {
    jc = std::make_unique<audio::JackClient>(c.client_name);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("anc plant: ") + e.what());
  }
  const double rate = jc->sample_rate();
  if (c.sample_rate > 0 && std::abs(c.sample_rate - rate) > 0.5)
    throw std::runtime_error(config_path + ": plant.sample_rate = " + std::to_string(c.sample_rate) +
                             " but the JACK server runs at " + std::to_string(rate) + " Hz");
  if (file_rate && std::abs(file_rate - rate) > 0.5)
    throw std::runtime_error(c.file + ": sample rate " + std::to_string(file_rate) +
                             " Hz differs from the JACK server's " + std::to_string(rate) + " Hz");
  return jc;
}

/// Registers x_k, e_k (outputs) and y_k (inputs) per node and starts the callback.
void activate_ports(audio::JackClient& jc, std::size_t n, RoomProcessor& proc) {
  try {
    for (std::size_t k = 0; k < n; ++k) {
      const std::string i = std::to_string(k + 1);
      jc.add_output("x_" + i);
      jc.add_output("e_" + i);
      jc.add_input("y_" + i);
    }
    jc.activate(proc);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("anc plant: ") + e.what());
  }
}

/// The report thread while the plant runs: the callback's blocks into the
/// statistics and the timeline, the engines found and wired, the stop
/// conditions. Only this thread touches it.
class PlantLoop {
 public:
  PlantLoop(const PlantConfig& c, audio::JackClient& jc, RoomProcessor& proc, double rate, std::size_t period)
      : c_(c),
        jc_(jc),
        proc_(proc),
        n_(c.room.nodes),
        rate_(rate),
        period_(period),
        self_(jc.name()),
        stats_(n_, rate, c.report_interval, c.anc_off_seconds) {}

  /// Until --duration (0: none), a signal, the server's end or a stall.
  void run(double duration) {
    last_scan_ = std::chrono::steady_clock::now() - std::chrono::seconds(1);
    const auto wall0 = std::chrono::steady_clock::now();
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      drain_blocks();
      const double t = stats_.seconds();
      const auto now = std::chrono::steady_clock::now();
      if (t >= c_.anc_off_seconds && now - last_scan_ > std::chrono::milliseconds(50)) {
        last_scan_ = now;
        connect_engines(t);
      }
      if (should_stop(t, std::chrono::duration<double>(now - wall0).count(), duration)) break;
    }
  }

  /// --report (tests/json_reports.py lists the fields).
  std::string report_json(const Room& room) const;

  const RoomStatistics& stats() const { return stats_; }
  int exit_code() const { return exit_code_; }
  const std::string& stop_reason() const { return stop_reason_; }

 private:
  void drain_blocks() {
    RoomBlock b;
    while (proc_.blocks().try_pop(b)) {
      if (b.nan_injected) std::fprintf(stderr, "anc plant: injected NaN into x and e at %.2f s\n", stats_.seconds());
      if (stats_.add(b)) {
        const std::uint64_t xr = jc_.xruns();
        interval_client_.push_back(connected_);
        interval_xruns_.push_back(xr - xruns_seen_);
        xruns_seen_ = xr;
      }
    }
  }

  /// Wires the first engine client found (by [plant] engines prefix) and
  /// reports engines arriving and leaving.
  void connect_engines(double t) {
    std::string found;
    for (const auto& prefix : c_.engines) {
      for (const auto& port : jc_.find_ports("^" + prefix + "[^:]*:in_0$", true)) {
        const std::string client = port.substr(0, port.find(':'));
        if (client == self_) continue;
        std::string problem;
        if (wire_engine(jc_, client, n_, problem)) {
          found = client;
        } else if (problem != problem_shown_) {
          std::fprintf(stderr, "anc plant: %s\n", problem.c_str());
          problem_shown_ = problem;
        }
      }
      if (!found.empty()) break;
    }
    if (found != connected_) {
      if (!found.empty())
        std::fprintf(stderr,
                     "anc plant: connected to %s at %.2f s (%zu nodes: x_k -> in_k-1, e_k -> in_%zu+k-1, out_k-1 -> "
                     "y_k)\n",
                     found.c_str(), t, n_, n_);
      else
        std::fprintf(stderr, "anc plant: %s left at %.2f s\n", connected_.c_str(), t);
      connected_ = found;
    }
  }

  bool should_stop(double t, double wall, double duration) {
    if (g_stop_requested.load()) {
      stop_reason_ = "stopped by a signal";
      return true;
    }
    if (jc_.server_shut_down()) {
      stop_reason_ = "the JACK server shut down";
      exit_code_ = 1;
      return true;
    }
    if (duration > 0 && t >= duration) return true;
    if (wall > 2.0 && wall > t + 3.0) {
      stop_reason_ = "JACK stopped calling the plant (3 s)";
      exit_code_ = 1;
      return true;
    }
    return false;
  }

  Json timeline_json() const;

  const PlantConfig& c_;
  audio::JackClient& jc_;
  RoomProcessor& proc_;
  std::size_t n_;
  double rate_;         // the server's, read at the start
  std::size_t period_;  // frames
  std::string self_;
  RoomStatistics stats_;
  std::vector<std::string> interval_client_;   // per timeline entry
  std::vector<std::uint64_t> interval_xruns_;  // JACK xruns during the interval
  std::string connected_, problem_shown_;
  std::uint64_t xruns_seen_ = 0;
  std::chrono::steady_clock::time_point last_scan_;
  int exit_code_ = 0;
  std::string stop_reason_ = "end of --duration";
};

Json PlantLoop::timeline_json() const {
  Json timeline = Json::array();
  for (std::size_t i = 0; i < stats_.timeline().size(); ++i) {
    const RoomInterval& iv = stats_.timeline()[i];
    std::vector<double> att(n_), d_db(n_), e_db(n_), y_db(n_);
    double sd = 0, se = 0;
    for (std::size_t k = 0; k < n_; ++k) {
      d_db[k] = power_db(iv.d2[k]);
      e_db[k] = power_db(iv.e2[k]);
      y_db[k] = power_db(iv.y2[k]);
      att[k] = e_db[k] - d_db[k];
      sd += iv.d2[k];
      se += iv.e2[k];
    }
    timeline.push_back({{"t", json_number(iv.t)},
                        {"client", interval_client_[i]},
                        {"xruns", interval_xruns_[i]},
                        {"attenuation_db", json_array(att, "%.2f")},
                        {"total_db", json_number(power_db(se) - power_db(sd))},
                        {"d_db", json_array(d_db, "%.2f")},
                        {"e_db", json_array(e_db, "%.2f")},
                        {"y_db", json_array(y_db, "%.2f")},
                        {"y_peak", json_array(iv.y_peak)}});
  }
  return timeline;
}

std::string PlantLoop::report_json(const Room& room) const {
  std::vector<double> off_db(n_);
  const std::vector<double> off_d2 = stats_.anc_off_d2();
  for (std::size_t k = 0; k < n_; ++k) off_db[k] = stats_.anc_off_samples() ? power_db(off_d2[k]) : 0.0;
  Json js;
  js["schema"] = kReportSchema;
  js["version"] = kVersion;
  js["ok"] = exit_code_ == 0;
  js["stop_reason"] = stop_reason_;
  js["sample_rate"] = json_number(rate_);
  js["period"] = period_;
  js["nodes"] = n_;
  js["source"] = c_.source_name;
  js["level"] = json_number(c_.room.level);
  js["primary_delay"] = c_.room.primary_delay;
  js["secondary_delay"] = c_.room.secondary_delay;
  js["secondary_bulk_delay"] = bulk_delay(room.secondary_response(0));
  js["change_at"] = json_number(c_.room.change_at);
  Json after = Json::array();
  for (std::size_t k = 0; k < n_; ++k) after.push_back(json_array(room.secondary_response_after(k), "%.17g"));
  js["secondary_after"] = std::move(after);
  Json secondary = Json::array();
  for (std::size_t k = 0; k < n_; ++k) secondary.push_back(json_array(room.secondary_response(k), "%.17g"));
  js["secondary"] = std::move(secondary);  // the coupled room: the own paths s_kk
  js["coupled"] = room.config().coupled();
  Json matrix;  // null unless coupled: N² rows l·N + k, with the bulk delay
  if (room.config().coupled()) {
    matrix = Json::array();
    for (std::size_t l = 0; l < n_; ++l)
      for (std::size_t k = 0; k < n_; ++k) matrix.push_back(json_array(room.secondary_response(l, k), "%.17g"));
  }
  js["secondary_matrix"] = std::move(matrix);
  js["anc_off"] = {{"seconds", json_number(c_.anc_off_seconds)}, {"d_power_db", json_array(off_db, "%.2f")}};
  js["xruns"] = jc_.xruns();
  js["nan_blocks"] = stats_.nan_blocks();
  js["nonfinite_y"] = stats_.nonfinite_y();
  js["y_peak"] = json_array(stats_.y_peak());
  js["timeline"] = timeline_json();
  return json_text(js);
}

void run_plant(const PlantOptions& o) {
  PlantConfig c = load_plant_config(o.config);
  const std::size_t n = c.room.nodes;
  const int file_rate = load_source_file(c);
  const std::unique_ptr<audio::JackClient> jc = open_client(c, o.config, file_rate);
  const double rate = jc->sample_rate();
  const std::size_t period = jc->period();
  c.room.sample_rate = rate;
  resolve_room_model(c, o.config);
  c.room.nan_block = c.nan_at_seconds > 0
                         ? static_cast<std::uint64_t>(c.nan_at_seconds * rate / static_cast<double>(period))
                         : UINT64_MAX;
  Room room(c.room);
  RoomProcessor proc(room);
  activate_ports(*jc, n, proc);
  install_stop_signals();
  std::fprintf(stderr, "anc plant: %s, %zu nodes%s, %s source (RMS %.3g), %.0f Hz, period %zu; ANC off for %.1f s\n",
               jc->name().c_str(), n,
               c.room.coupled() ? " (coupled room: every speaker into every mic, one shared reference)" : "",
               c.source_name.c_str(), c.room.level, rate, period, c.anc_off_seconds);

  PlantLoop loop(c, *jc, proc, rate, period);
  loop.run(o.duration);
  jc->deactivate();

  if (!o.report.empty()) write_file_atomically(o.report, loop.report_json(room));
  std::printf("anc plant: %s after %.2f s (%s); xruns %llu, NaN blocks injected %llu, non-finite y %llu\n",
              loop.exit_code() ? "FAILED" : "done", loop.stats().seconds(), loop.stop_reason().c_str(),
              static_cast<unsigned long long>(jc->xruns()), static_cast<unsigned long long>(loop.stats().nan_blocks()),
              static_cast<unsigned long long>(loop.stats().nonfinite_y()));
  if (loop.exit_code()) throw std::runtime_error("anc plant: " + loop.stop_reason());
}

}  // namespace

void add_plant(CLI::App& app) {
  auto o = std::make_shared<PlantOptions>();
  CLI::App* cmd =
      app.add_subcommand("plant", "Virtual acoustic room as a JACK client (sources, primary and secondary paths)");
  cmd->add_option("--config", o->config, "plant TOML (see docs/live.md)")->required();
  cmd->add_option("--duration", o->duration, "seconds to run (default: until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--report", o->report, "JSON report: attenuation per node over time");
  cmd->callback([o] { run_plant(*o); });
}

}  // namespace anc::cli
