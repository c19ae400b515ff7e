// SPDX-License-Identifier: Apache-2.0
// Shared by `anc node` and `anc cluster`: the checks of a networked
// configuration, a node's powers and its statistics file (JSON, written by
// the node, read by the cluster).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "anc/engine/node.hpp"
#include "anc/io/config.hpp"
#include "anc/net/transport.hpp"

namespace anc::cli {

/// Σd², Σe² of one node, whole run and from frame tail_from on (the last
/// 10 % of the recording, as anc process reports it).
struct NodePowers {
  double d = 0.0, e = 0.0, tail_d = 0.0, tail_e = 0.0;
  std::uint64_t at = 0, tail_from = 0;
  template <class T>
  void add(const T* dv, const T* ev, std::size_t frames) {
    for (std::size_t i = 0; i < frames; ++i, ++at) {
      const double d2 = static_cast<double>(dv[i]) * static_cast<double>(dv[i]);
      const double e2 = static_cast<double>(ev[i]) * static_cast<double>(ev[i]);
      d += d2;
      e += e2;
      if (at >= tail_from) {
        tail_d += d2;
        tail_e += e2;
      }
    }
  }
};

/// The text of the configuration file (its hash is the start-up check).
std::string read_config_text(const std::string& path);

/// Throws naming the key when the configuration cannot run as networked
/// nodes (transport.kind, the kernel, the strategy).
void check_networked(const io::RunConfig& rc, const std::string& path);

/// Writes the node's statistics to `path` (nothing when empty); `died_at`:
/// the fault-injection step, or −1.
void write_node_stats(const std::string& path, std::size_t node, std::uint64_t frames, const NodePowers& p,
                      const net::TransportStats& t, const NodeStats& s, std::int64_t died_at);

}  // namespace anc::cli
