// SPDX-License-Identifier: Apache-2.0
// The TOML configuration of `anc process` (and of the built-in demo default).
//
// Maps the tables [audio], [rates], [network], [filter], [paths] onto
// anc::EngineConfig plus the settings the engine does not own (kernel, block
// size, expected sample rate, primary path, the graph). Every key, its
// default and its range are documented in docs/configuration.md.
//
// Set-up time only: parsing allocates and throws ConfigError. Unknown keys,
// wrong types and out-of-range values are errors whose message starts with
// the file name and names the key, e.g.
//   "config.toml: filter.mu_fast must be >= 0".
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "anc/io/config_error.hpp"

namespace anc::io {

/// Arithmetic of the controller, chosen at run time ([filter] kernel).
enum class Kernel { f32, f64, q15 };
Kernel parse_kernel(const std::string& name);  // throws std::invalid_argument
const char* to_string(Kernel k);

/// [transport]: how networked nodes (anc node, anc cluster) exchange their
/// estimates (SPEC §13; docs/networking.md).
struct TransportSettings {
  std::string kind = "inproc";         // inproc (one process, the default) or zeromq
  std::vector<std::string> endpoints;  // one per node; empty: tcp://127.0.0.1:(base_port + k)
  int base_port = 6000;
  std::string sync = "lockstep";  // lockstep or latest
  int timeout_ms = 2000;          // a neighbour silent this long is lost
  std::size_t max_staleness = 2;  // latest: combine steps
  int heartbeat_ms = 100;
  double drop = 0.0;      // fault injection on sending (tests): probability
  std::size_t delay = 0;  // combine steps
  std::uint64_t seed = 1;
  std::int64_t fault_exit_at_step = -1;  // the node exits abruptly before publishing this step
  std::int64_t fault_node = -1;          // which node does (-1: every node)
  double pace = 0.0;                     // offline nodes at this multiple of real time (0: as fast as they can)
  /// CURVE (both or neither; resolved against the configuration file's
  /// directory): this node's secret key file, "{node}" standing for its
  /// index, and the file of every node's public key, line k for node k.
  std::string curve_secret_key, curve_public_keys;
  bool curve() const { return !curve_secret_key.empty(); }
  /// curve_secret_key with "{node}" replaced by k.
  std::string secret_key_file(std::size_t k) const {
    std::string f = curve_secret_key;
    for (std::size_t at = f.find("{node}"); at != std::string::npos; at = f.find("{node}", at))
      f.replace(at, 6, std::to_string(k));
    return f;
  }

  std::string endpoint(std::size_t k) const {
    return endpoints.empty() ? "tcp://127.0.0.1:" + std::to_string(base_port + static_cast<int>(k)) : endpoints[k];
  }
};

/// filter.post_shift when absent: EngineConfig's own default (weights span
/// ±4, docs/q15.md#weight-headroom-post_shift).
inline constexpr int kDefaultPostShift = EngineConfig{}.q15_post_shift;

/// [room]: the image-source model of a shoebox room (SPEC §12), from which
/// the primary paths and the coupled secondary matrix are computed
/// (anc::room_paths in anc::sim; tools/anc resolves it, resolve_room).
struct RoomSettings {
  std::array<double, 3> size{6.0, 4.0, 3.0};  // m
  double beta = 0.5;
  std::size_t order = 2;
  std::optional<std::array<double, 3>> source;  // default: the centre of the room
  std::vector<std::array<double, 3>> speakers;  // N, or empty: the graph layout
  std::vector<std::array<double, 3>> mics;      // N, or empty: 0.1 m from each speaker
  std::size_t primary_taps = 512, secondary_taps = 512, primary_delay = 0;
  double coupling = 1.0;
};

class TomlSection;
/// Reads the keys of a [room] table (the caller rejects unknown ones);
/// `nodes` is the length room.speakers and room.mics must have. The run
/// configuration's parser and `anc plant`'s coupled room share it.
RoomSettings read_room_settings(TomlSection& room, std::size_t nodes);

struct RunConfig {
  /// The engine's configuration: mode anc_offline, nodes, filter, rates,
  /// combination matrix (built from the graph) and paths.
  EngineConfig engine;

  Kernel kernel = Kernel::f32;
  std::size_t block_size = 64;               // [audio] block_size, frames per Engine::process
  std::optional<double> sample_rate;         // [audio] sample_rate: must match the input file
  std::vector<std::vector<double>> primary;  // [paths] primary: d = P ∗ x (empty: d is read)
  /// [room]: the paths come from the room model; until they are resolved
  /// (engine.secondary_matrix and primary empty) the configuration is
  /// checked without them.
  std::optional<RoomSettings> room;
  int post_shift = kDefaultPostShift;  // [filter] post_shift (Q15 headroom, 0..7)

  Graph graph;
  std::string source;  // the file name messages start with
  /// The taps files the paths were read from: (path, key), e.g.
  /// ("dir/s.txt", "paths.secondary_file"); inputs no output may replace.
  std::vector<std::pair<std::string, std::string>> taps_files;
  Topology topology = Topology::ring;
  Combination combination = Combination::metropolis;
  TransportSettings transport;

  /// Number of input channels the configuration expects: 2N, or N with a
  /// primary path; with a coupled plant (one shared reference) N + 1, or 1.
  std::size_t input_channels() const noexcept {
    const std::size_t refs = coupled() ? 1 : engine.nodes;
    return primary.empty() && !room ? refs + engine.nodes : refs;
  }
  bool coupled() const noexcept { return engine.coupled() || room.has_value(); }
};

// Upper bounds on the sizes (docs/configuration.md, "Size limits").
inline constexpr std::uint64_t kMaxTaps = 65536;             // any filter or path length, decimator taps
inline constexpr std::uint64_t kMaxDecimation = 1024;        // rates.decimation
inline constexpr std::uint64_t kMaxCombineEvery = 1u << 20;  // network.combine_every
inline constexpr std::uint64_t kMaxBlockSamples = 1u << 22;  // audio.block_size × network.nodes
inline constexpr std::uint64_t kMaxWeights = 1u << 24;       // network.nodes × (fast_taps + slow_taps)
inline constexpr std::uint64_t kMaxWorkPerFrame = 1u << 28;  // work_per_frame()

/// An estimate of the engine's multiply-adds per frame for the whole network
/// (filters, adaptation, paths, decimator, combination over the graph).
std::uint64_t work_per_frame(const RunConfig& rc);

/// Parses TOML text; `name` (usually the file path) prefixes every message.
RunConfig parse_config(std::string_view toml_text, const std::string& name);

/// The checks parse_config ends with (sizes, f32 range, the engine's
/// validator), again: after a [room]'s paths were filled in.
void check_config(const RunConfig& rc);

/// Reads and parses a file; a missing or unreadable file is a ConfigError.
RunConfig load_config(const std::string& path);

/// Every key parse_config accepts, as "table.key" ("filter.mu_fast", ...), in
/// table order: the same lists the parser validates against.
std::vector<std::string> config_keys();

}  // namespace anc::io
