// SPDX-License-Identifier: Apache-2.0
// `anc process`: offline ANC of a multichannel recording (SPEC §9).
//   anc process --config C.toml IN.wav OUT.wav [--anti-noise Y.wav]
//               [--format same|float|pcm16|pcm24] [--progress|--quiet] [--json S.json]
// Thin: the work is anc::io::process_offline; beside it, on a second reader
// of the input, the recording's Wiener floors (process_floors.hpp) for the
// summary, with a warning when the nodes need different controllers
// (--no-floors skips them). Exit status: 0 success, 1 bad
// input (nothing written), 3 completed but the watchdog reset a node
// (unstable settings) or non-finite samples were written as 0, 130
// interrupted (SIGINT; 128 + the signal for a second one).
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <future>
#include <memory>
#include <stdexcept>
#include <string>

#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"
#include "anc/io/stream_pipeline.hpp"
#include "cancel_signals.hpp"
#include "commands.hpp"
#include "process_floors.hpp"
#include "room_config.hpp"

namespace anc::cli {
namespace {

struct ProcessOptions {
  std::string config, input, output, anti_noise, json;
  std::string format = "same";
  bool progress = false, quiet = false, no_floors = false;
};

std::string clock_text(double s) {
  if (!(s >= 0.0) || s > 359999.0) return "--:--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  }
  return buf;
}

/// The stderr progress bar: redrawn in place on a terminal, one line a second
/// otherwise (logs).
class ProgressBar {
 public:
  explicit ProgressBar(bool tty) : tty_(tty) {}
  void update(const io::OfflineProgress& p) {
    if (!tty_ && (p.frames_done == 0 || (p.elapsed_s < next_line_s_ && p.frames_done < p.frames_total))) return;
    next_line_s_ = p.elapsed_s + 1.0;
    const double frac = p.frames_total ? static_cast<double>(p.frames_done) / static_cast<double>(p.frames_total) : 0.0;
    const double audio_s = static_cast<double>(p.frames_done) / p.sample_rate;
    const double rtf = p.elapsed_s > 0.0 ? audio_s / p.elapsed_s : 0.0;
    const double eta =
        rtf > 0.0
            ? (static_cast<double>(p.frames_total - std::min(p.frames_total, p.frames_done)) / p.sample_rate) / rtf
            : -1.0;
    constexpr int width = 30;
    const int fill = static_cast<int>(std::lround(frac * width));
    std::string bar(static_cast<std::size_t>(std::min(fill, width)), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "%s[%s] %5.1f%%  %llu/%llu frames  %.1fx real time  ETA %s%s", tty_ ? "\r" : "", bar.c_str(),
                 100.0 * frac, static_cast<unsigned long long>(p.frames_done),
                 static_cast<unsigned long long>(p.frames_total), rtf, clock_text(eta).c_str(), tty_ ? "  " : "\n");
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (drawn_ && tty_) std::fputc('\n', stderr);
  }

 private:
  bool tty_;
  bool drawn_ = false;
  double next_line_s_ = 0.0;
};

int run_process(const ProcessOptions& o) {
  io::RunConfig rc = io::load_config(o.config);
  resolve_room(rc);
  io::OfflineJob job;
  job.input = o.input;
  job.output = o.output;
  job.anti_noise = o.anti_noise;
  job.json = o.json;
  job.format = io::parse_sample_format(o.format);
  job.cancel = &g_cancel;

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  std::unique_ptr<ProgressBar> bar;
  if (!o.quiet && (o.progress || tty)) {
    bar = std::make_unique<ProgressBar>(tty);
    job.progress = [&bar](const io::OfflineProgress& p) { bar->update(p); };
  }

  // Ctrl-C (or SIGTERM, SIGHUP, SIGPIPE) stops the stream cleanly: the
  // temporary outputs are removed.
  install_cancel_signals();
  // The floors on their own reader, concurrently with the processing; told
  // to stop when the run ends early.
  std::atomic<bool> stop_floors{false};
  std::future<std::optional<io::FloorSummary>> floors;
  if (!o.no_floors) {
    floors =
        std::async(std::launch::async, [&rc, &o, &stop_floors] { return recording_floors(rc, o.input, stop_floors); });
    job.floors = [&floors] { return floors.get(); };
  }
  io::OfflineSummary s;
  try {
    s = io::process_offline(rc, job);
  } catch (const PipelineCancelled&) {
    stop_floors = true;
    if (bar) bar->finish();
    std::fprintf(stderr, "anc: interrupted; no output written\n");
    return 130;
  } catch (...) {
    stop_floors = true;
    if (bar) bar->finish();
    throw;
  }
  if (bar) bar->finish();

  if (!o.quiet) std::fputs(io::summary_table(s).c_str(), stdout);

  if (s.clipped())
    std::fprintf(stderr,
                 "anc: warning: %llu sample(s) beyond full scale were clipped in the integer output "
                 "(use --format float to keep them)\n",
                 static_cast<unsigned long long>(s.clipped()));
  if (s.clipped_input())
    std::fprintf(stderr,
                 "anc: warning: %llu input sample(s) beyond full scale were clipped converting to int16 for "
                 "filter.kernel = \"q15\" (scale the recording below 0 dBFS)\n",
                 static_cast<unsigned long long>(s.clipped_input()));
  if (s.nonfinite())
    std::fprintf(stderr,
                 "anc: warning: %llu non-finite output sample(s) were written as 0 (an engine fault: "
                 "please report it with the configuration)\n",
                 static_cast<unsigned long long>(s.nonfinite()));
  if (s.floors && s.floors->differ()) std::fprintf(stderr, "anc: warning: %s\n", s.floors->warning().c_str());
  if (s.limited())
    std::fprintf(stderr,
                 "anc: warning: %llu output sample(s) were clamped to filter.output_limit = %g (the residual or the "
                 "anti-noise reached the safe output limit)\n",
                 static_cast<unsigned long long>(s.limited()), s.output_limit);
  if (s.watchdog_resets()) {
    std::string nodes;
    for (std::size_t k = 0; k < s.node.size(); ++k)
      if (s.node[k].watchdog_resets) nodes += (nodes.empty() ? "" : ", ") + std::to_string(k + 1);
    std::fprintf(stderr,
                 "anc: warning: the watchdog reset node(s) %s %llu time(s) in total: unstable settings "
                 "(lower filter.mu_fast / filter.mu_slow, or set filter.normalized = true; an anti-noise that "
                 "must exceed filter.output_limit = %g trips it too)\n",
                 nodes.c_str(), static_cast<unsigned long long>(s.watchdog_resets()), s.output_limit);
    return 3;
  }
  return s.nonfinite() ? 3 : 0;
}

}  // namespace

void add_process(CLI::App& app) {
  auto o = std::make_shared<ProcessOptions>();
  CLI::App* sub =
      app.add_subcommand("process", "Offline ANC of a recording: x_1..x_N, d_1..d_N in, residual e_1..e_N out");
  sub->add_option("--config", o->config, "TOML configuration file")->required();
  sub->add_option("input", o->input, "Input sound file (x_1..x_N, then d_1..d_N unless paths.primary is set)")
      ->required();
  sub->add_option("output", o->output, "Output sound file: the residual e_1..e_N")->required();
  sub->add_option("--anti-noise", o->anti_noise, "Also write the controller output y_1..y_N to this file");
  sub->add_option("--format", o->format, "Output sample format")
      ->check(CLI::IsMember({"same", "float", "pcm16", "pcm24"}))
      ->capture_default_str();
  auto* prog = sub->add_flag("--progress", o->progress, "Show the progress bar even when stderr is not a terminal");
  auto* quiet = sub->add_flag("--quiet", o->quiet, "No progress bar and no summary table");
  prog->excludes(quiet);
  sub->add_option("--json", o->json, "Write the summary as JSON to this file");
  sub->add_flag("--no-floors", o->no_floors,
                "Skip the Wiener floors of the recording (per node and common solution, first 10^6 frames)");
  sub->callback([o] {
    const int rc = run_process(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace anc::cli
