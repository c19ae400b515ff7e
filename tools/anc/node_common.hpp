// SPDX-License-Identifier: Apache-2.0
// Shared by `anc node` and `anc cluster`: the checks of a networked
// configuration, a node's powers and its statistics file (JSON, written by
// the node, read by the cluster).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "anc/engine/node.hpp"
#include "anc/io/config.hpp"
#include "anc/net/transport.hpp"

namespace anc::cli {

/// Σd², Σe² of one node, whole run and from frame tail_from on (the last
/// 10 % of the recording, as anc process reports it), full scale = 1
/// (int16 samples are Q15).
struct NodePowers {
  double d = 0.0, e = 0.0, tail_d = 0.0, tail_e = 0.0;
  std::uint64_t at = 0, tail_from = 0;
  template <class T>
  void add(const T* dv, const T* ev, std::size_t frames) {
    const double s = std::is_integral_v<T> ? 1.0 / 1073741824.0 : 1.0;
    for (std::size_t i = 0; i < frames; ++i, ++at) {
      const double d2 = static_cast<double>(dv[i]) * static_cast<double>(dv[i]) * s;
      const double e2 = static_cast<double>(ev[i]) * static_cast<double>(ev[i]) * s;
      d += d2;
      e += e2;
      if (at >= tail_from) {
        tail_d += d2;
        tail_e += e2;
      }
    }
  }
};

/// A node's weights [w_k; h_k] in real units at some combine steps
/// (`--weights`): one row per record.
struct WeightLog {
  struct Row {
    std::uint64_t step = 0, frame = 0;  // combines applied, frames processed
    std::vector<double> values;         // w_k (m1), then h_k (m2)
  };
  std::size_t m1 = 0, m2 = 0;
  std::vector<Row> rows;
};

/// The CSV header of a weights file: node,step,frame,w0..w(m1−1),h0..h(m2−1).
std::string weights_header(std::size_t m1, std::size_t m2);
/// Writes node `node`'s log to `path` (temporary name, then renamed).
void write_weights(const std::string& path, std::size_t node, const WeightLog& log);

/// Lockstep timings of one node, µs per combine step: `wait` the time
/// blocked for the neighbours' estimates (the exchange round as this node
/// sees it), `period` the time from one step's wait to the next (the
/// segment's processing included).
struct RoundTimes {
  std::vector<std::uint32_t> wait_us, period_us;
};

/// The text of the configuration file (its hash is the start-up check).
std::string read_config_text(const std::string& path);

/// Throws naming the key when the configuration cannot run as networked
/// nodes (transport.kind, the kernel, the strategy).
void check_networked(const io::RunConfig& rc, const std::string& path);

/// Writes the node's statistics to `path` (nothing when empty); `died_at`:
/// the fault-injection step, or −1.
/// `rounds` (lockstep) adds "rounds": {"wait_us", "period_us"} as
/// histograms, [[µs, count], …] ascending, so that nodes can be pooled.
void write_node_stats(const std::string& path, std::size_t node, std::uint64_t frames, const NodePowers& p,
                      const net::TransportStats& t, const NodeStats& s, std::int64_t died_at,
                      const RoundTimes* rounds = nullptr);

}  // namespace anc::cli
