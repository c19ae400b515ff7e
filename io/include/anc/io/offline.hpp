// SPDX-License-Identifier: Apache-2.0
// Offline processing of a multichannel recording: the body of `anc process`
// (and of `anc demo`).
//
// Input channels x_1..x_N, d_1..d_N (or x_1..x_N only when the configuration
// has a primary path; d = P ∗ x is then synthesized). Output: the residual
// e_1..e_N, and optionally the anti-noise y_1..y_N, with exactly as many
// frames as the input. Streams through anc::StreamPipeline (reader thread ->
// Engine::process thread -> writer thread), so memory does not grow with the
// file length. Every destination is checked before any work (anc/io/
// outputs.hpp: never the same file as an input, the configuration or another
// output; never a directory or device), and the outputs (residual,
// anti-noise, JSON summary) appear together only when everything succeeded.
// The engine is called on sub-blocks small enough that cancellation is seen
// within a fraction of a second whatever the sizes.
//
// The kernel (f32, f64, q15) is dispatched at run time to one instantiation
// of a template on the sample type and engine type. q15 runs EngineQ15 on
// int16 end to end (filter.post_shift -> EngineConfig::q15_post_shift): a
// PCM16 input is read natively, any other is converted to int16 once at the
// reader (clip count in NodeSummary::clipped_in); d = P ∗ x, if synthesized,
// uses the Q15 FIR.
//
// Set-up and file code: allocates and throws (std::runtime_error with a
// message naming the file, key or channel).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "anc/io/config.hpp"
#include "anc/io/sound_file.hpp"

namespace anc::io {

struct OfflineProgress {
  std::uint64_t frames_done = 0;
  std::uint64_t frames_total = 0;  // from the input's header
  double sample_rate = 0.0;
  double elapsed_s = 0.0;
};

/// The Wiener floors of the recording (computed by the caller, e.g. with
/// anc::NetworkFloorEstimator, and printed with the summary): per node the
/// own floor and the node's residual at the common solution, in dB relative
/// to E[d_k²] over the frames analysed.
struct FloorSummary {
  std::uint64_t first_frame = 0, frames = 0;  // the frames analysed
  double seconds = 0.0;                       // wall-clock cost of the analysis
  std::vector<double> own_db, common_db;      // per node
  double own_network_db = 0.0, common_network_db = 0.0;
  /// The common solution's floor is more than kWarningDb above the own
  /// floors (network figures): the nodes need different controllers.
  static constexpr double kWarningDb = 1.0;
  bool differ() const { return common_network_db - own_network_db > kWarningDb; }
  std::string warning() const;  // empty unless differ()
};

struct OfflineJob {
  std::string input;
  std::string output;
  std::string anti_noise;  // empty: not written
  std::string json;        // the summary_json() document; empty: not written (a device/FIFO is written directly)
  SampleFormat format = SampleFormat::same;
  std::function<void(const OfflineProgress&)> progress;  // ~10 Hz on the calling thread
  const std::atomic<bool>* cancel = nullptr;
  std::size_t depth = 8;  // blocks in flight in each ring
  /// Called after the run, before the JSON summary is written: may return
  /// the recording's floors for the summary (or nothing).
  std::function<std::optional<FloorSummary>()> floors;
};

struct NodeSummary {
  double d_power = 0.0, e_power = 0.0;            // mean square over the whole file
  double d_power_tail = 0.0, e_power_tail = 0.0;  // over the last 10 % of the frames
  std::uint32_t watchdog_resets = 0;
  std::uint64_t clipped_e = 0, clipped_y = 0;  // samples clipped in integer output
  std::uint64_t clipped_in = 0;                // q15: input samples (x_k, d_k) beyond full scale clipped to int16
  std::uint64_t saturated = 0;                 // q15: samples whose y or e saturated at the int16 rails
  std::uint64_t nonfinite = 0;                 // e or y samples that were NaN/Inf, written as 0 (an engine fault)
  std::uint64_t limited = 0;                   // e or y samples clamped to filter.output_limit by the engine
  double attenuation_db() const;               // 10·log10(e_power / d_power)
  double attenuation_tail_db() const;          // same over the last 10 %
};

struct OfflineSummary {
  std::string input, output, anti_noise, kernel, output_format;
  std::uint64_t frames = 0, tail_frames = 0;
  double sample_rate = 0.0;
  std::size_t nodes = 0, block_size = 0;
  double elapsed_s = 0.0;
  double realtime_factor = 0.0;  // audio seconds per wall-clock second
  std::vector<NodeSummary> node;
  std::optional<FloorSummary> floors;
  /// Network attenuation 10·log10(Σ_k e_power / Σ_k d_power) (whole file / last 10 %).
  double attenuation_db() const;
  double attenuation_tail_db() const;
  std::uint64_t watchdog_resets() const;
  std::uint64_t clipped() const;        // output clipping (e and y)
  std::uint64_t clipped_input() const;  // q15: input conversion clipping
  std::uint64_t saturated() const;      // q15: engine saturations
  std::uint64_t nonfinite() const;      // non-finite output samples written as 0
  std::uint64_t limited() const;        // output samples clamped to filter.output_limit
  double output_limit = 0.0;            // filter.output_limit
};

/// Runs the job; throws on any bad input, leaving no output file behind
/// (PipelineCancelled when job.cancel was set).
OfflineSummary process_offline(const RunConfig& config, const OfflineJob& job);

/// The per-node table printed on stdout.
std::string summary_table(const OfflineSummary& s);
/// The same as a JSON document (nlohmann::json; "schema": 1, non-finite
/// numbers as null).
std::string summary_json(const OfflineSummary& s);

}  // namespace anc::io
