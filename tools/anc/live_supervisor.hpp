// SPDX-License-Identifier: Apache-2.0
// The divergence supervisor of `anc live` (non-real-time: it runs on the
// control thread, fed from the telemetry queue, and acts only through the
// engine's control queue).
//
// Filtered-x LMS in a live loop is stable only while the step size is small
// enough for the loop delay D (the audio I/O period plus the acoustic delay)
// and the phase error of the secondary-path model: for a tone that carries a
// fraction f of the filtered reference's power, NLMS with step μ corrects the
// error at a rate g ≈ μf/2 per sample and stays stable while roughly
// g·D < π/2 − |phase error|. A run whose model is off by a few tens of degrees
// at the tone then diverges exponentially, and the engine's per-node watchdog
// cannot recover it: a reset node gets its neighbours' diverged weights back at
// the next combine, and the error microphone still hears the loud output for
// the loop delay.
//
// The supervisor watches every node's residual against its ANC-off level
// (the warm-up; if that was silent, the first window with signal). If any
// node's mean residual over a window of `window_seconds` exceeds that level
// by `divergence_db`, it bypasses the controller (ANC off),
// resets every node, waits `flush_seconds` for the loop to empty, lowers both
// steps by `backoff` (at once to the loop's delay-limited step if above it)
// and turns ANC on again. After `max_recoveries` it leaves
// ANC off and says so. Audio time (frames / rate) drives it, so the same
// telemetry gives the same decisions.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace anc::cli {

struct SupervisorSettings {
  bool enabled = true;
  double divergence_db = 6.0;      // residual above the ANC-off level that counts as divergence
  double window_seconds = 0.2;     // mean residual over this window
  double flush_seconds = 0.2;      // ANC off after the reset, before adapting again
  double backoff = 0.5;            // step-size factor per recovery, in (0, 1)
  std::size_t max_recoveries = 4;  // then ANC stays off
};

class LiveSupervisor {
 public:
  enum class Action {
    none,
    stop_and_reset,  // bypass on, reset all nodes (the steps were lowered: see mu_fast(), mu_slow())
    resume,          // set both steps to mu_fast() / mu_slow(), bypass off
    give_up,         // ANC stays off
  };
  enum class State { idle, running, flushing, gave_up };

  /// `mu_cap`: the step a recovery lowers to at most (the delay-limited NLMS
  /// step of the loop; 0 = none): a recovery sets μ = min(μ · backoff, mu_cap).
  LiveSupervisor(const SupervisorSettings& s, std::size_t nodes, double mu_fast, double mu_slow, double mu_cap = 0.0)
      : s_(s), ref_(nodes, 0.0), sum_(nodes, 0.0), count_(nodes, 0), mu1_(mu_fast), mu2_(mu_slow), cap_(mu_cap) {}

  /// ANC turned on at audio time t, with `reference` the ANC-off mean e² per node.
  void start(double t, const std::vector<double>& reference) {
    ref_ = reference;
    ref_.resize(sum_.size(), 0.0);
    state_ = s_.enabled ? State::running : State::idle;
    open_window(t);
  }
  /// The steps changed from outside (keys): later back-offs start from these.
  void set_mu(double mu_fast, double mu_slow) {
    mu1_ = mu_fast;
    mu2_ = mu_slow;
  }
  /// The controller was reset from outside (key): the residual restarts from the ANC-off level.
  void restart_window(double t) { open_window(t); }

  /// The engine's watchdog reset a node (non-finite input, exploding output):
  /// its re-convergence is not judged for one window. A watchdog that keeps
  /// firing (a diverged loop) gets this grace at most once per 5 windows.
  void watchdog_reset(double t) {
    if (state_ != State::running || t < grace_from_ + 5.0 * s_.window_seconds) return;
    grace_from_ = t;
    open_window(t + s_.window_seconds);
  }

  /// One telemetry block of node k (mean e² over the block). A non-finite
  /// one is a fault: the window counts as diverged.
  void add(std::size_t k, double power) {
    if (state_ != State::running || k >= sum_.size() || now_ < window_start_) return;
    if (!std::isfinite(power)) {
      sum_[k] = std::numeric_limits<double>::infinity();
      ++count_[k];
      return;
    }
    if (!(ref_[k] > 0.0) && power == 0.0) return;  // no reference yet: silence does not make one
    sum_[k] += power;
    ++count_[k];
  }

  /// Called regularly with the current audio time; at most one action per call.
  Action poll(double t) {
    now_ = t;
    switch (state_) {
      case State::idle:
      case State::gave_up:
        return Action::none;
      case State::flushing:
        if (t < until_) return Action::none;
        if (recoveries_ > s_.max_recoveries) {
          state_ = State::gave_up;
          return Action::give_up;
        }
        state_ = State::running;
        open_window(t);
        return Action::resume;
      case State::running:
        break;
    }
    if (t < window_start_ + s_.window_seconds) return Action::none;
    const double factor = std::pow(10.0, s_.divergence_db / 10.0);
    diverged_node_ = -1;
    for (std::size_t k = 0; k < sum_.size(); ++k) {
      if (!count_[k]) continue;
      const double mean = sum_[k] / static_cast<double>(count_[k]);
      if (std::isinf(mean)) {  // a non-finite residual
        diverged_node_ = static_cast<int>(k);
        excess_db_ = mean;
        break;
      }
      if (!(ref_[k] > 0.0)) {  // the warm-up heard nothing: the first window with signal is the reference
        if (mean > 0.0) ref_[k] = mean;
        continue;
      }
      if (mean > factor * ref_[k]) {
        diverged_node_ = static_cast<int>(k);
        excess_db_ = 10.0 * std::log10(mean / ref_[k]);
        break;
      }
    }
    if (diverged_node_ < 0) {
      open_window(t);
      return Action::none;
    }
    ++recoveries_;
    if (recoveries_ <= s_.max_recoveries) {
      mu1_ *= s_.backoff;
      mu2_ *= s_.backoff;
      if (cap_ > 0.0) {
        mu1_ = std::min(mu1_, cap_);
        mu2_ = std::min(mu2_, cap_);
      }
    }
    state_ = State::flushing;
    until_ = t + s_.flush_seconds;
    return Action::stop_and_reset;
  }

  State state() const { return state_; }
  std::size_t recoveries() const { return recoveries_; }
  double mu_fast() const { return mu1_; }
  double mu_slow() const { return mu2_; }
  int diverged_node() const { return diverged_node_; }  // of the last stop_and_reset
  double excess_db() const { return excess_db_; }       // its residual over the ANC-off level (inf: not finite)

 private:
  void open_window(double t) {
    window_start_ = t;
    for (std::size_t k = 0; k < sum_.size(); ++k) {
      sum_[k] = 0.0;
      count_[k] = 0;
    }
  }

  SupervisorSettings s_;
  std::vector<double> ref_, sum_;
  std::vector<std::uint64_t> count_;
  double mu1_, mu2_, cap_;
  State state_ = State::idle;
  double window_start_ = 0.0, until_ = 0.0, excess_db_ = 0.0, now_ = 0.0, grace_from_ = -1e300;
  std::size_t recoveries_ = 0;
  int diverged_node_ = -1;
};

}  // namespace anc::cli
