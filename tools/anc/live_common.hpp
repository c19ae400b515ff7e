// SPDX-License-Identifier: Apache-2.0
// Helpers shared by the live subcommands (live, identify, plant): stop
// signals, percentiles, dB, writing a file through a temporary name.
// Non-real-time code only.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace anc::cli {

inline std::atomic<bool> g_stop_requested{false};

extern "C" inline void anc_on_stop_signal(int) { g_stop_requested.store(true); }

/// SIGINT / SIGTERM set g_stop_requested (no SA_RESTART, so sleeps wake up).
inline void install_stop_signals() {
  struct sigaction sa{};
  sa.sa_handler = &anc_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

inline double power_db(double p) { return 10.0 * std::log10(std::max(p, 1e-30)); }

/// Below this mean e² (−120 dBFS) a block counts as silent: the inputs are
/// not connected or their source stopped (JACK and PortAudio then deliver
/// zeros). Silent blocks are no measurement: they make no ANC-off reference
/// and no attenuation.
inline constexpr double kSilentPower = 1e-12;

/// Attenuation of the telemetry rows taken at or after `from`: per node the
/// mean residual power of the rows against the ANC-off level ref[k], and in
/// total (powers summed over the nodes). A node without a reference (ref[k]
/// not positive) has no figure (NaN), and then neither has the total; so has
/// every node when no row is left.
struct LiveTail {
  std::vector<double> att;  // dB per node (NaN: unknown)
  double total = 0.0;       // dB (NaN: unknown)
  std::size_t rows = 0;     // rows used
};
/// rows[i][k]: node k's mean power in row i, taken at t[i] with the stream's
/// xrun count xruns[i]; xruns_end is the count at the end of the run;
/// silent[i] != 0: a node's inputs were silent in row i (such rows never
/// count; an empty `silent` means none was). skip_xruns leaves out the rows
/// an xrun touched: an xrun is counted by the callback after it, so the row
/// in which the count rose and the row before it.
inline LiveTail summarize_tail(const std::vector<std::vector<double>>& rows, const std::vector<double>& t,
                               const std::vector<std::uint64_t>& xruns, std::uint64_t xruns_end,
                               const std::vector<double>& ref, double from, bool skip_xruns,
                               const std::vector<char>& silent = {}) {
  const std::size_t n = ref.size(), m = rows.size();
  const auto xrun_near = [&](std::size_t i) {
    const std::uint64_t before = i ? xruns[i - 1] : 0;
    const std::uint64_t after = i + 1 < m ? xruns[i + 1] : xruns_end;
    return after != before;
  };
  LiveTail out;
  std::vector<double> mean(n, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    if (t[i] < from || (skip_xruns && xrun_near(i)) || (i < silent.size() && silent[i])) continue;
    for (std::size_t k = 0; k < n; ++k) mean[k] += rows[i][k];
    ++out.rows;
  }
  constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  double num = 0.0, den = 0.0;
  bool all_known = out.rows > 0;
  out.att.assign(n, kUnknown);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(ref[k] > 0.0) || !out.rows) {
      all_known = false;
      continue;
    }
    mean[k] /= static_cast<double>(out.rows);
    out.att[k] = power_db(mean[k]) - power_db(ref[k]);
    num += mean[k];
    den += ref[k];
  }
  out.total = all_known ? power_db(num) - power_db(den) : kUnknown;
  return out;
}

/// q in [0, 1] of an unsorted sample (copied); 0 for an empty one.
inline double percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  const auto i = static_cast<std::size_t>(
      std::min(q * static_cast<double>(v.size() - 1) + 0.5, static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return static_cast<double>(v[i]);
}

/// Writes `text` to `path` through `path.tmp` + rename, so that no partial
/// file is left under the final name.
inline void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write");
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot rename the temporary file into place");
  }
}

/// First tap at or above half the largest magnitude: the bulk delay of a
/// measured or known response (the same rule on both sides of a comparison).
inline std::size_t bulk_delay(const std::vector<double>& h) {
  double peak = 0.0;
  for (double v : h) peak = std::max(peak, std::abs(v));
  for (std::size_t i = 0; i < h.size(); ++i)
    if (std::abs(h[i]) >= 0.5 * peak) return i;
  return 0;
}

}  // namespace anc::cli
