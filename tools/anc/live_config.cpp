// SPDX-License-Identifier: Apache-2.0
#include "live_config.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "anc/engine/validate.hpp"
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
    s.matrix = t.boolean("matrix").value_or(s.matrix);
    t.reject_unknown();
  }
  root.erase("live");
  root.erase("identify");

  // The coupled plant (SPEC §12): live, the room is the plant (anc plant),
  // so only its model ŝ_lk is given, N² rows (paths.secondary_model_matrix*
  // or a model file of N² rows).
  std::vector<std::vector<double>> model_matrix;
  if (toml::table* paths_in = root["paths"].as_table()) {
    for (const char* key : {"secondary_matrix", "secondary_matrix_file"})
      if (paths_in->contains(key))
        throw io::ConfigError(path + ": paths." + key +
                              " is the coupled plant, which is not used live (the room is the plant); give its "
                              "model, paths.secondary_model_matrix_file");
    io::TomlSection m(paths_in, "paths", path);
    model_matrix = io::taps_entry(m, "secondary_model_matrix", "secondary_model_matrix_file", base);
    paths_in->erase("secondary_model_matrix");
    paths_in->erase("secondary_model_matrix_file");
  }
  if (root.contains("room"))
    throw io::ConfigError(path +
                          ": [room] is not used live (the room is the plant: give it to anc plant, and the model "
                          "ŝ_lk here)");

  // io::parse_config requires the plant's secondary path, which a live run
  // does not have (the room is the plant): put a placeholder in and drop it.
  // With a coupled model the placeholder is the decoupled plant, which
  // filter.algorithm (anything but fxdmlms needs a coupled plant) must not
  // see: it is checked once the model is in place.
  bool placeholder = false;
  std::string algorithm;
  if (toml::table* f = root["filter"].as_table())
    if (const auto a = f->get_as<std::string>("algorithm")) {
      algorithm = a->get();
      f->erase("algorithm");
    }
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
  if (c.secondary_model.empty() && !model_matrix.empty()) {
    c.secondary_model_matrix = std::move(model_matrix);
  } else if (c.nodes > 1 && c.secondary_model.size() == c.nodes * c.nodes) {
    c.secondary_model_matrix = std::move(c.secondary_model);  // N² rows: the coupled model (anc identify, matrix)
    c.secondary_model.clear();
  }
  if (!c.secondary_model.empty() && c.secondary_model.size() != 1 && c.secondary_model.size() != c.nodes)
    throw io::ConfigError(model_name + ": the secondary-path model has " + std::to_string(c.secondary_model.size()) +
                          " rows; expected 1 or network.nodes = " + std::to_string(c.nodes) + " (or N² = " +
                          std::to_string(c.nodes * c.nodes) + ", the coupled plant's ŝ_lk, row l·N + k)");
  check_float_taps(c.secondary_model, model_name, "the secondary-path model");
  check_float_taps(c.secondary_model_matrix, model_name, "the coupled secondary-path model");
  if (!algorithm.empty()) {
    try {
      c.algorithm = parse_algorithm(algorithm);
    } catch (const std::invalid_argument&) {
      throw io::ConfigError(path + ": filter.algorithm must be one of fxdmlms, adfxlms, multichannel, none");
    }
  }
  // No model at all (anc identify, or anc live that then asks for one): nothing to check it against.
  const bool model = c.coupled() || !c.secondary_model.empty();
  if (model && c.algorithm != Algorithm::fxdmlms && !c.coupled())
    throw io::ConfigError(path + ": filter.algorithm = " + std::string(to_string(c.algorithm)) +
                          " needs the coupled plant's model (N² rows: paths.secondary_model_matrix_file, or "
                          "--secondary-model from `anc identify` with identify.matrix = true)");
  if (c.coupled())
    if (const auto issue = find_config_issue(c, SampleFormat::floating))
      throw io::ConfigError(model_name + ": " + issue->message);
  return lc;
}

}  // namespace anc::cli
