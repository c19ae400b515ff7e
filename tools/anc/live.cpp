// SPDX-License-Identifier: Apache-2.0
// `anc live`: FxDMLMS with measured error on a PortAudio duplex stream.
//
// Inputs x_1…x_N, e_1…e_N; outputs y_1…y_N (a coupled model, SPEC §12:
// x_1 is the shared reference, filter.algorithm the controller). The audio callback runs
// Engine<float>::process (anc_live); this thread is the only producer of
// control messages (keyboard, warm-up) and the only consumer of telemetry
// (engine records and callback records). It shows a status line, writes the
// CSV, and on SIGINT / the end of --duration stops the stream and prints a
// summary.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/audio/audio_stream.hpp"
#include "commands.hpp"
#include "engine_processor.hpp"
#include "live_common.hpp"
#include "live_config.hpp"
#include "live_report.hpp"
#include "live_supervisor.hpp"
#include "raw_terminal.hpp"
#include "stream_watch.hpp"

namespace anc::cli {
namespace {

struct LiveOptions {
  std::string config, device, telemetry, model, summary;
  double duration = 0.0;              // 0 = until Ctrl-C
  bool allow_delay_mismatch = false;  // a loop that differs from the model's: a warning, not an error
};

constexpr double kPi = 3.14159265358979323846;
constexpr double kStopSeconds = 2.0;                 // deadline on PortAudio's stop
constexpr double kPhaseMargin = 50.0 * kPi / 180.0;  // model phase error the step warning allows for

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A CSV field: empty when v is not finite (no measurement, or no reference).
std::string csv_number(double v, const char* fmt = "%.2f") {
  if (!std::isfinite(v)) return {};
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

struct NodeAccum {
  double e2 = 0.0;
  std::size_t blocks = 0;
  void add(double p) {
    e2 += p;
    ++blocks;
  }
  double mean() const { return blocks ? e2 / static_cast<double>(blocks) : 0.0; }
};

/// The configuration with the command line applied, and the loop delay the
/// model measured (bulk delay of ŝ, including the audio I/O): with NLMS, a
/// pure tone is stable only while μ/2 · D stays below π/2 minus the model's
/// phase error at the tone (live_supervisor.hpp).
struct LiveSetup {
  LiveConfig lc;
  std::size_t loop_delay = 0;
  double mu_bound = 1.0;
  std::optional<LoopFigures> model_loop;  // the loop the model was measured in (its file's header)
};

LiveSetup load_setup(const LiveOptions& o) {
  LiveSetup s;
  s.lc = load_live_config(o.config, o.model);
  if (!o.device.empty()) s.lc.live.device = o.device;
  EngineConfig& c = s.lc.run.engine;
  if (c.secondary_model.empty() && c.secondary_model_matrix.empty())
    throw std::runtime_error(o.config +
                             ": no secondary-path model: give --secondary-model FILE or [live] secondary_model_file "
                             "(measure one with `anc identify`)");
  c.telemetry_capacity = 1 << 15;
  c.measure_time = true;
  for (const auto& row : c.secondary_model) s.loop_delay = std::max(s.loop_delay, bulk_delay(row));
  // The coupled model: the loops the nodes close through their own paths ŝ_kk.
  for (std::size_t k = 0; k < c.nodes && !c.secondary_model_matrix.empty(); ++k)
    s.loop_delay = std::max(s.loop_delay, bulk_delay(c.secondary_model_matrix[k * c.nodes + k]));
  if (!s.lc.model_file.empty()) {
    std::ifstream in(s.lc.model_file);
    std::string head, line;
    for (int i = 0; i < 4 && std::getline(in, line); ++i) head += line + "\n";
    s.model_loop = read_model_header(head);
    if (!s.model_loop)
      std::fprintf(stderr,
                   "anc live: note: %s has no `anc identify` header; the loop delay is not checked against the "
                   "model's\n",
                   s.lc.model_file.c_str());
  }
  s.mu_bound = s.loop_delay ? 2.0 * (kPi / 2.0 - kPhaseMargin) / static_cast<double>(s.loop_delay) : 1.0;
  if (c.normalized && std::max(c.mu_fast, c.mu_slow) > s.mu_bound)
    std::fprintf(stderr,
                 "anc live: warning: mu %.3g is above %.3g, the NLMS step that a tone tolerates with a %.0f degree "
                 "model phase error at the loop delay of %zu samples (bulk delay of the model); it may diverge on "
                 "tonal noise (the supervisor then lowers it)\n",
                 std::max(c.mu_fast, c.mu_slow), s.mu_bound, kPhaseMargin * 180.0 / kPi, s.loop_delay);
  return s;
}

/// The device of [live] device and its rate ([audio] sample_rate, else the device's default).
struct DeviceChoice {
  int device = -1;
  double rate = 0.0;
  std::string name;
};

DeviceChoice choose_device(audio::AudioSystem& audio, const LiveConfig& lc, std::size_t n) {
  DeviceChoice d;
  d.device = audio.find_device(lc.live.device, static_cast<int>(2 * n), static_cast<int>(n));
  d.rate = lc.sample_rate;
  for (const auto& info : audio.devices())
    if (info.index == d.device) {
      d.name = info.name + " (" + info.host_api + ")";
      if (d.rate <= 0.0) d.rate = info.default_rate;
    }
  return d;
}

audio::StreamOptions stream_options(const LiveConfig& lc, const DeviceChoice& d, std::size_t n) {
  audio::StreamOptions so;
  so.device = d.device;
  so.sample_rate = d.rate;
  so.inputs = static_cast<int>(2 * n);
  so.outputs = static_cast<int>(n);
  so.frames_per_block = lc.live.frames_per_block;
  so.record_capacity = 1 << 14;
  return so;
}

/// One `anc live` run. The phases share this state: set-up (construction),
/// start, the control loop (one step per 10 ms: drain the records, end the
/// warm-up, supervise, telemetry row, status line, keys), stop, summary.
/// Only this thread touches it; the audio callback talks to it through the
/// engine's queues and the stream's records.
class LiveSession {
 public:
  explicit LiveSession(const LiveOptions& o)
      : o_(o),
        setup_(load_setup(o)),
        lc_(setup_.lc),
        c_(lc_.run.engine),
        n_(c_.nodes),
        engine_(c_),
        audio_(lc_.live.client_name),
        dev_(choose_device(audio_, lc_, n_)),
        processor_(engine_),
        stream_(audio_, stream_options(lc_, dev_, n_), processor_),
        supervisor_(lc_.live.supervisor, n_, c_.mu_fast, c_.mu_slow, c_.normalized ? setup_.mu_bound : 0.0),
        ref_(n_),
        status_acc_(n_),
        csv_acc_(n_),
        ever_sound_(n_, 0),
        last_sound_(n_, 0.0),
        weight_norm_(n_, 0.f),
        resets_(n_, 0),
        warmup_(lc_.live.warmup_seconds > 0.0),
        warm_done_(!warmup_),
        next_status_(lc_.live.status_interval),
        next_csv_(lc_.live.telemetry_interval),
        mu1_(c_.mu_fast),
        mu2_(c_.mu_slow),
        on_at_(warmup_ ? lc_.live.warmup_seconds : 0.0) {
    csv_ << "time_s,node,residual_db,attenuation_db,weight_norm,watchdog_resets,callback_us_max,xruns\n";
    callback_us_.reserve(1 << 16);
  }

  /// Start, the control loop until --duration, a stop request or a failed
  /// stream, then stop; what the summary needs.
  LiveResult run() {
    if (warmup_) (void)engine_.control().try_push({ControlMessage::Kind::bypass_on, -1, 0.0});
    install_stop_signals();
    RawTerminal term;
    std::fprintf(stderr, "anc live: %zu nodes on device %d %s at %.0f Hz, %s%s\n", n_, dev_.device, dev_.name.c_str(),
                 dev_.rate, warmup_ ? "ANC off for the warm-up, then on" : "ANC on",
                 term.active() ? "; keys: f freeze/resume, r reset, +/- mu, b bypass, q quit" : "");
    stream_.start();
    StreamWatch watch(stream_);
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      drain_callbacks();
      if (!loop_checked_ && period_ && !check_loop()) break;
      const double t = now_s();
      drain_telemetry(t);
      if (!warm_done_ && t >= lc_.live.warmup_seconds) end_warmup(t);
      supervise(t);
      if (warm_done_ && t >= on_at_ + next_csv_) telemetry_row(t);
      if (warm_done_ && t >= on_at_ + next_status_) status_line(t);
      handle_key(term.key(), t);
      if (should_stop(t, watch)) break;
    }
    // A lost server: never call PortAudio's stop (it would wait for good).
    if (lost_) {
      stream_.abandon();
    } else if (!stream_.stop(kStopSeconds)) {
      stop_reason_ = "the audio stream did not stop within 2 s (JACK server gone?)";
      exit_code_ = 1;
    }
    if (tty_status_) std::fprintf(stderr, "\n");
    if (gave_up_ && !exit_code_) {
      stop_reason_ =
          "the adaptation diverged " + std::to_string(supervisor_.recoveries()) + " times and ANC was left off";
      exit_code_ = 1;
    }
    if (!exit_code_ && std::none_of(ever_sound_.begin(), ever_sound_.end(), [](char c) { return c != 0; })) {
      stop_reason_ = "the inputs never carried signal (is the plant running and connected?)";
      exit_code_ = 1;
    } else if (!exit_code_ && silent_events_) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "the inputs went silent at %.2f s (plant stopped or disconnected?)",
                    first_silent_);
      stop_reason_ = buf;
      exit_code_ = 1;
    }
    audio::CallbackRecord r;
    while (stream_.records().try_pop(r)) callback_us_.push_back(r.us);
    return result();
  }

  /// The --telemetry CSV.
  std::string csv() const { return csv_.str(); }

 private:
  double now_s() const { return dev_.rate > 0 ? static_cast<double>(frames_) / dev_.rate : 0.0; }
  bool has_ref(std::size_t k) const { return ref_[k].blocks > 0; }
  const char* nl() const { return tty_status_ ? "\n" : ""; }  // ends the status line first
  void push(ControlMessage m) {
    if (!engine_.control().try_push(m)) std::fprintf(stderr, "\nanc live: control queue full, key ignored\n");
  }

  void drain_callbacks() {
    audio::CallbackRecord r;
    while (stream_.records().try_pop(r)) {
      frames_ += r.frames;
      period_ = r.frames;
      callback_us_.push_back(r.us);
      cb_max_interval_ = std::max(cb_max_interval_, r.us);
    }
  }

  /// The engine's records: every block's mean e² per node. Silent blocks
  /// (below kSilentPower) and non-finite ones are no measurement: they make
  /// no reference, and the telemetry rows they fall in do not count.
  void drain_telemetry(double t) {
    TelemetryRecord tr;
    while (engine_.telemetry().try_pop(tr)) {
      if (tr.kind == TelemetryRecord::Kind::divergence) {
        ++divergences_;
        supervisor_.watchdog_reset(t);
        if (divergences_ <= 10)
          std::fprintf(stderr, "%sanc live: watchdog reset node %u at %.2f s (non-finite input or divergence)%s\n",
                       nl(), tr.node + 1, t, divergences_ == 10 ? "; further resets not shown" : "");
        continue;
      }
      if (tr.node >= n_) continue;
      const std::size_t k = tr.node;
      const double p = tr.error_power;
      const bool finite = std::isfinite(p);
      const bool sound = finite && p >= kSilentPower;
      if (!finite) ++nonfinite_inputs_;
      if (sound) {
        ever_sound_[k] = true;
        last_sound_[k] = t;
      }
      weight_norm_[k] = tr.weight_norm;
      resets_[k] = tr.resets;
      // The settled part of the warm-up is the ANC-off level.
      if (!warm_done_ && t >= lc_.live.warmup_seconds * 0.5 && sound) ref_[k].add(p);
      if (warm_done_) {
        if (sound) {
          status_acc_[k].add(p);
          csv_acc_[k].add(p);
        } else {
          row_void_ = true;
        }
        if (sound || !finite) supervisor_.add(k, p);  // a non-finite e² is a fault it acts on
      }
    }
    watch_silence(t);
  }

  /// A node whose inputs sounded and then stayed silent for 0.5 s: the plant
  /// stopped or was disconnected.
  void watch_silence(double t) {
    std::string nodes;
    for (std::size_t k = 0; k < n_; ++k)
      if (ever_sound_[k] && t - last_sound_[k] > 0.5) nodes.append(1, ' ').append(std::to_string(k + 1));
    if (!nodes.empty() && !silent_) {
      silent_ = true;
      ++silent_events_;
      if (first_silent_ < 0.0) first_silent_ = t - 0.5;
      std::fprintf(stderr, "%sanc live: inputs of node%s%s silent since %.2f s (plant stopped or disconnected?)\n",
                   nl(), nodes.find(' ', 1) == std::string::npos ? "" : "s", nodes.c_str(), t - 0.5);
    } else if (nodes.empty() && silent_) {
      std::fprintf(stderr, "%sanc live: inputs back at %.2f s\n", nl(), t);
      silent_ = false;
    }
  }

  std::vector<double> reference() const {
    std::vector<double> r(n_);
    for (std::size_t k = 0; k < n_; ++k) r[k] = ref_[k].mean();
    return r;
  }

  void end_warmup(double t) {
    warm_done_ = true;
    push({ControlMessage::Kind::bypass_off, -1, 0.0});
    std::fprintf(stderr, "%sanc live: warm-up done at %.2f s, ANC on\n", nl(), t);
    std::string missing;
    for (std::size_t k = 0; k < n_; ++k)
      if (!has_ref(k)) missing.append(1, ' ').append(std::to_string(k + 1));
    if (!missing.empty())
      std::fprintf(stderr,
                   "%sanc live: warning: no ANC-off reference for node%s%s: the error inputs were silent in the "
                   "second half of the warm-up (plant not connected yet?); no attenuation is reported for %s\n",
                   nl(), missing.find(' ', 1) == std::string::npos ? "" : "s", missing.c_str(),
                   missing.find(' ', 1) == std::string::npos ? "it" : "them");
    supervisor_.start(t, reference());
  }

  void supervise(double t) {
    switch (supervisor_.poll(t)) {
      case LiveSupervisor::Action::none:
        break;
      case LiveSupervisor::Action::stop_and_reset: {
        push({ControlMessage::Kind::bypass_on, -1, 0.0});
        push({ControlMessage::Kind::reset, -1, 0.0});
        char excess[64] = "not finite";
        if (std::isfinite(supervisor_.excess_db()))
          std::snprintf(excess, sizeof excess, "%+.1f dB over ANC off", supervisor_.excess_db());
        std::fprintf(stderr,
                     "%sanc live: adaptation diverged at %.2f s (node %d residual %s): ANC off, all nodes reset%s\n",
                     nl(), t, supervisor_.diverged_node() + 1, excess,
                     supervisor_.recoveries() <= lc_.live.supervisor.max_recoveries ? ", steps lowered" : "");
        break;
      }
      case LiveSupervisor::Action::resume:
        mu1_ = supervisor_.mu_fast();
        mu2_ = supervisor_.mu_slow();
        push({ControlMessage::Kind::set_mu_fast, -1, mu1_});
        push({ControlMessage::Kind::set_mu_slow, -1, mu2_});
        if (!bypass_) push({ControlMessage::Kind::bypass_off, -1, 0.0});
        std::fprintf(stderr, "%sanc live: ANC on again at %.2f s with mu_fast %.4g, mu_slow %.4g (recovery %zu)\n",
                     nl(), t, mu1_, mu2_, supervisor_.recoveries());
        break;
      case LiveSupervisor::Action::give_up:
        gave_up_ = true;
        std::fprintf(stderr, "%sanc live: adaptation diverged %zu times; ANC stays off\n", nl(),
                     supervisor_.recoveries());
        break;
    }
  }

  /// One CSV row per node, and the node means kept for the summary.
  void telemetry_row(double t) {
    std::vector<double> row(n_);
    const std::uint64_t xruns_now = stream_.xruns();  // one reading for the CSV and the summary
    for (std::size_t k = 0; k < n_; ++k) {
      row[k] = csv_acc_[k].mean();
      const bool measured = csv_acc_[k].blocks > 0;
      char line[256];
      std::snprintf(line, sizeof line, "%.3f,%zu,%s,%s,%s,%u,%.1f,%llu\n", t, k + 1,
                    csv_number(measured ? power_db(row[k]) : kNaN).c_str(),
                    csv_number(measured && has_ref(k) ? power_db(row[k]) - power_db(ref_[k].mean()) : kNaN).c_str(),
                    csv_number(weight_norm_[k], "%.5g").c_str(), resets_[k], static_cast<double>(cb_max_interval_),
                    static_cast<unsigned long long>(xruns_now));
      csv_ << line;
      csv_acc_[k] = {};
    }
    history_.push_back(std::move(row));
    history_t_.push_back(t);
    history_xruns_.push_back(xruns_now);
    history_void_.push_back(row_void_ ? 1 : 0);
    std::uint64_t resets = 0;
    for (std::size_t k = 0; k < n_; ++k) resets += resets_[k];
    history_resets_.push_back(resets);
    row_void_ = false;
    cb_max_interval_ = 0.f;
    next_csv_ += lc_.live.telemetry_interval;
  }

  /// The attenuation per node and in total since the last status line: in
  /// place on a terminal, every 5 s otherwise.
  void status_line(double t) {
    std::string s;
    char buf[96];
    double num = 0, den = 0;
    bool known = true;
    for (std::size_t k = 0; k < n_; ++k) {
      if (has_ref(k) && status_acc_[k].blocks) {
        std::snprintf(buf, sizeof buf, " %.1f", power_db(status_acc_[k].mean()) - power_db(ref_[k].mean()));
        num += status_acc_[k].mean();
        den += ref_[k].mean();
      } else {
        std::snprintf(buf, sizeof buf, " --");
        known = false;
      }
      s += buf;
      status_acc_[k] = {};
    }
    const double last_us = callback_us_.empty() ? 0.0 : static_cast<double>(callback_us_.back());
    char total[32] = "--";
    if (known) std::snprintf(total, sizeof total, "%.1f", power_db(num) - power_db(den));
    std::snprintf(buf, sizeof buf, " | total %s dB | cb %.0f us | xruns %llu%s%s", total, last_us,
                  static_cast<unsigned long long>(stream_.xruns()), frozen_ ? " | frozen" : "",
                  bypass_ ? " | bypass" : "");
    if (tty_status_) {
      std::fprintf(stderr, "\r%6.1f s att dB:%s%s   ", t, s.c_str(), buf);
    } else if (static_cast<long>(t) % 5 == 0 && t - std::floor(t) < lc_.live.status_interval) {
      std::fprintf(stderr, "%6.1f s att dB:%s%s\n", t, s.c_str(), buf);
    }
    next_status_ += lc_.live.status_interval;
  }

  void handle_key(int key, double t) {
    switch (key) {
      case 'f':
        frozen_ = !frozen_;
        push({frozen_ ? ControlMessage::Kind::freeze : ControlMessage::Kind::resume, -1, 0.0});
        break;
      case 'r':
        push({ControlMessage::Kind::reset, -1, 0.0});
        supervisor_.restart_window(t);
        break;
      case '+':
      case '=':
      case '-': {
        const double f = key == '-' ? 1.0 / lc_.live.mu_step : lc_.live.mu_step;
        mu1_ *= f;
        mu2_ *= f;
        push({ControlMessage::Kind::set_mu_fast, -1, mu1_});
        push({ControlMessage::Kind::set_mu_slow, -1, mu2_});
        supervisor_.set_mu(mu1_, mu2_);
        std::fprintf(stderr, "%sanc live: mu_fast %.4g, mu_slow %.4g\n", nl(), mu1_, mu2_);
        break;
      }
      case 'b':
        bypass_ = !bypass_;
        push({bypass_ ? ControlMessage::Kind::bypass_on : ControlMessage::Kind::bypass_off, -1, 0.0});
        break;
      case 'q':
        g_stop_requested.store(true);
        break;
      default:
        break;
    }
  }

  /// A stop request, the end of --duration, or a stream that stopped or
  /// stalled (exit status 1).
  bool should_stop(double t, StreamWatch& watch) {
    if (g_stop_requested.load()) {
      stop_reason_ = "stopped by the user";
      return true;
    }
    if (o_.duration > 0.0 && t >= o_.duration) return true;
    if (std::string lost = watch.lost(); !lost.empty()) {
      stop_reason_ = std::move(lost);
      exit_code_ = 1;
      lost_ = true;
      return true;
    }
    return false;
  }

  /// The loop the stream runs against the loop the model was measured in
  /// (rate and frames per callback: the period sets the loop delay the model
  /// holds): false, with the
  /// reason, on a mismatch unless --allow-delay-mismatch (then a warning).
  /// Runs once, at the first callback, during the warm-up (ANC off).
  bool check_loop() {
    loop_checked_ = true;
    if (!setup_.model_loop) return true;
    const LoopFigures& m = *setup_.model_loop;
    const LoopFigures now{dev_.rate, static_cast<std::uint32_t>(period_), stream_latency_frames(stream_)};
    // PortAudio's latency figure differs between JACK's synchronous and
    // asynchronous modes for the same loop: shown, not compared.
    if (m.frames == now.frames && std::abs(m.rate - now.rate) <= 0.5) return true;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "the audio loop differs from the one the model was measured in (its loop delay of %zu samples no "
                  "longer holds): model %.0f Hz, %u frames per callback, stream latency %u frames; now %.0f Hz, %u "
                  "frames per callback, stream latency %u frames",
                  setup_.loop_delay, m.rate, m.frames, m.latency, now.rate, now.frames, now.latency);
    if (o_.allow_delay_mismatch) {
      std::fprintf(stderr, "%sanc live: warning: %s; running anyway (--allow-delay-mismatch)\n", nl(), buf);
      return true;
    }
    stop_reason_ = std::string(buf) + " (re-run `anc identify`, or give --allow-delay-mismatch)";
    exit_code_ = 1;
    return false;
  }

  /// The run's figures, moved out of the session (called once, at the end).
  LiveResult result() {
    LiveResult r;
    r.nodes = n_;
    r.rate = dev_.rate;
    r.period = period_;
    r.t_end = now_s();
    r.on_at = on_at_;
    r.row_s = lc_.live.telemetry_interval;
    r.history = std::move(history_);
    r.history_t = std::move(history_t_);
    r.history_xruns = std::move(history_xruns_);
    r.history_void = std::move(history_void_);
    r.history_resets = std::move(history_resets_);
    r.reference = reference();
    r.callback_us = std::move(callback_us_);
    r.xruns = stream_.xruns();
    r.dropped_records = stream_.dropped_records();
    r.nonfinite_outputs = processor_.nonfinite_outputs();
    r.output_limit = processor_.output_limit();
    r.limited_outputs = processor_.limited_outputs();
    for (std::size_t k = 0; k < n_; ++k) r.limited_outputs += engine_.limited_samples(k);
    r.silent_events = silent_events_;
    r.nonfinite_inputs = nonfinite_inputs_;
    r.divergences = divergences_;
    for (std::size_t k = 0; k < n_; ++k) r.watchdog_resets += engine_.watchdog_resets(k);
    r.recoveries = supervisor_.recoveries();
    r.gave_up = gave_up_;
    r.mu_fast = mu1_;
    r.mu_slow = mu2_;
    r.loop_delay = setup_.loop_delay;
    r.exit_code = exit_code_;
    r.stop_reason = stop_reason_;
    return r;
  }

  const LiveOptions& o_;
  LiveSetup setup_;
  LiveConfig& lc_;
  EngineConfig& c_;
  std::size_t n_;
  Engine<float> engine_;
  audio::AudioSystem audio_;
  DeviceChoice dev_;
  EngineProcessor processor_;
  audio::DuplexStream stream_;
  LiveSupervisor supervisor_;

  std::ostringstream csv_;
  std::vector<float> callback_us_;
  std::uint64_t frames_ = 0, period_ = 0, divergences_ = 0, silent_events_ = 0, nonfinite_inputs_ = 0;
  std::vector<NodeAccum> ref_, status_acc_, csv_acc_;
  std::vector<std::vector<double>> history_;  // per csv row: node means (for the final summary)
  std::vector<double> history_t_;
  std::vector<std::uint64_t> history_xruns_;   // stream.xruns() when the row was taken
  std::vector<char> history_void_;             // a silent or non-finite block fell in the row
  std::vector<std::uint64_t> history_resets_;  // watchdog resets of all nodes so far, at the row
  std::vector<char> ever_sound_;               // per node: the inputs carried signal at some time
  std::vector<double> last_sound_;             // per node: audio time of the last sounding block
  double first_silent_ = -1.0;                 // when the inputs first went silent
  std::vector<float> weight_norm_;
  std::vector<std::uint32_t> resets_;
  float cb_max_interval_ = 0.f;
  bool loop_checked_ = false, lost_ = false;
  bool warmup_, warm_done_, frozen_ = false, bypass_ = false, silent_ = false, row_void_ = false, gave_up_ = false;
  bool tty_status_ = isatty(STDERR_FILENO) != 0;
  double next_status_, next_csv_;
  double mu1_, mu2_, on_at_;
  std::string stop_reason_ = "end of --duration";
  int exit_code_ = 0;
};

void run_live(const LiveOptions& o) {
  LiveSession session(o);
  LiveResult r = session.run();
  judge_live_result(r);
  print_live_summary(r);
  if (!o.telemetry.empty()) write_file_atomically(o.telemetry, session.csv());
  if (!o.summary.empty()) write_file_atomically(o.summary, live_summary_json(r));
  if (r.exit_code) throw std::runtime_error("anc live: " + r.stop_reason);
}

}  // namespace

void add_live(CLI::App& app) {
  auto o = std::make_shared<LiveOptions>();
  CLI::App* cmd = app.add_subcommand("live", "Run FxDMLMS live on an audio device (PortAudio duplex stream)");
  cmd->add_option("--config", o->config, "TOML configuration (see docs/live.md)")->required();
  cmd->add_option("--device", o->device, "device name, name substring or index (see `anc devices`)");
  cmd->add_option("--duration", o->duration, "seconds of audio to run (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--telemetry", o->telemetry, "CSV of per-node residual and attenuation over time");
  cmd->add_option("--secondary-model", o->model, "taps file of the secondary-path model (from `anc identify`)");
  cmd->add_option("--summary", o->summary, "JSON summary (attenuation, callback times, xruns)");
  cmd->add_flag("--allow-delay-mismatch", o->allow_delay_mismatch,
                "run although the audio loop (rate, period, latency) differs from the model's (a warning)");
  cmd->callback([o] { run_live(*o); });
}

}  // namespace anc::cli
