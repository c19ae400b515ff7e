// SPDX-License-Identifier: Apache-2.0
// The deadline on the audio server for `anc live` and `anc identify`: the
// stream counts as lost when PortAudio reports it stopped by itself or when
// no callback arrived for `stall_seconds` (a killed JACK server, or a killed
// client on a synchronous server). A lost stream is abandoned, never stopped
// (PortAudio's stop would wait on the lost server for good). Control thread
// only.
#pragma once

#include <chrono>
#include <cstdint>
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

}  // namespace anc::cli
