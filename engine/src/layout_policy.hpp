// SPDX-License-Identifier: Apache-2.0
// Layout::automatic's tuning: the filter length (M1 + M2) from which the
// node-major layout (tap_lanes) beats nodes in lanes (node_lanes).
//
// Provenance: crossovers timed with `anc bench --block 64 --layout lanes|taps`
// (both layouts interleaved, 3 rounds, minimum, pinned to one vCPU) on the
// project's 2-core AMD Zen 5 VM (AVX-512), GCC 12.2 -O3, portable x86-64
// build with run-time kernel selection. The VM is shared, so each crossover
// is uncertain by roughly ±20 % of its filter length; near a crossover the
// two layouts are within noise of each other. Re-measure on your target with
// the command in docs/performance.md ("Layout policy") before tuning here.
//
// Internal: not part of the public API; tests/test_soa.cpp checks that the
// engine follows it.
#pragma once

#include <cstddef>

namespace anc::detail {

/// The nodes-in-lanes layout costs about the same for any node count up to
/// one vector of lanes and the node-major one grows with it, so the crossover
/// rises with the fraction of the lanes in use (by eighths, rounded up);
/// beyond one vector the nodes-in-lanes layout loses its one-vector paths and
/// the crossover drops. Rows: f32 on both widths, f64 on 64 bytes (f64 on 32
/// bytes uses the 32-byte row); the generic kernels (vector_bytes 0) use 160,
/// and 48 for one node.
constexpr std::size_t tap_lanes_min_taps(std::size_t nodes, std::size_t vector_bytes,
                                         std::size_t sample_bytes) noexcept {
  constexpr std::size_t f32_64[9] = {48, 56, 80, 160, 280, 480, 600, 700, 128};
  constexpr std::size_t f64_64[9] = {16, 32, 104, 112, 320, 480, 600, 700, 96};
  constexpr std::size_t any_32[9] = {24, 24, 24, 24, 32, 40, 44, 48, 64};
  if ((vector_bytes != 64 && vector_bytes != 32) || sample_bytes == 0 || nodes == 0) return nodes == 1 ? 48 : 160;
  const std::size_t lanes = vector_bytes / sample_bytes;
  const std::size_t row = nodes > lanes ? 8 : (8 * nodes + lanes - 1) / lanes - 1;
  if (vector_bytes == 32) return any_32[row];
  return sample_bytes == 8 ? f64_64[row] : f32_64[row];
}

}  // namespace anc::detail
