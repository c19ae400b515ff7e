// `anc live`: FxDMLMS with measured error on a PortAudio duplex stream.
//
// Inputs x_1…x_N, e_1…e_N; outputs y_1…y_N. The audio callback runs
// Engine<float>::process (anc_live); this thread is the only producer of
// control messages (keyboard, warm-up) and the only consumer of telemetry
// (engine records and callback records). It shows a status line, writes the
// CSV, and on SIGINT / the end of --duration stops the stream and prints a
// summary.
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/platform/audio_stream.hpp"
#include "commands.hpp"
#include "json_report.hpp"
#include "live_common.hpp"
#include "live_config.hpp"
#include "live_supervisor.hpp"

namespace anc::cli {
namespace {

struct LiveOptions {
  std::string config, device, telemetry, model, summary;
  double duration = 0.0;  // 0 = until Ctrl-C
};

/// Raw (non-canonical, no echo) terminal input for single-key control,
/// restored on destruction.
class RawTerminal {
 public:
  RawTerminal() {
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  bool active() const { return active_; }
  int key() const {
    if (!active_) return -1;
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (poll(&p, 1, 0) <= 0) return -1;
    unsigned char c = 0;
    return read(STDIN_FILENO, &c, 1) == 1 ? c : -1;
  }

 private:
  termios saved_{};
  bool active_ = false;
};

constexpr double kPi = 3.14159265358979323846;
constexpr double kPhaseMargin = 50.0 * kPi / 180.0;  // model phase error the step warning allows for

struct NodeAccum {
  double e2 = 0.0;
  std::size_t blocks = 0;
  void add(double p) {
    e2 += p;
    ++blocks;
  }
  double mean() const { return blocks ? e2 / static_cast<double>(blocks) : 0.0; }
};

void run_live(const LiveOptions& o) {
  LiveConfig lc = load_live_config(o.config, o.model);
  if (!o.device.empty()) lc.live.device = o.device;
  EngineConfig& c = lc.run.engine;
  if (c.secondary_model.empty())
    throw std::runtime_error(o.config +
                             ": no secondary-path model: give --secondary-model FILE or [live] secondary_model_file "
                             "(measure one with `anc identify`)");
  c.telemetry_capacity = 1 << 15;
  c.measure_time = true;
  const std::size_t n = c.nodes;
  // The loop delay the model measured (bulk delay of ŝ, including the audio
  // I/O): with NLMS, a pure tone is stable only while μ/2 · D stays below
  // π/2 minus the model's phase error at the tone (live_supervisor.hpp).
  std::size_t loop_delay = 0;
  for (const auto& row : c.secondary_model) loop_delay = std::max(loop_delay, bulk_delay(row));
  const double mu_bound = loop_delay ? 2.0 * (kPi / 2.0 - kPhaseMargin) / static_cast<double>(loop_delay) : 1.0;
  if (c.normalized && std::max(c.mu_fast, c.mu_slow) > mu_bound)
    std::fprintf(stderr,
                 "anc live: warning: mu %.3g is above %.3g, the NLMS step that a tone tolerates with a %.0f degree "
                 "model phase error at the loop delay of %zu samples (bulk delay of the model); it may diverge on "
                 "tonal noise (the supervisor then lowers it)\n",
                 std::max(c.mu_fast, c.mu_slow), mu_bound, kPhaseMargin * 180.0 / kPi, loop_delay);
  Engine<float> engine(c);

  platform::AudioSystem audio(lc.live.client_name);
  const int inputs = static_cast<int>(2 * n), outputs = static_cast<int>(n);
  const int device = audio.find_device(lc.live.device, inputs, outputs);
  double rate = lc.sample_rate;
  std::string device_name;
  for (const auto& d : audio.devices())
    if (d.index == device) {
      device_name = d.name + " (" + d.host_api + ")";
      if (rate <= 0.0) rate = d.default_rate;
    }
  platform::EngineProcessor processor(engine);
  platform::StreamOptions so;
  so.device = device;
  so.sample_rate = rate;
  so.inputs = inputs;
  so.outputs = outputs;
  so.frames_per_block = lc.live.frames_per_block;
  so.record_capacity = 1 << 14;
  platform::DuplexStream stream(audio, so, processor);

  std::ostringstream csv;
  csv << "time_s,node,residual_db,attenuation_db,weight_norm,watchdog_resets,callback_us_max,xruns\n";

  const bool warmup = lc.live.warmup_seconds > 0.0;
  if (warmup) (void)engine.control().try_push({ControlMessage::Kind::bypass_on, -1, 0.0});
  install_stop_signals();
  RawTerminal term;
  const bool tty_status = isatty(STDERR_FILENO);
  std::fprintf(stderr, "anc live: %zu nodes on device %d %s at %.0f Hz, %s%s\n", n, device, device_name.c_str(), rate,
               warmup ? "ANC off for the warm-up, then on" : "ANC on",
               term.active() ? "; keys: f freeze/resume, r reset, +/- mu, b bypass, q quit" : "");

  stream.start();
  const auto wall0 = std::chrono::steady_clock::now();

  std::vector<float> callback_us;
  callback_us.reserve(1 << 16);
  std::uint64_t frames = 0, period = 0, divergences = 0, silent_events = 0;
  std::vector<NodeAccum> ref(n), status_acc(n), csv_acc(n);
  std::vector<std::vector<double>> history;  // per csv row: node means (for the final summary)
  std::vector<double> history_t;
  std::vector<std::uint64_t> history_xruns;  // stream.xruns() when the row was taken
  std::vector<float> weight_norm(n, 0.f);
  std::vector<std::uint32_t> resets(n, 0);
  float cb_max_interval = 0.f;
  bool warm_done = !warmup, frozen = false, bypass = false, silent = false, ever_sound = false;
  double silent_since = 0.0, next_status = lc.live.status_interval, next_csv = lc.live.telemetry_interval;
  double mu1 = c.mu_fast, mu2 = c.mu_slow, on_at = warmup ? lc.live.warmup_seconds : 0.0;
  std::string stop_reason = "end of --duration";
  int exit_code = 0;
  LiveSupervisor supervisor(lc.live.supervisor, n, c.mu_fast, c.mu_slow, c.normalized ? mu_bound : 0.0);
  bool gave_up = false;

  const auto now_s = [&] { return rate > 0 ? static_cast<double>(frames) / rate : 0.0; };
  const auto push = [&](ControlMessage m) {
    if (!engine.control().try_push(m)) std::fprintf(stderr, "\nanc live: control queue full, key ignored\n");
  };

  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    platform::CallbackRecord r;
    while (stream.records().try_pop(r)) {
      frames += r.frames;
      period = r.frames;
      callback_us.push_back(r.us);
      cb_max_interval = std::max(cb_max_interval, r.us);
    }
    const double t = now_s();
    TelemetryRecord tr;
    bool all_zero = true, any = false;
    while (engine.telemetry().try_pop(tr)) {
      if (tr.kind == TelemetryRecord::Kind::divergence) {
        ++divergences;
        supervisor.watchdog_reset(t);
        if (divergences <= 10)
          std::fprintf(stderr, "%sanc live: watchdog reset node %u at %.2f s (non-finite input or divergence)%s\n",
                       tty_status ? "\n" : "", tr.node + 1, t, divergences == 10 ? "; further resets not shown" : "");
        continue;
      }
      if (tr.node >= n) continue;
      any = true;
      const double p = tr.error_power;
      if (p != 0.0) all_zero = false;
      weight_norm[tr.node] = tr.weight_norm;
      resets[tr.node] = tr.resets;
      // The settled part of the warm-up; blocks of digital silence (inputs not
      // connected yet) are not the ANC-off level.
      if (!warm_done && t >= lc.live.warmup_seconds * 0.5 && p > 0.0) ref[tr.node].add(p);
      if (warm_done) {
        status_acc[tr.node].add(p);
        csv_acc[tr.node].add(p);
        supervisor.add(tr.node, p);
      }
    }
    if (any) {
      if (!all_zero) ever_sound = true;
      if (all_zero && ever_sound && !silent) {
        if (silent_since == 0.0) silent_since = t;
        if (t - silent_since > 0.5) {
          silent = true;
          ++silent_events;
          std::fprintf(stderr, "%sanc live: inputs silent since %.2f s (plant stopped or disconnected?)\n",
                       tty_status ? "\n" : "", silent_since);
        }
      } else if (!all_zero) {
        if (silent) std::fprintf(stderr, "%sanc live: inputs back at %.2f s\n", tty_status ? "\n" : "", t);
        silent = false;
        silent_since = 0.0;
      }
    }
    if (!warm_done && t >= lc.live.warmup_seconds) {
      warm_done = true;
      push({ControlMessage::Kind::bypass_off, -1, 0.0});
      std::fprintf(stderr, "%sanc live: warm-up done at %.2f s, ANC on\n", tty_status ? "\n" : "", t);
      std::vector<double> reference(n);
      for (std::size_t k = 0; k < n; ++k) reference[k] = ref[k].mean();
      supervisor.start(t, reference);
    }
    const auto ref_mean = [&](std::size_t k) { return ref[k].mean() > 0 ? ref[k].mean() : 1.0; };

    switch (supervisor.poll(t)) {
      case LiveSupervisor::Action::none: break;
      case LiveSupervisor::Action::stop_and_reset:
        push({ControlMessage::Kind::bypass_on, -1, 0.0});
        push({ControlMessage::Kind::reset, -1, 0.0});
        std::fprintf(stderr,
                     "%sanc live: adaptation diverged at %.2f s (node %d residual %+.1f dB over ANC off): ANC off, "
                     "all nodes reset%s\n",
                     tty_status ? "\n" : "", t, supervisor.diverged_node() + 1, supervisor.excess_db(),
                     supervisor.recoveries() <= lc.live.supervisor.max_recoveries ? ", steps lowered" : "");
        break;
      case LiveSupervisor::Action::resume:
        mu1 = supervisor.mu_fast();
        mu2 = supervisor.mu_slow();
        push({ControlMessage::Kind::set_mu_fast, -1, mu1});
        push({ControlMessage::Kind::set_mu_slow, -1, mu2});
        if (!bypass) push({ControlMessage::Kind::bypass_off, -1, 0.0});
        std::fprintf(stderr, "%sanc live: ANC on again at %.2f s with mu_fast %.4g, mu_slow %.4g (recovery %zu)\n",
                     tty_status ? "\n" : "", t, mu1, mu2, supervisor.recoveries());
        break;
      case LiveSupervisor::Action::give_up:
        gave_up = true;
        std::fprintf(stderr, "%sanc live: adaptation diverged %zu times; ANC stays off\n", tty_status ? "\n" : "",
                     supervisor.recoveries());
        break;
    }

    if (warm_done && t >= on_at + next_csv) {
      std::vector<double> row(n);
      const std::uint64_t xruns_now = stream.xruns();  // one reading for the CSV and the summary
      for (std::size_t k = 0; k < n; ++k) {
        row[k] = csv_acc[k].mean();
        char line[256];
        std::snprintf(line, sizeof line, "%.3f,%zu,%.2f,%.2f,%.5g,%u,%.1f,%llu\n", t, k + 1, power_db(row[k]),
                      power_db(row[k]) - power_db(ref_mean(k)), static_cast<double>(weight_norm[k]), resets[k],
                      static_cast<double>(cb_max_interval), static_cast<unsigned long long>(xruns_now));
        csv << line;
        csv_acc[k] = {};
      }
      history.push_back(std::move(row));
      history_t.push_back(t);
      history_xruns.push_back(xruns_now);
      cb_max_interval = 0.f;
      next_csv += lc.live.telemetry_interval;
    }
    if (warm_done && t >= on_at + next_status) {
      std::string s;
      char buf[96];
      double num = 0, den = 0;
      for (std::size_t k = 0; k < n; ++k) {
        std::snprintf(buf, sizeof buf, " %.1f", power_db(status_acc[k].mean()) - power_db(ref_mean(k)));
        s += buf;
        num += status_acc[k].mean();
        den += ref_mean(k);
        status_acc[k] = {};
      }
      const double last_us = callback_us.empty() ? 0.0 : static_cast<double>(callback_us.back());
      std::snprintf(buf, sizeof buf, " | total %.1f dB | cb %.0f us | xruns %llu%s%s", power_db(num) - power_db(den),
                    last_us, static_cast<unsigned long long>(stream.xruns()), frozen ? " | frozen" : "",
                    bypass ? " | bypass" : "");
      if (tty_status) {
        std::fprintf(stderr, "\r%6.1f s att dB:%s%s   ", t, s.c_str(), buf);
      } else if (static_cast<long>(t) % 5 == 0 && t - std::floor(t) < lc.live.status_interval) {
        std::fprintf(stderr, "%6.1f s att dB:%s%s\n", t, s.c_str(), buf);
      }
      next_status += lc.live.status_interval;
    }

    const int last_key = term.key();
    switch (last_key) {
      case 'f':
        frozen = !frozen;
        push({frozen ? ControlMessage::Kind::freeze : ControlMessage::Kind::resume, -1, 0.0});
        break;
      case 'r':
        push({ControlMessage::Kind::reset, -1, 0.0});
        supervisor.restart_window(t);
        break;
      case '+':
      case '=':
      case '-': {
        const double f = last_key == '-' ? 1.0 / lc.live.mu_step : lc.live.mu_step;
        mu1 *= f;
        mu2 *= f;
        push({ControlMessage::Kind::set_mu_fast, -1, mu1});
        push({ControlMessage::Kind::set_mu_slow, -1, mu2});
        supervisor.set_mu(mu1, mu2);
        std::fprintf(stderr, "%sanc live: mu_fast %.4g, mu_slow %.4g\n", tty_status ? "\n" : "", mu1, mu2);
        break;
      }
      case 'b':
        bypass = !bypass;
        push({bypass ? ControlMessage::Kind::bypass_on : ControlMessage::Kind::bypass_off, -1, 0.0});
        break;
      case 'q': g_stop_requested.store(true); break;
      default: break;
    }

    if (g_stop_requested.load()) {
      stop_reason = "stopped by the user";
      break;
    }
    if (o.duration > 0.0 && t >= o.duration) break;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!stream.active()) {
      stop_reason = "the audio stream stopped by itself (server gone?)";
      exit_code = 1;
      break;
    }
    if (wall > 2.0 && wall > t + 3.0) {
      stop_reason = "the audio stream stalled (no callbacks for 3 s)";
      exit_code = 1;
      break;
    }
  }
  stream.stop();
  if (tty_status) std::fprintf(stderr, "\n");
  if (gave_up && !exit_code) {
    stop_reason = "the adaptation diverged " + std::to_string(supervisor.recoveries()) + " times and ANC was left off";
    exit_code = 1;
  }
  platform::CallbackRecord r;
  while (stream.records().try_pop(r)) callback_us.push_back(r.us);

  // Summary over the last third of the ANC-on time: every row, and the rows
  // no xrun touched.
  const double t_end = now_s();
  const double tail_from = on_at + (t_end - on_at) * 2.0 / 3.0;
  std::vector<double> reference(n);
  for (std::size_t k = 0; k < n; ++k) reference[k] = ref[k].mean();
  const std::uint64_t xruns_end = stream.xruns();
  const LiveTail all = summarize_tail(history, history_t, history_xruns, xruns_end, reference, tail_from, false);
  const LiveTail clean = summarize_tail(history, history_t, history_xruns, xruns_end, reference, tail_from, true);
  const double row_s = lc.live.telemetry_interval;
  const double period_us = rate > 0 && period ? 1e6 * static_cast<double>(period) / rate : 0.0;
  const double p50 = percentile(callback_us, 0.5), p99 = percentile(callback_us, 0.99);
  double mx = 0.0;
  for (float v : callback_us) mx = std::max(mx, static_cast<double>(v));
  std::uint32_t total_resets = 0;
  for (std::size_t k = 0; k < n; ++k) total_resets += engine.watchdog_resets(k);

  std::printf("anc live: %s after %.2f s (%s), %zu nodes at %.0f Hz, period %llu frames (%.0f us)\n",
              exit_code ? "FAILED" : "done", t_end, stop_reason.c_str(), n, rate,
              static_cast<unsigned long long>(period), period_us);
  const auto print_tail = [&](const LiveTail& tl) {
    for (std::size_t k = 0; k < n; ++k) std::printf(" node %zu %.1f dB", k + 1, tl.att[k]);
    std::printf(" | total %.1f dB\n", tl.total);
  };
  std::printf("  attenuation vs ANC off (last third, from %.1f s):", tail_from);
  print_tail(all);
  if (clean.rows != all.rows) {
    std::printf("  without the %.1f s near xruns (%.1f s left):", static_cast<double>(all.rows - clean.rows) * row_s,
                static_cast<double>(clean.rows) * row_s);
    if (clean.rows) print_tail(clean); else std::printf(" none\n");
  }
  std::printf("  callback: p50 %.1f us, p99 %.1f us, max %.1f us = %.3f / %.3f / %.3f of the period; %zu callbacks\n",
              p50, p99, mx, period_us > 0 ? p50 / period_us : 0.0, period_us > 0 ? p99 / period_us : 0.0,
              period_us > 0 ? mx / period_us : 0.0, callback_us.size());
  std::printf("  xruns %llu, watchdog resets %u, non-finite outputs %llu, silent-input events %llu, dropped records %llu\n",
              static_cast<unsigned long long>(stream.xruns()), total_resets,
              static_cast<unsigned long long>(processor.nonfinite_outputs()),
              static_cast<unsigned long long>(silent_events), static_cast<unsigned long long>(stream.dropped_records()));
  std::printf("  divergence recoveries %zu%s; steps at the end: mu_fast %.4g, mu_slow %.4g (loop delay %zu samples)\n",
              supervisor.recoveries(), gave_up ? " (then ANC left off)" : "", mu1, mu2, loop_delay);

  if (!o.telemetry.empty()) write_file_atomically(o.telemetry, csv.str());
  if (!o.summary.empty()) {
    Json js;
    js["schema"] = kReportSchema;
    js["ok"] = exit_code == 0;
    js["seconds"] = json_number(t_end);
    js["sample_rate"] = json_number(rate);
    js["nodes"] = n;
    js["period"] = period;
    js["period_us"] = json_number(period_us);
    js["attenuation_db"] = json_array(all.att);
    js["total_attenuation_db"] = json_number(all.total);
    js["tail_seconds_all"] = json_number(static_cast<double>(all.rows) * row_s);
    js["attenuation_xrun_free_db"] = clean.rows ? json_array(clean.att) : Json(nullptr);
    js["total_attenuation_xrun_free_db"] = clean.rows ? json_number(clean.total, "%f") : Json(nullptr);
    js["tail_seconds_xrun_free"] = json_number(static_cast<double>(clean.rows) * row_s);
    js["callback_us"] = {{"p50", json_number(p50)},
                         {"p99", json_number(p99)},
                         {"max", json_number(mx)},
                         {"count", callback_us.size()}};
    js["xruns"] = stream.xruns();
    js["watchdog_resets"] = total_resets;
    js["nonfinite_outputs"] = processor.nonfinite_outputs();
    js["silent_events"] = silent_events;
    js["divergence_records"] = divergences;
    js["recoveries"] = supervisor.recoveries();
    js["supervisor_gave_up"] = gave_up;
    js["mu_fast"] = json_number(mu1);
    js["mu_slow"] = json_number(mu2);
    js["loop_delay"] = loop_delay;
    write_file_atomically(o.summary, json_text(js));
  }
  if (exit_code) throw std::runtime_error("anc live: " + stop_reason);
}

}  // namespace

void add_live(CLI::App& app) {
  auto o = std::make_shared<LiveOptions>();
  CLI::App* cmd = app.add_subcommand("live", "Run FxDMLMS live on an audio device (PortAudio duplex stream)");
  cmd->add_option("--config", o->config, "TOML configuration (see README.md, section Live)")->required();
  cmd->add_option("--device", o->device, "device name, name substring or index (see `anc devices`)");
  cmd->add_option("--duration", o->duration, "seconds of audio to run (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--telemetry", o->telemetry, "CSV of per-node residual and attenuation over time");
  cmd->add_option("--secondary-model", o->model, "taps file of the secondary-path model (from `anc identify`)");
  cmd->add_option("--summary", o->summary, "JSON summary (attenuation, callback times, xruns)");
  cmd->callback([o] { run_live(*o); });
}

}  // namespace anc::cli
