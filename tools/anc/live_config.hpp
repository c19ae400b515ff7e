// SPDX-License-Identifier: Apache-2.0
// The configuration of `anc live` and `anc identify`: the tables of
// io/config ([audio], [rates], [network], [filter], [paths]) parsed by
// io::parse_config, plus the live-only tables [live] and [identify]. Every
// key and its default is in docs/configuration.md. Set-up code (allocates, throws
// with "file: table.key ..." messages).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anc/io/config.hpp"
#include "live_supervisor.hpp"

namespace anc::cli {

struct LiveSettings {
  std::string device;                    // [live] device: "" = default duplex device
  std::string client_name = "anc_live";  // JACK client name
  std::size_t frames_per_block = 0;      // 0 = the host's period
  double warmup_seconds = 1.0;           // bypass at start: measures the ANC-off residual
  double status_interval = 0.25;         // seconds between status lines
  double telemetry_interval = 0.1;       // seconds per CSV row
  double mu_step = 2.0;                  // factor of the μ up/down keys
  std::string secondary_model_file;      // ŝ taps file (relative to the config)
  SupervisorSettings supervisor;         // divergence detection and recovery (live_supervisor.hpp)
};

struct IdentifySettings {
  std::string client_name = "anc_identify";
  double seconds = 5.0;     // default length of the measurement
  double level = 0.05;      // RMS of the probe noise on each output
  std::size_t taps = 128;   // length of ŝ (must cover the audio path's delay)
  double mu = 0.05;         // NLMS step for the first half
  double mu_final = 0.005;  // NLMS step for the second half (lower misadjustment)
  std::uint64_t seed = 1;
  bool matrix = false;  // the coupled plant: every s_lk (N² rows), all probes at once
};

struct LiveConfig {
  io::RunConfig run;  // engine.mode = anc_live; engine.secondary_model = ŝ (if known)
  LiveSettings live;
  IdentifySettings identify;
  double sample_rate = 0.0;  // [audio] sample_rate, 0 = the device's default
  std::string model_file;    // the ŝ taps file read (--secondary-model or live.secondary_model_file), or ""
};

/// Throws io::ConfigError naming `file`, the row and the tap when a tap of
/// `rows` is not finite as a 32-bit float (1e308 is a double, not a float):
/// the live engine and the plant's room run in float.
void check_float_taps(const std::vector<std::vector<double>>& rows, const std::string& file, const std::string& what);

/// `model_override`: --secondary-model (wins over the configuration). The
/// model is optional here; `anc live` checks that it has one.
LiveConfig load_live_config(const std::string& path, const std::string& model_override = "");

}  // namespace anc::cli
