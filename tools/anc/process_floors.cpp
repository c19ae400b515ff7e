// SPDX-License-Identifier: Apache-2.0
#include "process_floors.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <vector>

#include "anc/dsp/fir.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/sim/floors.hpp"

namespace anc::cli {

std::optional<io::FloorSummary> recording_floors(const io::RunConfig& rc, const std::string& input,
                                                 const std::atomic<bool>& stop, std::uint64_t max_frames) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = rc.engine.nodes;
  // ANC with per-node plants only (estimation has no plant; a coupled one
  // has the multichannel floor).
  if (rc.engine.mode != Mode::anc_offline || rc.engine.coupled() || rc.engine.secondary.empty()) return std::nullopt;
  io::SoundReader reader(input);
  if (reader.channels() != rc.input_channels()) return std::nullopt;  // process_offline reports it
  // The cost bound: about N·dim²/2 multiply-adds a frame, at most
  // kFloorWork in all; fewer than kMinFramesPerTap frames per tap would not
  // estimate R, so long filters get no floors.
  const auto dim = static_cast<double>(rc.engine.fast_taps + rc.engine.slow_taps);
  const double per_frame = static_cast<double>(n) * dim * dim / 2.0;
  max_frames = std::min<std::uint64_t>(max_frames, static_cast<std::uint64_t>(kFloorWork / per_frame));
  if (static_cast<double>(max_frames) < kMinFramesPerTap * dim) return std::nullopt;
  const bool synth = !rc.primary.empty();
  const std::size_t skip = NetworkFloorEstimator::startup_frames(rc.engine);
  NetworkFloorEstimator est(rc.engine, skip, max_frames);

  // d = P ∗ x per node, when the configuration has a primary path.
  std::vector<std::vector<double>> ptaps, pstate;
  std::vector<dsp::Fir<double>> primary;
  if (synth) {
    for (std::size_t k = 0; k < n; ++k) {
      ptaps.push_back(rc.primary.size() == 1 ? rc.primary[0] : rc.primary[k]);
      pstate.emplace_back(dsp::Fir<double>::state_size(ptaps.back().size()), 0.0);
    }
    for (std::size_t k = 0; k < n; ++k) primary.emplace_back(ptaps[k], pstate[k]);
  }

  constexpr std::size_t kBlock = 1024;  // the stop flag is seen between blocks
  std::vector<double> buf(rc.input_channels() * kBlock), d(kBlock);
  reader.reserve(kBlock);
  while (!est.complete()) {
    if (stop.load(std::memory_order_relaxed)) return std::nullopt;
    const std::size_t got = reader.read(buf.data(), kBlock, kBlock);
    if (got == 0) break;
    for (std::size_t k = 0; k < n; ++k) {
      const std::span<const double> x(buf.data() + k * kBlock, got);
      if (synth) {
        primary[k].process(x, {d.data(), got});
        est.add(k, x, {d.data(), got});
      } else {
        est.add(k, x, {buf.data() + (n + k) * kBlock, got});
      }
    }
  }
  NetworkFloors f;
  try {
    f = est.solve();
  } catch (const std::invalid_argument&) {
    return std::nullopt;  // shorter than the start-up
  }
  io::FloorSummary s;
  s.first_frame = f.skip;
  s.frames = f.frames;
  for (std::size_t k = 0; k < n; ++k) {
    s.own_db.push_back(f.own_db(k));
    s.common_db.push_back(f.common_db(k));
  }
  s.own_network_db = f.own_network_db();
  s.common_network_db = f.common_network_db();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace anc::cli
