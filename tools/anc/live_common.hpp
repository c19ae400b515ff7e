// Helpers shared by the live subcommands (live, identify, plant): stop
// signals, percentiles, dB, writing a file through a temporary name.
// Non-real-time code only.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace anc::cli {

inline std::atomic<bool> g_stop_requested{false};

extern "C" inline void anc_on_stop_signal(int) { g_stop_requested.store(true); }

/// SIGINT / SIGTERM set g_stop_requested (no SA_RESTART, so sleeps wake up).
inline void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = &anc_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

inline double power_db(double p) { return 10.0 * std::log10(std::max(p, 1e-30)); }

/// q in [0, 1] of an unsorted sample (copied); 0 for an empty one.
inline double percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  const auto i = static_cast<std::size_t>(std::min(q * static_cast<double>(v.size() - 1) + 0.5,
                                                   static_cast<double>(v.size() - 1)));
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

inline std::string json_array(const std::vector<double>& v, const char* fmt = "%.6g") {
  std::string s = "[";
  char buf[64];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, fmt, v[i]);
    if (i) s += ", ";
    s += buf;
  }
  return s + "]";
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
