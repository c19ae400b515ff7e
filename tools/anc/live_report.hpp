// SPDX-License-Identifier: Apache-2.0
// The end of an `anc live` run: what the control loop kept (LiveResult) and
// the summary printed on stdout and written by --summary (JSON, the fields
// listed in tests/json_reports.py). The attenuation is taken over the last
// third of the ANC-on time, over every telemetry row and over the rows no
// xrun touched (summarize_tail); rows with silent or non-finite inputs never
// count, and a node without an ANC-off reference has no figure (null).
// Non-real-time code only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace anc::cli {

struct LiveResult {
  std::size_t nodes = 0;
  double rate = 0.0;                          // Hz
  std::uint64_t period = 0;                   // frames of the last callback
  double t_end = 0.0;                         // audio seconds at the end
  double on_at = 0.0;                         // audio seconds when ANC went on (after the warm-up)
  double row_s = 0.0;                         // seconds per telemetry row
  std::vector<std::vector<double>> history;   // per telemetry row: node mean e²
  std::vector<double> history_t;              // the row's time
  std::vector<std::uint64_t> history_xruns;   // the stream's xrun count at the row
  std::vector<char> history_void;             // a silent or non-finite block fell in the row (it never counts)
  std::vector<std::uint64_t> history_resets;  // the engine's watchdog resets (all nodes) so far, at the row
  std::vector<double> reference;              // ANC-off mean e² per node (0: none heard)
  std::vector<float> callback_us;             // every callback's duration
  std::uint64_t xruns = 0, dropped_records = 0, nonfinite_outputs = 0, silent_events = 0, divergences = 0;
  std::uint64_t nonfinite_inputs = 0;  // blocks whose mean e² was not finite
  double output_limit = 1.0;           // filter.output_limit (full scale)
  std::uint64_t limited_outputs = 0;   // loudspeaker samples clamped to it
  std::uint32_t watchdog_resets = 0;
  std::size_t recoveries = 0;
  bool gave_up = false;                 // the supervisor left ANC off
  double mu_fast = 0.0, mu_slow = 0.0;  // the steps at the end
  std::size_t loop_delay = 0;           // samples (bulk delay of the model)
  int exit_code = 0;
  std::string stop_reason;
};

/// The verdict on a run that ended without a fault: a node that ended louder
/// than with ANC off (its last-third figure above +1 dB), or an engine
/// watchdog that still reset nodes in the last third (a model or inputs the
/// engine cannot use: non-finite filtered reference or weights), fails it
/// (exit code 1, the stop reason says why).
void judge_live_result(LiveResult& r);
/// The summary lines on stdout.
void print_live_summary(const LiveResult& r);
/// The --summary document.
std::string live_summary_json(const LiveResult& r);

}  // namespace anc::cli
