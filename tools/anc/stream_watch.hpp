// SPDX-License-Identifier: Apache-2.0
// The deadline on the audio server for `anc live` and `anc identify`: the
// stream counts as lost when PortAudio reports it stopped by itself or when
// no callback arrived for `stall_seconds` (a killed JACK server, or a killed
// client on a synchronous server). A lost stream is abandoned, never stopped
// (PortAudio's stop would wait on the lost server for good). Control thread
// only. Also the figures of the audio loop that `anc identify` records in
// the model file and `anc live` checks against the stream it runs.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "anc/audio/audio_stream.hpp"

namespace anc::cli {

class StreamWatch {
 public:
  explicit StreamWatch(const audio::DuplexStream& s, double stall_seconds = 3.0)
      : s_(s), stall_(stall_seconds), last_(std::chrono::steady_clock::now()) {}

  /// Empty while the stream runs; else what happened (for the stop reason).
  std::string lost() {
    const auto now = std::chrono::steady_clock::now();
    const std::uint64_t n = s_.callbacks();
    if (n != seen_) {
      seen_ = n;
      last_ = now;
    }
    if (!s_.active()) return "the audio stream stopped by itself (JACK server gone?)";
    const double idle = std::chrono::duration<double>(now - last_).count();
    if (idle > stall_)
      return "the audio stream stalled: no callback for " + std::to_string(static_cast<int>(stall_)) +
             " s (JACK server gone, or a client hung on a synchronous server)";
    return {};
  }

 private:
  const audio::DuplexStream& s_;
  double stall_;
  std::uint64_t seen_ = 0;
  std::chrono::steady_clock::time_point last_;
};

/// The audio loop's figures that set its delay: the rate, the frames per
/// callback (JACK: the period, or live.frames_per_block) and PortAudio's
/// input + output latency in frames.
struct LoopFigures {
  double rate = 0.0;
  std::uint32_t frames = 0;
  std::uint32_t latency = 0;
};

inline std::uint32_t stream_latency_frames(const audio::DuplexStream& s) {
  return static_cast<std::uint32_t>(std::lround((s.input_latency() + s.output_latency()) * s.sample_rate()));
}

/// The comment line `anc identify` writes at the top of a model file.
inline std::string model_header(const LoopFigures& f) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "# anc identify: rate %.0f Hz, callback %u frames, stream latency %u frames", f.rate,
                f.frames, f.latency);
  return buf;
}

/// The figures of a model file's header; nothing when it has none.
inline std::optional<LoopFigures> read_model_header(const std::string& text) {
  const std::size_t at = text.find("# anc identify: rate ");
  if (at == std::string::npos) return std::nullopt;
  LoopFigures f;
  if (std::sscanf(text.c_str() + at, "# anc identify: rate %lf Hz, callback %u frames, stream latency %u frames",
                  &f.rate, &f.frames, &f.latency) != 3)
    return std::nullopt;
  return f;
}

}  // namespace anc::cli
