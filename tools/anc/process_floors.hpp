// SPDX-License-Identifier: Apache-2.0
// The Wiener floors `anc process` prints beside its result: each node's own
// two-rate floor and the common-solution floor (anc/sim/floors.hpp),
// estimated from the recording itself with the configured lengths and
// plant, over the first kFloorFrames frames after the regressors' start-up
// (so that a long file costs no more). Runs beside the processing, on its own
// reader of the input.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>

#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"

namespace anc::cli {

/// Frames analysed at most, after the start-up.
inline constexpr std::uint64_t kFloorFrames = 1000000;
/// Multiply-adds of the analysis at most (a few seconds): fewer frames for
/// long filters or many nodes, N·(M1 + M2)²/2 per frame.
inline constexpr double kFloorWork = 1e10;
/// Below this many frames per tap (M1 + M2) the floors are not computed.
inline constexpr double kMinFramesPerTap = 20.0;

/// The floors of the recording `input` under `config` (d read from the file
/// or synthesized from paths.primary), over at most `max_frames` frames and
/// kFloorWork multiply-adds. Nothing when the recording is shorter than the
/// start-up, the filters are too long for the work bound, `stop` was set, filter.mode is estimation (no plant) or
/// the plant is coupled (SPEC §12: its floor is the multichannel one, not
/// these); throws on a read error.
std::optional<io::FloorSummary> recording_floors(const io::RunConfig& config, const std::string& input,
                                                 const std::atomic<bool>& stop,
                                                 std::uint64_t max_frames = kFloorFrames);

}  // namespace anc::cli
