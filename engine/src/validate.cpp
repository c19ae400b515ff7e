// SPDX-License-Identifier: Apache-2.0
#include "anc/engine/validate.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "anc/dsp/q15_lms.hpp"  // kQ15MaxPostShift

namespace anc {
namespace {

using Issue = std::optional<ConfigIssue>;

Issue issue(std::string key, std::string message) { return ConfigIssue{std::move(key), std::move(message)}; }

Issue check_paths(const std::vector<std::vector<double>>& rows, std::size_t nodes, const char* key) {
  if (rows.size() != 1 && rows.size() != nodes)
    return issue(key, std::string(key) + ": expected 1 row or one per node (" + std::to_string(nodes) + "), got " +
                          std::to_string(rows.size()));
  for (const auto& r : rows) {
    if (r.empty()) return issue(key, std::string(key) + ": a path needs at least one tap");
    for (double v : r)
      if (!std::isfinite(v)) return issue(key, std::string(key) + ": taps must be finite");
  }
  return {};
}

/// The coupled plant's matrices: N² rows (l·N + k), each a finite path.
Issue check_matrix(const std::vector<std::vector<double>>& rows, std::size_t nodes, const char* key) {
  if (rows.size() != nodes * nodes)
    return issue(key, std::string(key) + ": expected N² = " + std::to_string(nodes * nodes) +
                          " rows (row l·N + k: speaker k -> mic l), got " + std::to_string(rows.size()));
  for (const auto& r : rows) {
    if (r.empty()) return issue(key, std::string(key) + ": a path needs at least one tap");
    for (double v : r)
      if (!std::isfinite(v)) return issue(key, std::string(key) + ": taps must be finite");
  }
  return {};
}

/// The coupled plant (SPEC §12) and filter.algorithm.
Issue check_coupled(const EngineConfig& c, SampleFormat f) {
  if (!c.coupled()) {
    if (c.algorithm != Algorithm::fxdmlms)
      return issue("filter.algorithm", std::string("filter.algorithm = ") + to_string(c.algorithm) +
                                           " needs a coupled plant (paths.secondary_matrix_file or [room])");
    return {};
  }
  if (c.mode == Mode::estimation)
    return issue("paths.secondary_matrix", "paths.secondary_matrix: the coupled plant is for ANC, not estimation");
  if (!c.secondary.empty() || !c.secondary_model.empty())
    return issue("paths.secondary_matrix",
                 "paths.secondary_matrix and paths.secondary (the decoupled plant) are both given; use one");
  if (c.mode == Mode::anc_offline && c.secondary_matrix.empty())
    return issue("paths.secondary_matrix", "paths.secondary_matrix is required for the coupled plant offline");
  if (!c.secondary_matrix.empty())
    if (Issue i = check_matrix(c.secondary_matrix, c.nodes, "paths.secondary_matrix")) return i;
  if (!c.secondary_model_matrix.empty())
    if (Issue i = check_matrix(c.secondary_model_matrix, c.nodes, "paths.secondary_model_matrix")) return i;
  if (f == SampleFormat::q15 && c.algorithm != Algorithm::fxdmlms && c.algorithm != Algorithm::none)
    return issue("filter.kernel", std::string("filter.kernel = q15 runs the coupled plant with fxdmlms or none, not ") +
                                      to_string(c.algorithm) + " (use f32 or f64)");
  if (c.strategy != Strategy::diffusion)
    return issue("network.strategy", "network.strategy: the coupled plant has its own controllers (filter.algorithm)");
  if (c.separate_slow_input)
    return issue("paths.secondary_matrix",
                 "paths.secondary_matrix: the coupled plant's slow channel is the shared reference's");
  if (!c.drop_links.empty()) return issue("network.drop_link", "network.drop_link: not with the coupled plant");
  return {};
}

Issue check_combination(const EngineConfig& c) {
  if (c.combination.nodes == 0) return {};
  if (c.combination.nodes != c.nodes)
    return issue("network.combination", "network: combination matrix size differs from network.nodes");
  for (std::size_t k = 0; k < c.nodes; ++k) {
    double sum = 0.0;
    for (std::size_t l = 0; l < c.nodes; ++l) {
      if (!(c.combination(l, k) >= 0.0))  // also NaN
        return issue("network.combination", "network: combination weights must be non-negative");
      sum += c.combination(l, k);
    }
    if (!(std::abs(sum - 1.0) <= 1e-9))
      return issue("network.combination", "network: combination matrix columns must sum to 1");
  }
  return {};
}

/// Q15: every tap of `rows` fits [-1, 1), named by key, node and tap.
Issue check_q15_taps(const std::vector<std::vector<double>>& rows, const char* key) {
  for (std::size_t k = 0; k < rows.size(); ++k)
    for (std::size_t i = 0; i < rows[k].size(); ++i) {
      bool ok = std::isfinite(rows[k][i]);
      if (ok) (void)dsp::to_q15(rows[k][i], ok);
      if (!ok) {
        const std::string where = rows.size() == 1 ? key : std::string(key) + " (node " + std::to_string(k) + ")";
        return issue(key, where + ": tap " + std::to_string(i) + " (" + std::to_string(rows[k][i]) +
                              ") does not fit Q15 [-1, 1); scale the path");
      }
    }
  return {};
}

/// Steps, ε and leakage: any finite non-negative value in floating point;
/// what Q15 can hold for the fixed-point engine, which also runs diffusion
/// only.
Issue check_format_limits(const EngineConfig& c, SampleFormat f) {
  if (f == SampleFormat::q15) {
    const auto step = [](const char* key, double v) -> Issue {
      if (!(v >= 0.0 && v < 1.0)) return issue(key, std::string(key) + " must be in [0, 1) for kernel q15");
      bool fits = true;
      (void)dsp::to_q15(v, fits);
      if (!fits) return issue(key, std::string(key) + " rounds to 1.0 in Q15 (must be < 1 - 2^-16 for kernel q15)");
      return {};
    };
    if (Issue i = step("filter.mu_fast", c.mu_fast)) return i;
    if (Issue i = step("filter.mu_slow", c.mu_slow)) return i;
    if (!(c.epsilon > 0.0 && c.epsilon < 1e6))
      return issue("filter.epsilon", "filter.epsilon must be in (0, 1e6) for kernel q15");
    if (!(c.leakage >= 0.0 && c.leakage < 1.0))
      return issue("filter.leakage", "filter.leakage must be in [0, 1) for kernel q15");
    if (c.strategy != Strategy::diffusion)
      return issue("network.strategy", "network.strategy: only diffusion is supported by kernel q15");
    return {};
  }
  const auto non_negative = [](const char* key, double v) -> Issue {
    if (!(v >= 0.0)) return issue(key, std::string(key) + " must be >= 0");
    if (!std::isfinite(v)) return issue(key, std::string(key) + " must be finite");
    return {};
  };
  if (Issue i = non_negative("filter.mu_fast", c.mu_fast)) return i;
  if (Issue i = non_negative("filter.mu_slow", c.mu_slow)) return i;
  if (!(c.epsilon > 0.0)) return issue("filter.epsilon", "filter.epsilon must be > 0");
  if (!std::isfinite(c.epsilon)) return issue("filter.epsilon", "filter.epsilon must be finite");
  if (Issue i = non_negative("filter.leakage", c.leakage)) return i;
  if (c.leakage * std::max(c.mu_fast, c.mu_slow) >= 1.0)
    return issue("filter.leakage",
                 "filter.leakage times the step size must be < 1 (the weights would be flipped each update)");
  return {};
}

/// [online_model] and the plant's change ([path_change]).
Issue check_online(const EngineConfig& c, SampleFormat f) {
  const OnlineModelConfig& o = c.online;
  if (o.enabled()) {
    if (f == SampleFormat::q15)
      return issue("online_model.method", "online_model.method: online modelling runs in f32 or f64, not q15");
    if (c.mode == Mode::estimation)
      return issue("online_model.method", "online_model.method: online modelling is for ANC, not estimation");
    if (c.coupled())
      return issue("online_model.method",
                   "online_model.method: the coupled plant keeps its identified cross paths (no online modelling)");
    std::size_t model = 0;
    for (const auto& r : c.secondary_model.empty() ? c.secondary : c.secondary_model) model = std::max(model, r.size());
    if (o.taps != 0 && o.taps < model)
      return issue("online_model.taps", "online_model.taps (" + std::to_string(o.taps) +
                                            ") must be >= the initial model's length (" + std::to_string(model) + ")");
    if (o.taps > (std::size_t{1} << 16)) return issue("online_model.taps", "online_model.taps must be <= 65536");
    const auto positive = [](const char* key, double v) -> Issue {
      if (!(v > 0.0) || !std::isfinite(v)) return issue(key, std::string(key) + " must be finite and > 0");
      return {};
    };
    const auto non_negative = [](const char* key, double v) -> Issue {
      if (!(v >= 0.0) || !std::isfinite(v)) return issue(key, std::string(key) + " must be finite and >= 0");
      return {};
    };
    if (Issue i = positive("online_model.noise_rms", o.noise_rms)) return i;
    if (Issue i = non_negative("online_model.noise_rms_min", o.noise_rms_min)) return i;
    if (o.noise_rms_min > o.noise_rms)
      return issue("online_model.noise_rms_min", "online_model.noise_rms_min must be <= online_model.noise_rms");
    if (!std::isfinite(o.noise_ratio_db))
      return issue("online_model.noise_ratio_db", "online_model.noise_ratio_db must be finite");
    if (Issue i = non_negative("online_model.mu", o.mu)) return i;
    if (Issue i = non_negative("online_model.mu_min", o.mu_min)) return i;
    if (Issue i = non_negative("online_model.mu_max", o.mu_max)) return i;
    if (o.mu_min > o.mu_max) return issue("online_model.mu_min", "online_model.mu_min must be <= online_model.mu_max");
    if (o.normalized && (o.mu >= 2.0 || o.mu_max >= 2.0))
      return issue("online_model.mu", "online_model.mu and mu_max must be < 2 with normalized = true (NLMS)");
    if (!(o.smoothing >= 0.0 && o.smoothing < 1.0))
      return issue("online_model.smoothing", "online_model.smoothing must be in [0, 1)");
  }
  if (c.plant_change.enabled()) {
    if (c.mode != Mode::anc_offline || c.coupled())
      return issue("path_change.at", "path_change: only the simulated decoupled plant (anc_offline) can change");
    if (f == SampleFormat::q15) return issue("path_change.at", "path_change: runs in f32 or f64, not q15");
    if (Issue i = check_paths(c.plant_change.secondary, c.nodes, "path_change.secondary")) return i;
  }
  return {};
}

}  // namespace

std::optional<ConfigIssue> find_config_issue(const EngineConfig& c, SampleFormat f) {
  if (c.nodes < 1) return issue("network.nodes", "network.nodes must be >= 1");
  if (c.fast_taps < 1) return issue("filter.fast_taps", "filter.fast_taps must be >= 1");
  if (Issue i = check_format_limits(c, f)) return i;
  if (c.combine_every < 1) return issue("network.combine_every", "network.combine_every must be >= 1");
  if (c.decimation < 1) return issue("rates.decimation", "rates.decimation must be >= 1");
  // The Q15 weight headroom; checked for every format, so that a file does
  // not become invalid by switching filter.kernel to q15.
  if (c.q15_post_shift < 0 || c.q15_post_shift > dsp::kQ15MaxPostShift)
    return issue("filter.post_shift", "filter.post_shift must be in 0.." + std::to_string(dsp::kQ15MaxPostShift));
  if (c.phase >= c.decimation)
    return issue("rates.phase", "rates.phase must be < rates.decimation (" + std::to_string(c.decimation) + ")");
  for (double v : c.decimator_coeffs)
    if (!std::isfinite(v)) return issue("rates.decimator_coeffs", "rates.decimator_coeffs must be finite");
  if (Issue i = check_combination(c)) return i;
  for (const DroppedLink& d : c.drop_links) {
    if (d.node >= c.nodes || d.neighbour >= c.nodes || d.node == d.neighbour)
      return issue("network.drop_link", "network.drop_link: [" + std::to_string(d.node) + ", " +
                                            std::to_string(d.neighbour) + ", " + std::to_string(d.step) +
                                            "] must name two different nodes < network.nodes");
    if (c.strategy != Strategy::diffusion)
      return issue("network.drop_link", "network.drop_link: only with network.strategy = diffusion");
  }
  if (Issue i = check_coupled(c, f)) return i;
  if (Issue i = check_online(c, f)) return i;
  if (c.mode == Mode::anc_offline && c.secondary.empty() && !c.coupled())
    return issue("paths.secondary", "paths.secondary is required for ANC with a simulated plant");
  if (!c.secondary.empty())
    if (Issue i = check_paths(c.secondary, c.nodes, "paths.secondary")) return i;
  if (!c.secondary_model.empty())
    if (Issue i = check_paths(c.secondary_model, c.nodes, "paths.secondary_model")) return i;
  if (c.mode == Mode::anc_live && c.secondary_model.empty() && c.secondary.empty() && !c.coupled())
    return issue("paths.secondary_model", "paths.secondary_model is required for live ANC");
  if (!(c.watchdog_output_limit > 0.0) || !std::isfinite(c.watchdog_output_limit))
    return issue("filter.output_limit", "filter.output_limit must be finite and > 0");
  if (f == SampleFormat::q15 && c.watchdog_output_limit < 0x1p-15)
    return issue("filter.output_limit",
                 "filter.output_limit must be at least 1 LSB (2^-15) for filter.kernel = \"q15\"");
  if (!(c.watchdog_weight_limit > 0.0) || !std::isfinite(c.watchdog_weight_limit))
    return issue("", "the watchdog's weight limit must be finite and > 0");
  if (f == SampleFormat::q15) {  // the paths the mode uses: the model (filtered-x), the plant (offline)
    if (Issue i = check_q15_taps({c.decimator_coeffs}, "rates.decimator_coeffs")) return i;
    const bool own_model = !c.secondary_model.empty();
    if (c.mode != Mode::estimation)
      if (Issue i = check_q15_taps(own_model ? c.secondary_model : c.secondary,
                                   own_model ? "paths.secondary_model" : "paths.secondary"))
        return i;
    if (c.mode == Mode::anc_offline)
      if (Issue i = check_q15_taps(c.secondary, "paths.secondary")) return i;
    // The coupled plant (fxdmlms, none): the model's own paths, the whole plant.
    const bool own_matrix = !c.secondary_model_matrix.empty();
    if (c.coupled())
      if (Issue i = check_q15_taps(own_matrix ? c.secondary_model_matrix : c.secondary_matrix,
                                   own_matrix ? "paths.secondary_model_matrix" : "paths.secondary_matrix"))
        return i;
    if (c.coupled() && c.mode == Mode::anc_offline)
      if (Issue i = check_q15_taps(c.secondary_matrix, "paths.secondary_matrix")) return i;
  }
  return {};
}

void validate_config(const EngineConfig& c, SampleFormat f) {
  if (auto i = find_config_issue(c, f)) throw std::invalid_argument(i->message);
}

}  // namespace anc
