// SPDX-License-Identifier: Apache-2.0
// A virtual acoustic room: the plant that `anc plant` serves over JACK, as
// pure DSP (no files, no devices).
//
// Per node k: a noise source s_k (white, pink, tonal hum with harmonics, or a
// looped mono recording), a reference microphone x_k = s_k + sensor noise,
// the primary noise d_k = P_k ∗ s_k delayed by primary_delay samples (which
// keeps broadband control causal despite an audio loop's latency), and an
// error microphone e_k = d_k − S_k ∗ y_k, S_k delayed by secondary_delay,
// where y_k is the controller's output. A non-finite y sample counts as 0
// (and is counted). Optionally one whole block of x and e is NaN (to test a
// controller's watchdog).
//
// Construction allocates and validates (std::invalid_argument naming the
// key); Room::process() is real-time safe: it never allocates, locks or
// throws, and any split of the signal into blocks gives the same output.
// RoomStatistics gathers the per-block powers into report intervals on a
// non-real-time thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "anc/dsp/delay_line.hpp"
#include "anc/dsp/fir.hpp"
#include "anc/dsp/random.hpp"
#include "anc/dsp/realtime.hpp"

namespace anc {

inline constexpr std::size_t kRoomMaxNodes = 32;

enum class RoomSource { white, pink, tonal, file };

struct RoomConfig {
  std::size_t nodes = 4;  // 1..kRoomMaxNodes
  double sample_rate = 48000.0;
  RoomSource source = RoomSource::tonal;
  double level = 0.1;               // RMS of each source (measured on 2^16 samples)
  double frequency = 150.0;         // tonal: fundamental in Hz
  std::size_t harmonics = 4;        // tonal: harmonics h = 1.. (amplitude 1/h) below 0.45 fs
  std::vector<float> file_samples;  // file: the looped recording (node k starts at k/N of it)
  double sensor_noise = 0.0;        // RMS of white noise added to every x_k
  /// 1 row (shared) or one per node; the acoustic responses without the bulk delays.
  std::vector<std::vector<double>> primary, secondary;
  /// The coupled room: N² rows, row l·N + k = S_lk (speaker k -> mic l),
  /// without the bulk delay; given instead of `secondary` (which must then
  /// be empty), with `primary` of 1 row or one per mic.
  std::vector<std::vector<double>> secondary_matrix;
  bool coupled() const noexcept { return !secondary_matrix.empty(); }
  std::size_t primary_delay = 96, secondary_delay = 4;
  std::uint64_t seed = 1;
  std::uint64_t nan_block = UINT64_MAX;  // index of the block whose x and e are NaN; UINT64_MAX = never
  /// The secondary paths change at change_at seconds (< 0: never), from the
  /// sample nearest to it on: S_k becomes change_gain × (change_secondary,
  /// or secondary when empty) behind secondary_delay + change_delay.
  double change_at = -1.0;
  std::size_t change_delay = 0;
  double change_gain = 1.0;
  std::vector<std::vector<double>> change_secondary;
};

/// Powers (sums of squares) of one processed block.
struct RoomBlock {
  std::uint64_t block = 0;
  std::uint32_t frames = 0;
  std::uint32_t nonfinite_y = 0;
  bool nan_injected = false;
  std::array<double, kRoomMaxNodes> d2{}, e2{}, y2{};
  std::array<double, kRoomMaxNodes> y_peak{};  // largest |y| (the loudspeaker signal) of the block
};

/// One node's noise source, scaled to the configured RMS. Set-up allocates;
/// next() is real-time safe.
class RoomNoiseSource {
 public:
  RoomNoiseSource(const RoomConfig& c, std::size_t k);
  ANC_REALTIME double next() noexcept { return gain_ * raw(); }

 private:
  double raw() noexcept;

  RoomSource type_;
  Rng rng_;
  const std::vector<float>* file_;
  std::size_t pos_ = 0;
  std::vector<double> step_, amp_, phase_;
  std::array<double, 7> b_{};
  double gain_ = 1.0;
};

class Room {
 public:
  explicit Room(RoomConfig c);
  Room(const Room&) = delete;
  Room& operator=(const Room&) = delete;

  /// One block of `frames` samples per node: y[k] in, x[k] and e[k] out
  /// (k < nodes(); planar, each of `frames` samples). Fills `stats`.
  ANC_REALTIME void process(std::span<const float* const> y, std::span<float* const> x, std::span<float* const> e,
                            std::size_t frames, RoomBlock& stats) noexcept;

  std::size_t nodes() const noexcept { return c_.nodes; }
  const RoomConfig& config() const noexcept { return c_; }
  /// The full responses including the bulk delays (primary_delay zeros, then P_k).
  std::vector<double> primary_response(std::size_t k) const;
  std::vector<double> secondary_response(std::size_t k) const;
  /// The coupled room's S_lk with its bulk delay (speaker k -> mic l).
  std::vector<double> secondary_response(std::size_t l, std::size_t k) const;
  /// The same after the change (= secondary_response without one).
  std::vector<double> secondary_response_after(std::size_t k) const;

 private:
  struct Path {  // bulk delay, then FIR
    std::vector<double> taps, fir_state, delay_state;
    dsp::Fir<double> fir;
    dsp::DelayLine<double> delay;
    std::size_t d = 0;
    ANC_REALTIME double step(double v) noexcept {
      delay.push(v);
      return fir.step(delay[d]);
    }
  };
  void make_path(Path& p, const std::vector<double>& taps, std::size_t delay);
  ANC_REALTIME void process_coupled(std::span<const float* const> y, std::span<float* const> x,
                                    std::span<float* const> e, std::size_t frames, RoomBlock& stats) noexcept;

  RoomConfig c_;
  std::vector<Rng> sensor_;  // one stream per node: the output does not depend on the block size
  std::vector<RoomNoiseSource> sources_;
  std::vector<Path> primary_, secondary_;  // secondary_: N paths, or N² (l·N + k) in the coupled room
  std::vector<Path> changed_;              // the decoupled room's S_k after the change (empty: none)
  std::vector<double> yv_;                 // the coupled room: one frame of y, sized once
  std::uint64_t block_ = 0;
  std::uint64_t time_ = 0, change_sample_ = UINT64_MAX;
};

/// Per-interval mean powers, as reported by `anc plant`.
struct RoomInterval {
  double t = 0.0;                  // seconds at the end of the interval
  std::vector<double> d2, e2, y2;  // mean squares per node
  std::vector<double> y_peak;      // largest |y| per node
};

/// Accumulates RoomBlocks (in order) into intervals of interval_seconds and
/// the mean d² of the first anc_off_seconds (the ANC-off reference).
/// Non-real-time (allocates).
class RoomStatistics {
 public:
  RoomStatistics(std::size_t nodes, double sample_rate, double interval_seconds, double anc_off_seconds);
  /// Returns true when this block closed an interval (timeline().back()).
  bool add(const RoomBlock& b);
  const std::vector<RoomInterval>& timeline() const noexcept { return timeline_; }
  double seconds() const noexcept { return static_cast<double>(samples_) / rate_; }
  /// Mean d² per node over the ANC-off time (0 if none was seen).
  std::vector<double> anc_off_d2() const;
  std::uint64_t anc_off_samples() const noexcept { return off_samples_; }
  std::uint64_t nonfinite_y() const noexcept { return nonfinite_y_; }
  std::uint64_t nan_blocks() const noexcept { return nan_blocks_; }
  /// Largest |y| per node over the whole run (the loudspeaker's peak).
  const std::vector<double>& y_peak() const noexcept { return y_peak_; }

 private:
  std::size_t n_;
  double rate_, anc_off_;
  std::uint64_t interval_len_;
  RoomInterval cur_;
  std::vector<RoomInterval> timeline_;
  std::vector<double> off_d2_, y_peak_;
  std::uint64_t off_samples_ = 0, samples_ = 0, interval_samples_ = 0, nonfinite_y_ = 0, nan_blocks_ = 0;
};

}  // namespace anc
