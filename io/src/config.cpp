// SPDX-License-Identifier: Apache-2.0
#include "anc/io/config.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <span>
#include <sstream>
#include <string_view>

#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_lms.hpp"
#include "anc/engine/validate.hpp"
#include "anc/io/text_file.hpp"
#include "anc/io/toml_section.hpp"

namespace anc::io {
namespace {

// The keys each table accepts. The parser reads exactly these (TomlSection
// checks it both ways) and config_keys() publishes them, so a key added here
// is a key that docs/configuration.md must document (test_config_docs).
constexpr std::string_view kAudioKeys[] = {"sample_rate", "block_size"};
constexpr std::string_view kRatesKeys[] = {"decimation", "phase", "decimator_taps", "decimator_coeffs"};
constexpr std::string_view kNetworkKeys[] = {"nodes", "topology",    "radius",        "seed",
                                             "edges", "combination", "combine_every", "drop_link"};
constexpr std::string_view kFilterKeys[] = {"kernel",     "fast_taps",    "slow_taps", "mu_fast",  "mu_slow",
                                            "normalized", "epsilon",      "leakage",   "update",   "post_shift",
                                            "layout",     "output_limit", "mode",      "algorithm"};
constexpr std::string_view kTransportKeys[] = {"kind",
                                               "endpoints",
                                               "base_port",
                                               "sync",
                                               "timeout_ms",
                                               "max_staleness",
                                               "heartbeat_ms",
                                               "drop",
                                               "delay",
                                               "seed",
                                               "fault_exit_at_step",
                                               "fault_node",
                                               "pace",
                                               "curve_secret_key",
                                               "curve_public_keys"};
constexpr std::string_view kPathsKeys[] = {"secondary",
                                           "secondary_file",
                                           "secondary_model",
                                           "secondary_model_file",
                                           "primary",
                                           "primary_file",
                                           "secondary_matrix",
                                           "secondary_matrix_file",
                                           "secondary_model_matrix",
                                           "secondary_model_matrix_file"};
constexpr std::string_view kOnlineKeys[] = {"method",         "taps", "noise_rms",  "noise_rms_min", "schedule",
                                            "noise_ratio_db", "mu",   "normalized", "mu_min",        "mu_max",
                                            "smoothing",      "seed", "refilter"};
constexpr std::string_view kPathChangeKeys[] = {"at", "delay", "gain", "secondary"};
constexpr std::string_view kRoomKeys[] = {"size", "beta",         "order",          "source",        "speakers",
                                          "mics", "primary_taps", "secondary_taps", "primary_delay", "coupling"};

struct TableKeys {
  std::string_view table;
  std::span<const std::string_view> keys;
};
constexpr TableKeys kTables[] = {
    {"audio", kAudioKeys},   {"rates", kRatesKeys},         {"network", kNetworkKeys},
    {"filter", kFilterKeys}, {"paths", kPathsKeys},         {"transport", kTransportKeys},
    {"room", kRoomKeys},     {"online_model", kOnlineKeys}, {"path_change", kPathChangeKeys}};

std::span<const std::string_view> keys_of(std::string_view table) {
  for (const TableKeys& t : kTables)
    if (t.table == table) return t.keys;
  throw std::logic_error("config: no key list for table " + std::string(table));
}

void check_rows(TomlSection& s, const std::string& key, const std::vector<std::vector<double>>& rows,
                std::size_t nodes) {
  if (rows.empty()) return;
  if (rows.size() != 1 && rows.size() != nodes)
    s.fail(key, "must have 1 row or one per node (" + std::to_string(nodes) + "), got " + std::to_string(rows.size()));
}

}  // namespace

Kernel parse_kernel(const std::string& name) {
  if (name == "f32") return Kernel::f32;
  if (name == "f64") return Kernel::f64;
  if (name == "q15") return Kernel::q15;
  throw std::invalid_argument("unknown kernel '" + name + "' (f32, f64, q15)");
}

const char* to_string(Kernel k) {
  switch (k) {
    case Kernel::f32:
      return "f32";
    case Kernel::f64:
      return "f64";
    case Kernel::q15:
      return "q15";
  }
  return "?";
}

namespace {

/// The document, with only known tables at the top level.
toml::table parse_root(std::string_view text, const std::string& name) {
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
        << printable(e.description(), 200);
    throw ConfigError(msg.str());
  }
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (std::none_of(std::begin(kTables), std::end(kTables), [&](const TableKeys& t) { return t.table == key; }))
      throw ConfigError(name + ": unknown key " + printable(key));
    if (!v.is_table()) throw ConfigError(name + ": " + printable(key) + " must be a table ([" + printable(key) + "])");
  }
  return root;
}

void read_audio(TomlSection& audio, RunConfig& rc) {
  if (const auto sr = audio.number("sample_rate")) {
    if (!(*sr > 0.0)) audio.fail("sample_rate", "must be > 0");
    rc.sample_rate = *sr;
  }
  rc.block_size = audio.count("block_size", 64, 1);
  if (rc.block_size > (std::size_t{1} << 20)) audio.fail("block_size", "must be <= 1048576");
  audio.reject_unknown();
}

void read_rates(TomlSection& rates, EngineConfig& c) {
  c.decimation = rates.count("decimation", 2, 1);
  c.phase = rates.count("phase", 0, 0);
  c.decimator_taps = rates.count("decimator_taps", 0, 1);
  if (const auto coeffs = rates.rows("decimator_coeffs")) {
    if (coeffs->size() != 1) rates.fail("decimator_coeffs", "must be one array of numbers");
    c.decimator_coeffs = (*coeffs)[0];
    if (rates.has("decimator_taps")) rates.fail("decimator_taps", "and rates.decimator_coeffs are both given; use one");
  }
  rates.reject_unknown();
}

/// network.edges: [a, b] pairs of node indices (only with topology = "explicit").
std::vector<std::pair<std::uint32_t, std::uint32_t>> read_edges(TomlSection& net, std::size_t n, Topology topology) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  if (const toml::node* en = net.get("edges")) {
    const toml::array* a = en->as_array();
    if (!a) net.fail("edges", "must be an array of [a, b] pairs");
    for (const toml::node& e : *a) {
      const toml::array* p = e.as_array();
      if (!p || p->size() != 2 || !(*p)[0].is_integer() || !(*p)[1].is_integer())
        net.fail("edges", "must be an array of [a, b] pairs of node indices");
      const std::int64_t i = (*p)[0].as_integer()->get(), j = (*p)[1].as_integer()->get();
      if (i < 0 || j < 0 || i >= static_cast<std::int64_t>(n) || j >= static_cast<std::int64_t>(n))
        net.fail("edges", "has an index outside 0.." + std::to_string(n - 1));
      if (i == j) net.fail("edges", "has a self-loop [" + std::to_string(i) + ", " + std::to_string(j) + "]");
      edges.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
    }
    if (topology != Topology::explicit_edges) net.fail("edges", "is only used with topology = \"explicit\"");
  } else if (topology == Topology::explicit_edges && n > 1) {
    net.fail("edges", "is required with topology = \"explicit\"");
  }
  return edges;
}

/// network.drop_link: [k, l, step] triples (tests only; SPEC §13).
std::vector<DroppedLink> read_drop_links(TomlSection& net, std::size_t n) {
  std::vector<DroppedLink> out;
  const toml::node* dn = net.get("drop_link");
  if (!dn) return out;
  const toml::array* a = dn->as_array();
  if (!a) net.fail("drop_link", "must be an array of [node, neighbour, step] triples");
  for (const toml::node& e : *a) {
    const toml::array* t = e.as_array();
    if (!t || t->size() != 3 || !(*t)[0].is_integer() || !(*t)[1].is_integer() || !(*t)[2].is_integer())
      net.fail("drop_link", "must be an array of [node, neighbour, step] triples of integers");
    const std::int64_t k = (*t)[0].as_integer()->get(), l = (*t)[1].as_integer()->get(),
                       m = (*t)[2].as_integer()->get();
    const auto nn = static_cast<std::int64_t>(n);
    if (k < 0 || l < 0 || k >= nn || l >= nn || k == l || m < 0)
      net.fail("drop_link", "needs two different nodes in 0.." + std::to_string(n - 1) + " and a step >= 0");
    out.push_back({static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(l), static_cast<std::uint64_t>(m)});
  }
  return out;
}

/// [transport]: networked nodes (anc node, anc cluster).
void read_transport(TomlSection& t, const std::string& name, RunConfig& rc) {
  TransportSettings& ts = rc.transport;
  ts.kind = t.string("kind", "inproc");
  if (ts.kind != "inproc" && ts.kind != "zeromq") t.fail("kind", "must be inproc or zeromq");
  ts.endpoints = t.strings("endpoints", {});
  if (!ts.endpoints.empty() && ts.endpoints.size() != rc.engine.nodes)
    t.fail("endpoints", "must have one endpoint per node (" + std::to_string(rc.engine.nodes) + ")");
  ts.base_port = static_cast<int>(t.integer("base_port", 6000, 1, 65535 - static_cast<std::int64_t>(rc.engine.nodes)));
  if (!ts.endpoints.empty() && t.has("base_port"))
    t.fail("base_port", "and transport.endpoints are both given; use one");
  ts.sync = t.string("sync", "lockstep");
  if (ts.sync != "lockstep" && ts.sync != "latest") t.fail("sync", "must be lockstep or latest");
  ts.timeout_ms = static_cast<int>(t.integer("timeout_ms", 2000, 1, 3600000));
  ts.max_staleness = static_cast<std::size_t>(t.integer("max_staleness", 2, 0, 1 << 20));
  ts.heartbeat_ms = static_cast<int>(t.integer("heartbeat_ms", 100, 1, 3600000));
  if (ts.heartbeat_ms >= ts.timeout_ms) t.fail("heartbeat_ms", "must be < transport.timeout_ms");
  ts.drop = t.number("drop", 0.0, 0.0, false, 1.0);
  ts.delay = static_cast<std::size_t>(t.integer("delay", 0, 0, 1 << 16));
  ts.seed = static_cast<std::uint64_t>(t.integer("seed", 1, 0));
  ts.fault_exit_at_step = t.integer("fault_exit_at_step", -1, -1);
  ts.fault_node = t.integer("fault_node", -1, -1, static_cast<std::int64_t>(rc.engine.nodes) - 1);
  ts.pace = t.number("pace", 0.0, 0.0, false, 1000.0);
  // CURVE: file names relative to the configuration file's directory.
  const std::filesystem::path base = std::filesystem::path(name).parent_path();
  const auto file = [&](const char* key) {
    const std::string v = t.string(key, "");
    if (t.has(key) && v.empty()) t.fail(key, "must name a file");
    return v.empty() ? v : (base / v).string();
  };
  ts.curve_secret_key = file("curve_secret_key");
  ts.curve_public_keys = file("curve_public_keys");
  if (ts.curve_secret_key.empty() != ts.curve_public_keys.empty())
    t.fail(ts.curve_secret_key.empty() ? "curve_public_keys" : "curve_secret_key",
           "needs transport." + std::string(ts.curve_secret_key.empty() ? "curve_secret_key" : "curve_public_keys") +
               " too (CURVE takes both)");
  t.reject_unknown();
}

/// [network]: the node count, the graph and its combination matrix.
void read_network(TomlSection& net, const std::string& name, RunConfig& rc) {
  EngineConfig& c = rc.engine;
  const auto nodes = net.integer("nodes");
  if (!nodes) throw ConfigError(name + ": network.nodes is required");
  if (*nodes < 1) net.fail("nodes", "must be >= 1");
  if (*nodes > 4096) net.fail("nodes", "must be <= 4096");
  c.nodes = static_cast<std::size_t>(*nodes);
  const std::size_t n = c.nodes;
  try {
    rc.topology = parse_topology(net.string("topology").value_or("ring"));
  } catch (const std::invalid_argument&) {
    net.fail("topology", "must be one of ring, line, star, full, geometric, explicit");
  }
  const double radius = net.number("radius").value_or(0.45);
  if (!(radius > 0.0)) net.fail("radius", "must be > 0");
  const auto seed = net.integer("seed").value_or(1);
  if (seed < 0) net.fail("seed", "must be >= 0");
  const auto edges = read_edges(net, n, rc.topology);
  try {
    rc.combination = parse_combination(net.string("combination").value_or("metropolis"));
  } catch (const std::invalid_argument&) {
    net.fail("combination", "must be one of metropolis, uniform, relative_degree, none");
  }
  c.combine_every = net.count("combine_every", 1, 1);
  c.drop_links = read_drop_links(net, n);
  net.reject_unknown();
  try {
    switch (rc.topology) {
      case Topology::ring:
        rc.graph = make_ring(n);
        break;
      case Topology::line:
        rc.graph = make_line(n);
        break;
      case Topology::star:
        rc.graph = make_star(n);
        break;
      case Topology::full:
        rc.graph = make_full(n);
        break;
      case Topology::geometric:
        rc.graph = make_geometric(n, radius, static_cast<std::uint64_t>(seed));
        break;
      case Topology::explicit_edges:
        rc.graph = make_explicit(n, edges);
        break;
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(name + ": " + e.what());  // the messages name their network.* key
  }
  c.combination = combination_matrix(rc.graph, rc.combination);
}

/// filter.update, filter.post_shift and filter.layout (the choices).
void read_filter_modes(TomlSection& filter, RunConfig& rc) {
  EngineConfig& c = rc.engine;
  const std::string u = filter.string("update").value_or("every_sample");
  if (u == "every_sample") {
    c.update = Update::every_sample;
  } else if (u == "slow_rate") {
    c.update = Update::slow_rate;
  } else {
    filter.fail("update", "must be every_sample or slow_rate");
  }
  // The range is validate_config's (clamped here only to fit an int).
  const auto ps = filter.integer("post_shift").value_or(kDefaultPostShift);
  rc.post_shift = static_cast<int>(std::clamp<std::int64_t>(ps, -1, dsp::kQ15MaxPostShift + 1));
  c.q15_post_shift = rc.post_shift;
  try {  // the optimized path's layout (f32, f64; the Q15 engine has one), or the reference path
    const std::string layout = filter.string("layout").value_or("auto");
    c.reference = layout == "reference";
    c.layout = parse_layout(c.reference ? "auto" : layout);
  } catch (const std::invalid_argument&) {
    filter.fail("layout", "must be auto, lanes, taps or reference");
  }
}

void read_filter(TomlSection& filter, RunConfig& rc) {
  EngineConfig& c = rc.engine;
  try {
    rc.kernel = parse_kernel(filter.string("kernel").value_or("f32"));
  } catch (const std::invalid_argument&) {
    filter.fail("kernel", "must be one of f32, f64, q15");
  }
  c.fast_taps = filter.count("fast_taps", 16, 1);
  c.slow_taps = filter.count("slow_taps", 8, 0);
  c.mu_fast = filter.number("mu_fast").value_or(0.005);
  c.mu_slow = filter.number("mu_slow").value_or(0.005);
  c.normalized = filter.boolean("normalized").value_or(false);
  c.epsilon = filter.number("epsilon").value_or(1e-6);
  c.leakage = filter.number("leakage").value_or(0.0);
  // 0 dBFS: a configuration describes signals in full-scale units (files,
  // sound cards), unlike the engine's own default for simulations.
  c.watchdog_output_limit = filter.number("output_limit").value_or(1.0);
  if (rc.kernel == Kernel::q15 && c.watchdog_output_limit > 1.0)
    filter.fail("output_limit", "must be <= 1 (full scale) for filter.kernel = \"q15\"");
  const std::string mode = filter.string("mode").value_or("anc");
  if (mode == "anc") {
    c.mode = Mode::anc_offline;
  } else if (mode == "estimation") {
    c.mode = Mode::estimation;
  } else {
    filter.fail("mode", "must be anc or estimation");
  }
  try {
    c.algorithm = parse_algorithm(filter.string("algorithm").value_or("fxdmlms"));
  } catch (const std::invalid_argument&) {
    filter.fail("algorithm", "must be one of fxdmlms, adfxlms, multichannel, none");
  }
  read_filter_modes(filter, rc);
  filter.reject_unknown();
}

/// A point [x, y, z] inside the room.
std::array<double, 3> read_point(TomlSection& room, const std::string& key, const std::vector<double>& row,
                                 const std::array<double, 3>& size) {
  if (row.size() != 3) room.fail(key, "must be [x, y, z] in m");
  for (std::size_t a = 0; a < 3; ++a)
    if (!(row[a] >= 0.0 && row[a] <= size[a])) room.fail(key, "must lie inside room.size");
  return {row[0], row[1], row[2]};
}

}  // namespace

RoomSettings read_room_settings(TomlSection& room, std::size_t nodes) {
  RoomSettings r;
  if (const auto sz = room.rows("size")) {
    if (sz->size() != 1 || (*sz)[0].size() != 3) room.fail("size", "must be [Lx, Ly, Lz] in m");
    for (std::size_t a = 0; a < 3; ++a) {
      r.size[a] = (*sz)[0][a];
      if (!(r.size[a] > 0.0 && r.size[a] <= 1000.0)) room.fail("size", "lengths must be in (0, 1000] m");
    }
  }
  r.beta = room.number("beta", 0.5, 0.0, false, 1.0);
  r.order = static_cast<std::size_t>(room.integer("order", 2, 0, 32));
  if (const auto src = room.rows("source")) {
    if (src->size() != 1) room.fail("source", "must be [x, y, z] in m");
    r.source = read_point(room, "source", (*src)[0], r.size);
  }
  const std::size_t n = nodes;
  for (const char* key : {"speakers", "mics"}) {
    const auto pts = room.rows(key);
    if (!pts) continue;
    if (pts->size() != n) room.fail(key, "must have one [x, y, z] per node (" + std::to_string(n) + ")");
    auto& out = std::string(key) == "speakers" ? r.speakers : r.mics;
    for (const auto& p : *pts) out.push_back(read_point(room, key, p, r.size));
  }
  r.primary_taps = room.count("primary_taps", 512, 1);
  r.secondary_taps = room.count("secondary_taps", 512, 1);
  r.primary_delay = static_cast<std::size_t>(room.integer("primary_delay", 0, 0, 65536));
  r.coupling = room.number("coupling", 1.0, 0.0, false, 1.0);
  return r;
}

namespace {

/// [room]: the image-source model (SPEC §12).
void read_room(TomlSection& room, bool present, RunConfig& rc) {
  const RoomSettings r = read_room_settings(room, rc.engine.nodes);
  room.reject_unknown();
  if (!present) return;
  if (!rc.sample_rate) room.fail("size", "needs audio.sample_rate (the room's responses are sampled at it)");
  rc.room = r;
}

void read_paths(TomlSection& paths, const std::string& name, RunConfig& rc) {
  EngineConfig& c = rc.engine;
  const std::filesystem::path base = std::filesystem::path(name).parent_path();
  c.secondary = taps_entry(paths, "secondary", "secondary_file", base, &rc.taps_files);
  c.secondary_model = taps_entry(paths, "secondary_model", "secondary_model_file", base, &rc.taps_files);
  rc.primary = taps_entry(paths, "primary", "primary_file", base, &rc.taps_files);
  c.secondary_matrix = taps_entry(paths, "secondary_matrix", "secondary_matrix_file", base, &rc.taps_files);
  c.secondary_model_matrix =
      taps_entry(paths, "secondary_model_matrix", "secondary_model_matrix_file", base, &rc.taps_files);
  paths.reject_unknown();
  const std::size_t n2 = c.nodes * c.nodes;
  const auto matrix = [&](const char* key, const std::vector<std::vector<double>>& m) {
    if (!m.empty() && m.size() != n2)
      paths.fail(key, "must have N² = " + std::to_string(n2) + " rows (row l·N + k: speaker k -> mic l), got " +
                          std::to_string(m.size()));
  };
  matrix("secondary_matrix", c.secondary_matrix);
  matrix("secondary_model_matrix", c.secondary_model_matrix);
  if (rc.room) {
    if (!c.secondary.empty() || !c.secondary_model.empty() || !c.secondary_matrix.empty() || !rc.primary.empty())
      throw ConfigError(name +
                        ": [room] computes the primary and secondary paths; give only paths.secondary_model_matrix "
                        "(or its _file) beside it");
    return;
  }
  if (!c.secondary_matrix.empty() && (!c.secondary.empty() || !c.secondary_model.empty()))
    throw ConfigError(name + ": paths.secondary_matrix and paths.secondary are both given; use one");
  if (c.secondary.empty() && !c.coupled() && c.mode != Mode::estimation)
    throw ConfigError(name + ": paths.secondary (or paths.secondary_file) is required");
  if (c.secondary_matrix.empty() && !c.secondary_model_matrix.empty())
    throw ConfigError(name + ": paths.secondary_model_matrix needs paths.secondary_matrix (or [room]) offline");
  check_rows(paths, "secondary", c.secondary, c.nodes);
  check_rows(paths, "secondary_model", c.secondary_model, c.nodes);
  if (c.coupled() && !rc.primary.empty() && rc.primary.size() != c.nodes)
    paths.fail("primary", "must have one row per node (" + std::to_string(c.nodes) + ") with a coupled plant, got " +
                              std::to_string(rc.primary.size()));
  check_rows(paths, "primary", rc.primary, c.nodes);
}

/// [online_model]: online secondary-path modelling (docs/online-modelling.md).
/// Ranges are the engine validator's (check_with_validator).
void read_online(TomlSection& t, RunConfig& rc) {
  OnlineModelConfig& o = rc.engine.online;
  const std::string method = t.string("method").value_or("none");
  if (method == "none") {
    o.method = OnlineMethod::none;
  } else if (method == "eriksson") {
    o.method = OnlineMethod::eriksson;
  } else if (method == "akhtar") {
    o.method = OnlineMethod::akhtar;
  } else {
    t.fail("method", "must be none, eriksson or akhtar");
  }
  o.taps = t.count("taps", 0, 0);
  o.noise_rms = t.number("noise_rms").value_or(o.noise_rms);
  o.noise_rms_min = t.number("noise_rms_min").value_or(o.noise_rms_min);
  const std::string schedule = t.string("schedule").value_or("fixed");
  if (schedule == "fixed") {
    o.schedule = OnlineModelConfig::Schedule::fixed;
  } else if (schedule == "residual") {
    o.schedule = OnlineModelConfig::Schedule::residual;
  } else {
    t.fail("schedule", "must be fixed or residual");
  }
  o.noise_ratio_db = t.number("noise_ratio_db").value_or(o.noise_ratio_db);
  o.mu = t.number("mu").value_or(o.mu);
  o.normalized = t.boolean("normalized").value_or(o.normalized);
  o.mu_min = t.number("mu_min").value_or(o.mu_min);
  o.mu_max = t.number("mu_max").value_or(o.mu_max);
  o.smoothing = t.number("smoothing").value_or(o.smoothing);
  o.seed = static_cast<std::uint64_t>(t.integer("seed", 1, 0));
  const std::string refilter = t.string("refilter").value_or("recompute");
  if (refilter == "recompute") {
    o.refilter = OnlineModelConfig::Refilter::recompute;
  } else if (refilter == "transient") {
    o.refilter = OnlineModelConfig::Refilter::transient;
  } else {
    t.fail("refilter", "must be recompute or transient");
  }
  t.reject_unknown();
}

/// [path_change]: the simulated plant changes at `at` seconds to
/// gain · (delay zeros, then `secondary` or paths.secondary).
void read_path_change(TomlSection& t, bool present, RunConfig& rc) {
  EngineConfig& c = rc.engine;
  const auto at = t.number("at");
  const auto delay = static_cast<std::size_t>(t.integer("delay", 0, 0, static_cast<std::int64_t>(kMaxTaps)));
  const double gain = t.number("gain").value_or(1.0);
  std::vector<std::vector<double>> base = t.rows("secondary").value_or(c.secondary);
  t.reject_unknown();
  if (!present) return;
  if (!at) t.fail("at", "is required in [path_change] (seconds)");
  if (!(*at >= 0.0)) t.fail("at", "must be >= 0");
  if (!rc.sample_rate) t.fail("at", "needs audio.sample_rate (the change time is in seconds)");
  if (base.empty()) t.fail("secondary", "is required when paths.secondary is not given");
  check_rows(t, "secondary", base, c.nodes);
  for (auto& row : base) {
    for (double& v : row) v *= gain;
    row.insert(row.begin(), delay, 0.0);
  }
  c.plant_change.at = static_cast<std::uint64_t>(std::llround(*at * *rc.sample_rate));
  c.plant_change.secondary = std::move(base);
}

/// Upper bounds on every size (docs/configuration.md, "Size limits"), so that
/// no value ends in an allocation failure or in minutes per block.
void check_sizes(const RunConfig& rc, const std::string& name) {
  const EngineConfig& c = rc.engine;
  const auto over = [&](const std::string& key, std::uint64_t v, std::uint64_t max) {
    if (v > max)
      throw ConfigError(name + ": " + key + " = " + std::to_string(v) + " is too large (at most " +
                        std::to_string(max) + ")");
  };
  over("rates.decimation", c.decimation, kMaxDecimation);
  over("rates.decimator_taps", c.decimator_taps, kMaxTaps);
  over("rates.decimator_coeffs (length)", c.decimator_coeffs.size(), kMaxTaps);
  over("network.combine_every", c.combine_every, kMaxCombineEvery);
  over("filter.fast_taps", c.fast_taps, kMaxTaps);
  over("filter.slow_taps", c.slow_taps, kMaxTaps);
  const auto rows = [&](const std::string& key, const std::vector<std::vector<double>>& r) {
    for (const auto& row : r) over(key + " (taps in a row)", row.size(), kMaxTaps);
  };
  rows("paths.secondary", c.secondary);
  rows("paths.secondary_model", c.secondary_model);
  rows("paths.primary", rc.primary);
  rows("paths.secondary_matrix", c.secondary_matrix);
  rows("paths.secondary_model_matrix", c.secondary_model_matrix);
  rows("path_change.secondary", c.plant_change.secondary);
  if (rc.room) {
    over("room.primary_taps", rc.room->primary_taps, kMaxTaps);
    over("room.secondary_taps", rc.room->secondary_taps, kMaxTaps);
  }
  if (c.nodes * rc.block_size > kMaxBlockSamples)
    throw ConfigError(name + ": audio.block_size x network.nodes = " + std::to_string(c.nodes * rc.block_size) +
                      " samples per block is too large (at most " + std::to_string(kMaxBlockSamples) + ")");
  if (c.nodes * (c.fast_taps + c.slow_taps) > kMaxWeights)
    throw ConfigError(name + ": network.nodes x (filter.fast_taps + filter.slow_taps) = " +
                      std::to_string(c.nodes * (c.fast_taps + c.slow_taps)) + " weights is too many (at most " +
                      std::to_string(kMaxWeights) + ")");
  if (const std::uint64_t w = work_per_frame(rc); w > kMaxWorkPerFrame)
    throw ConfigError(name + ": about " + std::to_string(w) +
                      " multiply-adds per frame (network.nodes, filter.fast_taps, "
                      "filter.slow_taps, the paths, the graph's degree) is too much (at most " +
                      std::to_string(kMaxWorkPerFrame) + ")");
}

/// f32: a value finite as a double can be infinite as a float (1e39): every
/// tap and step size must fit the kernel's sample type.
void check_float_range(const RunConfig& rc, const std::string& name) {
  if (rc.kernel != Kernel::f32) return;
  constexpr double fmax = 3.4028234663852886e38;
  const EngineConfig& c = rc.engine;
  const auto value = [&](const std::string& key, double v) {
    if (!(std::abs(v) <= fmax)) {
      std::ostringstream m;
      m << name << ": " << key << " = " << v << " is beyond the range of a 32-bit float (filter.kernel = \"f32\"; use "
        << "\"f64\" or scale it)";
      throw ConfigError(m.str());
    }
  };
  const auto rows = [&](const std::string& key, const std::vector<std::vector<double>>& r) {
    for (const auto& row : r)
      for (std::size_t i = 0; i < row.size(); ++i) value(key + " tap " + std::to_string(i), row[i]);
  };
  value("filter.mu_fast", c.mu_fast);
  value("filter.mu_slow", c.mu_slow);
  value("filter.epsilon", c.epsilon);
  value("filter.leakage", c.leakage);
  value("filter.output_limit", c.watchdog_output_limit);
  rows("paths.secondary", c.secondary);
  rows("paths.secondary_model", c.secondary_model);
  rows("paths.primary", rc.primary);
  rows("paths.secondary_matrix", c.secondary_matrix);
  rows("paths.secondary_model_matrix", c.secondary_model_matrix);
  rows("rates.decimator_coeffs", {c.decimator_coeffs});
}

/// The engines' own validator (anc/engine/validate.hpp), at load time rather
/// than when the pipeline starts: for q15 it also rejects what Q15 cannot
/// represent or does not support (μ ≥ 1, taps outside [−1, 1), ...).
void check_with_validator(const RunConfig& rc, const std::string& name) {
  const SampleFormat f = rc.kernel == Kernel::q15 ? SampleFormat::q15 : SampleFormat::floating;
  EngineConfig c = rc.engine;
  if (rc.room && c.secondary_matrix.empty())  // not resolved yet: every check but the paths'
    c.secondary_matrix.assign(c.nodes * c.nodes, std::vector<double>{0.0});
  if (const auto issue = find_config_issue(c, f)) throw ConfigError(name + ": " + issue->message);
}

/// q15: every paths.primary tap must fit Q15 (the primary FIR runs in Q15).
void check_primary_q15(const TomlSection& paths, const RunConfig& rc) {
  if (rc.kernel != Kernel::q15) return;
  for (std::size_t r = 0; r < rc.primary.size(); ++r)
    for (std::size_t i = 0; i < rc.primary[r].size(); ++i) {
      bool ok = true;
      (void)dsp::to_q15(rc.primary[r][i], ok);
      if (!ok)
        paths.fail("primary", std::string(rc.primary.size() > 1 ? "(node " + std::to_string(r) + ") " : "") + "tap " +
                                  std::to_string(i) + " (" + std::to_string(rc.primary[r][i]) +
                                  ") does not fit Q15 [-1, 1) for filter.kernel = \"q15\"; scale the path");
    }
}

}  // namespace

RunConfig parse_config(std::string_view text, const std::string& name) {
  const toml::table root = parse_root(text, name);
  const auto section = [&](const char* t) { return TomlSection(root[t].as_table(), t, name, keys_of(t)); };

  RunConfig rc;
  rc.source = name;
  rc.engine.mode = Mode::anc_offline;
  TomlSection audio = section("audio");
  read_audio(audio, rc);
  TomlSection rates = section("rates");
  read_rates(rates, rc.engine);
  TomlSection net = section("network");
  read_network(net, name, rc);
  TomlSection filter = section("filter");
  read_filter(filter, rc);
  TomlSection room = section("room");
  read_room(room, root.contains("room"), rc);
  TomlSection paths = section("paths");
  read_paths(paths, name, rc);
  TomlSection transport = section("transport");
  read_transport(transport, name, rc);
  TomlSection online = section("online_model");
  read_online(online, rc);
  TomlSection change = section("path_change");
  read_path_change(change, root.contains("path_change"), rc);
  check_sizes(rc, name);
  check_float_range(rc, name);
  check_with_validator(rc, name);
  check_primary_q15(paths, rc);
  return rc;
}

void check_config(const RunConfig& rc) {
  check_sizes(rc, rc.source);
  check_float_range(rc, rc.source);
  check_with_validator(rc, rc.source);
}

std::vector<std::string> config_keys() {
  std::vector<std::string> out;
  for (const TableKeys& t : kTables)
    for (const std::string_view k : t.keys) out.push_back(std::string(t.table) + "." + std::string(k));
  return out;
}

std::uint64_t work_per_frame(const RunConfig& rc) {
  const EngineConfig& c = rc.engine;
  const auto longest = [](const std::vector<std::vector<double>>& r) {
    std::size_t m = 0;
    for (const auto& row : r) m = std::max(m, row.size());
    return static_cast<std::uint64_t>(m);
  };
  const std::uint64_t m = c.fast_taps + c.slow_taps;
  std::uint64_t links = c.nodes;  // Σ_k degree(k), k itself included
  for (const auto& a : rc.graph.adjacency) links += a.size();
  const std::uint64_t dec = c.decimator_coeffs.empty() ? c.decimator_taps : c.decimator_coeffs.size();
  std::uint64_t matrix = c.nodes * (longest(c.secondary_matrix) + longest(c.secondary_model_matrix));
  if (rc.room) matrix = c.nodes * 2 * (rc.room->secondary_taps + rc.room->primary_taps);
  std::uint64_t online = 0;  // the model's output, update and norms, and the refiltered histories
  if (c.online.enabled() && !c.coupled()) {
    const std::uint64_t taps =
        c.online.taps ? c.online.taps : std::max(longest(c.secondary), longest(c.secondary_model)) + 8;
    online = 4 * taps + (c.online.refilter == OnlineModelConfig::Refilter::recompute ? m * taps : 0);
  }
  return c.nodes * (4 * m + longest(c.secondary) + longest(c.secondary_model) + longest(rc.primary) + dec + online) +
         links * m + c.nodes * matrix;
}

RunConfig load_config(const std::string& path) {
  std::string text;
  try {
    text = read_text_file(path, "configuration file");
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  return parse_config(text, path);
}

}  // namespace anc::io
