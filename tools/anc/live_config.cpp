// SPDX-License-Identifier: Apache-2.0
#include "live_config.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "anc/io/taps_file.hpp"
#include "anc/io/toml_section.hpp"

namespace anc::cli {
namespace {

std::string resolve(const std::string& file, const std::filesystem::path& base) {
  std::filesystem::path p(file);
  if (p.is_relative()) p = base / p;
  return p.string();
}

}  // namespace

void check_float_taps(const std::vector<std::vector<double>>& rows, const std::string& file, const std::string& what) {
  constexpr double kFloatMax = static_cast<double>(std::numeric_limits<float>::max());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t i = 0; i < rows[r].size(); ++i) {
      const double v = rows[r][i];
      if (std::abs(v) <= kFloatMax) continue;
      std::ostringstream m;
      m << file << ": " << what << ", row " << r + 1 << " tap " << i + 1 << " = " << v
        << " is beyond the range of a 32-bit float (the live kernel is f32; scale it)";
      throw io::ConfigError(m.str());
    }
}

LiveConfig load_live_config(const std::string& path, const std::string& model_override) {
  toml::table root = io::parse_toml_file(path);
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  for (const char* t : {"live", "identify"})
    if (root.contains(t) && !root[t].is_table())
      throw io::ConfigError(path + ": " + t + " must be a table ([" + t + "])");

  LiveConfig lc;
  {
    io::TomlSection t(root["live"].as_table(), "live", path);
    LiveSettings& s = lc.live;
    s.device = t.string("device", s.device);
    s.client_name = t.string("client_name", s.client_name);
    if (s.client_name.empty()) t.fail("client_name", "must not be empty");
    s.frames_per_block = static_cast<std::size_t>(t.integer("frames_per_block", 0, 0, 8192));
    s.warmup_seconds = t.number("warmup_seconds", s.warmup_seconds, 0.0, false, 3600.0);
    s.status_interval = t.number("status_interval", s.status_interval, 0.01, false, 60.0);
    s.telemetry_interval = t.number("telemetry_interval", s.telemetry_interval, 0.001, false, 60.0);
    s.mu_step = t.number("mu_step", s.mu_step, 1.0, true, 100.0);
    s.secondary_model_file = t.string("secondary_model_file", "");
    SupervisorSettings& v = s.supervisor;
    v.enabled = t.boolean("supervise").value_or(v.enabled);
    v.divergence_db = t.number("divergence_db", v.divergence_db, 0.0, true, 100.0);
    v.window_seconds = t.number("divergence_window", v.window_seconds, 0.01, false, 60.0);
    v.flush_seconds = t.number("recovery_flush", v.flush_seconds, 0.0, false, 60.0);
    v.backoff = t.number("mu_backoff", v.backoff, 0.0, true, 1.0);
    if (!(v.backoff < 1.0)) t.fail("mu_backoff", "must be < 1");
    v.max_recoveries =
        static_cast<std::size_t>(t.integer("max_recoveries", static_cast<std::int64_t>(v.max_recoveries), 0, 1000));
    t.reject_unknown();
  }
  {
    io::TomlSection t(root["identify"].as_table(), "identify", path);
    IdentifySettings& s = lc.identify;
    s.client_name = t.string("client_name", s.client_name);
    if (s.client_name.empty()) t.fail("client_name", "must not be empty");
    s.seconds = t.number("seconds", s.seconds, 0.0, true, 3600.0);
    s.level = t.number("level", s.level, 0.0, true, 1.0);
    s.taps = static_cast<std::size_t>(t.integer("taps", static_cast<std::int64_t>(s.taps), 1, 65536));
    s.mu = t.number("mu", s.mu, 0.0, true, 1.0);
    s.mu_final = t.number("mu_final", s.mu_final, 0.0, true, 1.0);
    s.seed = static_cast<std::uint64_t>(t.integer("seed", 1, 0));
    t.reject_unknown();
  }
  root.erase("live");
  root.erase("identify");

  // The coupled plant (SPEC §12) is offline only for now.
  const toml::table* paths_in = root["paths"].as_table();
  const bool matrix =
      paths_in && (paths_in->contains("secondary_matrix") || paths_in->contains("secondary_matrix_file") ||
                   paths_in->contains("secondary_model_matrix") || paths_in->contains("secondary_model_matrix_file"));
  if (matrix || root.contains("room"))
    throw io::ConfigError(path + ": anc live does not run the coupled plant (paths.secondary_*matrix*, [room]) yet");

  // io::parse_config requires the plant's secondary path, which a live run
  // does not have (the room is the plant): put a placeholder in and drop it.
  bool placeholder = false;
  if (!root.contains("paths")) root.insert("paths", toml::table{});
  if (toml::table* p = root["paths"].as_table()) {
    if (!p->contains("secondary") && !p->contains("secondary_file")) {
      p->insert("secondary", toml::array{1.0});
      placeholder = true;
    }
  }
  std::ostringstream text;
  text << root;
  lc.run = io::parse_config(text.str(), path);
  EngineConfig& c = lc.run.engine;
  if (lc.run.kernel != io::Kernel::f32)
    throw io::ConfigError(path + ": filter.kernel = \"" + to_string(lc.run.kernel) +
                          "\": anc live runs the f32 kernel only");
  if (!lc.run.primary.empty())
    throw io::ConfigError(path + ": paths.primary is not used live (the room is the primary path)");
  if (lc.run.sample_rate) lc.sample_rate = *lc.run.sample_rate;

  c.mode = Mode::anc_live;
  if (c.secondary_model.empty() && !placeholder) c.secondary_model = c.secondary;
  c.secondary.clear();
  std::string model_file = model_override;
  if (model_file.empty() && !lc.live.secondary_model_file.empty())
    model_file = resolve(lc.live.secondary_model_file, base);
  if (!model_file.empty()) c.secondary_model = io::read_taps_file(model_file);
  lc.model_file = model_file;
  const std::string model_name = model_file.empty() ? path : model_file;
  if (!c.secondary_model.empty() && c.secondary_model.size() != 1 && c.secondary_model.size() != c.nodes)
    throw io::ConfigError(model_name + ": the secondary-path model has " + std::to_string(c.secondary_model.size()) +
                          " rows; expected 1 or network.nodes = " + std::to_string(c.nodes));
  check_float_taps(c.secondary_model, model_name, "the secondary-path model");
  return lc;
}

}  // namespace anc::cli
