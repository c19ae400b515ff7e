// SPDX-License-Identifier: Apache-2.0
// Internal to anc::sim: what the E1 and E3 runners share (the stream tags of
// the scenario draws, and running an engine over a whole record).
#pragma once

#include <cstdint>

#include "anc/engine/engine.hpp"

namespace anc::experiment::detail {

// Stream tags of the scenario draws (trials use streams 0, 1, 2, …).
inline constexpr std::uint64_t kE1ScenarioStream = 0x6531736365ull;  // "e1sce"
inline constexpr std::uint64_t kE3FloorStream = 0x6533666c72ull;     // "e3flr"
inline constexpr std::uint64_t kE3ErrorSnrStream = 0x6533736e72ull;  // "e3snr"
/// Trial t's error-microphone noise uses stream kE3ErrorNoiseStream + t.
inline constexpr std::uint64_t kE3ErrorNoiseStream = 0x65336e7300000000ull;  // "e3ns"

/// Runs `engine` over a whole record held in planar buffers of stride `frames`.
template <class T>
void run_record(Engine<T>& engine, const T* x, const T* d, T* e, T* y, std::size_t frames) {
  BlockIo<T> io;
  io.frames = frames;
  io.x = {x, frames};
  io.d = {d, frames};
  if (e) io.e = {e, frames};
  if (y) io.y = {y, frames};
  engine.process(io);
}

}  // namespace anc::experiment::detail
