// SPDX-License-Identifier: Apache-2.0
// Adapts Engine<float> to the audio stream's BlockProcessor for `anc live`:
// inputs x_1…x_N then e_1…e_N (the measured error rides in the engine's d
// channels), outputs y_1…y_N.
//
// Real-time: process() is Engine::process plus one pass over the outputs,
// the last stage before the loudspeaker: a non-finite sample becomes silence
// (counted; the engine promises none), and every sample is clamped to
// ±filter.output_limit (counted), whatever the engine did. No allocation,
// lock or system call.
#pragma once

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "anc/audio/audio_stream.hpp"
#include "anc/dsp/realtime.hpp"
#include "anc/engine/engine.hpp"

namespace anc::cli {

class EngineProcessor final : public audio::BlockProcessor {
 public:
  explicit EngineProcessor(Engine<float>& engine) noexcept
      : engine_(engine),
        nodes_(engine.config().nodes),
        limit_(static_cast<float>(engine.config().watchdog_output_limit)) {}

  ANC_REALTIME void process(audio::PlanarIn in, audio::PlanarOut out, std::size_t frames) noexcept override {
    BlockIo<float> io;
    io.frames = frames;
    io.x = {in.data, in.stride};
    io.d = {in.data + nodes_ * in.stride, in.stride};
    io.y = {out.data, out.stride};
    engine_.process(io);
    std::uint64_t bad = 0, limited = 0;
    for (std::size_t k = 0; k < nodes_; ++k) {
      float* y = out.data + k * out.stride;
      for (std::size_t i = 0; i < frames; ++i) {
        if (!std::isfinite(y[i])) {
          y[i] = 0.f;
          ++bad;
        } else if (std::abs(y[i]) > limit_) {
          y[i] = std::copysign(limit_, y[i]);
          ++limited;
        }
      }
    }
    if (bad) nonfinite_.fetch_add(bad, std::memory_order_relaxed);
    if (limited) limited_.fetch_add(limited, std::memory_order_relaxed);
  }

  std::uint64_t nonfinite_outputs() const noexcept { return nonfinite_.load(std::memory_order_relaxed); }
  /// Samples this stage clamped to ±filter.output_limit.
  std::uint64_t limited_outputs() const noexcept { return limited_.load(std::memory_order_relaxed); }
  float output_limit() const noexcept { return limit_; }

 private:
  Engine<float>& engine_;
  std::size_t nodes_;
  float limit_;
  std::atomic<std::uint64_t> nonfinite_{0}, limited_{0};
};

}  // namespace anc::cli
