// SPDX-License-Identifier: Apache-2.0
// Online secondary-path modelling in simulation (docs/online-modelling.md):
//
// path-change  The E3 scenario (§7) at a sample rate, whose simulated
//              secondary paths change at change_at seconds to
//              gain × (extra_delay zeros, then s). Four runs on the same
//              signals: `fixed` (the identified ŝ = s, no online
//              modelling), `online` (online modelling from ŝ = s), and two
//              noise-free references with the true model, `ideal_before`
//              (plant s throughout) and `ideal_after` (plant s_new
//              throughout, ŝ = s_new), against which the cost of the
//              auxiliary noise is measured.
// tonal        The tonal loopback offline: anc::Room (the plant of
//              `anc plant`, tools/live/plant_tonal.toml) in a loop with a
//              live-mode engine that hears each block one block late, as
//              over JACK, with online modelling from ŝ = 0.
//
// Analysis code, not the audio path: allocates and may throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/sim/experiment.hpp"
#include "anc/sim/room.hpp"
#include "anc/sim/scenario.hpp"

namespace anc::experiment {

/// The online model of the path-change experiment: eriksson, NLMS μ_s =
/// 0.004, the residual schedule at −3 dB up to an RMS of 0.3.
OnlineModelConfig path_change_online_model();

struct PathChangeOptions {
  AncScenarioOptions scenario = default_e3_scenario();
  /// Bulk delay in front of the primary path P: keeps control causal once
  /// the secondary path has grown by extra_delay (E3's P starts at tap 0).
  std::size_t primary_delay = 4;
  double sample_rate = 8000.0;
  double duration = 10.0, change_at = 5.0;  // s
  std::size_t extra_delay = 3;
  double gain = 0.7;
  std::size_t block = 64;
  double window = 0.1;  // s per curve point
  /// The watchdog's output limit (the signals have unit variance): a
  /// diverging controller is reset before its residual swamps the model.
  double output_limit = 10.0;
  OnlineModelConfig online = path_change_online_model();
};

/// Per window (window_frames samples, the last one may be shorter), means
/// over nodes and trials.
struct PathChangeResult {
  PathChangeOptions options;
  std::vector<std::vector<double>> secondary_before, secondary_after;  // per node
  std::size_t window_frames = 0;
  std::vector<double> time;     // s, the window's end
  std::vector<double> primary;  // (1/N) Σ_k d_k²
  // (1/N) Σ_k e_k² of each run.
  std::vector<double> fixed, online, ideal_before, ideal_after;
  /// (1/N) Σ_k ‖s_k(t) − ŝ_k‖² / ‖s_k(t)‖² at the window's end (linear), the
  /// online run; s_k(t) the plant then. For `fixed` the same with its ŝ.
  std::vector<double> model_error, fixed_model_error;
  std::vector<double> noise_rms;                      // the online run's auxiliary-noise RMS (mean over nodes)
  std::uint64_t fixed_resets = 0, online_resets = 0;  // watchdog resets, summed over trials and nodes
  std::size_t trials = 0;
  /// 10 log10(Σ e² / Σ d²) over windows whose end lies in (t0, t1].
  double attenuation_db(const std::vector<double>& run, double t0, double t1) const;
};

PathChangeResult run_path_change(const PathChangeOptions& options, const RunOptions& run);

/// The figures of merit of must-show 1, from a result.
struct PathChangeSummary {
  double before_db = 0.0;           // A of `online` over the second before the change
  double fixed_before_db = 0.0;     // A of `fixed` there
  double fixed_after_db = 0.0;      // A of `fixed` over the last second
  double online_after_db = 0.0;     // A of `online` over the last second
  double online_at_3s_db = 0.0;     // A of `online` over [change + 2.5, change + 3] s
  double recovery_s = 0.0;          // first window end after the change whose A is within 3 dB of before_db
  double model_error_end_db = 0.0;  // 10 log10 model_error at the end
  double cost_before_db = 0.0;      // A(online) − A(ideal_before), the second before the change
  double cost_after_db = 0.0;       // A(online) − A(ideal_after), the last second
  std::uint64_t fixed_resets = 0, online_resets = 0;
};
PathChangeSummary summarize(const PathChangeResult& r);

struct TonalFromZeroOptions {
  RoomConfig room;          // default: tools/live/plant_tonal.toml
  std::size_t block = 64;   // the JACK period: the plant hears y one block late
  double duration = 8.0;    // s
  double window = 0.25;     // s per curve point
  EngineConfig controller;  // default: tools/live/live.toml's controller
  std::size_t model_taps = 96;
};
TonalFromZeroOptions default_tonal_from_zero();

struct TonalFromZeroResult {
  std::vector<double> time, primary, residual;  // per window, mean over nodes
  std::vector<double> model_error;              // vs the loop's true response (linear)
  std::vector<std::vector<double>> loop_path;   // per node: one block of delay, then the room's s_k
  std::uint64_t resets = 0;
  double attenuation_db(double t0, double t1) const;
};
TonalFromZeroResult run_tonal_from_zero(const TonalFromZeroOptions& options);

}  // namespace anc::experiment
