// SPDX-License-Identifier: Apache-2.0
// anc.Config (io::RunConfig from a TOML file or a dict, through io's parser)
// and anc.process_file (io::process_offline, the body of `anc process`).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <variant>

#include "anc/io/offline.hpp"
#include "anc/io/stream_pipeline.hpp"
#include "anc/io/toml_section.hpp"
#include "bindings.hpp"

namespace anc::python {
namespace {

toml::table dict_to_table(py::handle dict, const std::string& where);

/// The TOML form of one Python value; None (monostate) is "absent": the key
/// takes its default.
using TomlValue = std::variant<std::monostate, bool, std::int64_t, double, std::string, toml::array, toml::table>;

TomlValue to_toml_value(py::handle v, const std::string& where) {
  if (v.is_none()) return {};
  if (py::isinstance<py::dict>(v)) return dict_to_table(v, where);
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (py::isinstance<py::int_>(v)) {
    try {
      return v.cast<std::int64_t>();
    } catch (const py::cast_error&) {
      throw py::value_error(where + ": integer out of range");
    }
  }
  if (py::isinstance<py::float_>(v)) return v.cast<double>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  // NumPy scalars and arrays: their Python equivalents.
  if (py::hasattr(v, "tolist") && py::hasattr(v, "dtype")) return to_toml_value(v.attr("tolist")(), where);
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    toml::array a;
    std::size_t i = 0;
    for (py::handle item : v) {
      std::visit(
          [&](auto&& x) {
            if constexpr (!std::is_same_v<std::decay_t<decltype(x)>, std::monostate>)
              a.push_back(std::forward<decltype(x)>(x));
          },
          to_toml_value(item, where + "[" + std::to_string(i++) + "]"));
    }
    return a;
  }
  throw py::type_error(where + ": a " + std::string(py::str(v.get_type().attr("__name__"))) +
                       " is not a TOML value (use dict, list, str, int, float or bool)");
}

toml::table dict_to_table(py::handle dict, const std::string& where) {
  toml::table t;
  for (auto [k, v] : py::reinterpret_borrow<py::dict>(dict)) {
    if (!py::isinstance<py::str>(k))
      throw py::type_error((where.empty() ? "tables" : where) + ": keys must be strings");
    const auto key = k.cast<std::string>();
    std::visit(
        [&](auto&& x) {
          if constexpr (!std::is_same_v<std::decay_t<decltype(x)>, std::monostate>)
            t.insert_or_assign(key, std::forward<decltype(x)>(x));
        },
        to_toml_value(v, where.empty() ? key : where + "." + key));
  }
  return t;
}

py::object from_toml_node(const toml::node& n) {
  if (const auto* t = n.as_table()) {
    py::dict d;
    for (const auto& [k, v] : *t) d[py::str(std::string(k.str()))] = from_toml_node(v);
    return d;
  }
  if (const auto* a = n.as_array()) {
    py::list l;
    for (const auto& v : *a) l.append(from_toml_node(v));
    return l;
  }
  if (const auto* v = n.as_boolean()) return py::bool_(v->get());
  if (const auto* v = n.as_integer()) return py::int_(v->get());
  if (const auto* v = n.as_floating_point()) return py::float_(v->get());
  if (const auto* v = n.as_string()) return py::str(v->get());
  return py::none();  // dates and times: no configuration key has them
}

std::string toml_text(const toml::table& t) {
  std::ostringstream s;
  s << toml::toml_formatter(t) << "\n";
  return s.str();
}

/// The taps rows of a path as a (rows, taps) array (rows of one length), or a
/// list of 1-D arrays.
py::object rows_array(const std::vector<std::vector<double>>& rows) {
  if (rows.empty()) return py::none();
  bool equal = true;
  for (const auto& r : rows) equal = equal && r.size() == rows[0].size();
  if (!equal) return py::cast(rows);
  py::array_t<double> a({rows.size(), rows[0].size()});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t i = 0; i < rows[r].size(); ++i) w(r, i) = rows[r][i];
  return a;
}

py::array_t<double> combination_array(const CombinationMatrix& c) {
  py::array_t<double> a({c.nodes, c.nodes});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t l = 0; l < c.nodes; ++l)
    for (std::size_t k = 0; k < c.nodes; ++k) w(l, k) = c(l, k);
  return a;
}

/// io::process_offline with the GIL released. Ctrl-C (and an exception in
/// `progress`) cancels the run through OfflineJob::cancel: no output is
/// left behind, and the KeyboardInterrupt is raised.
std::string process_file(const Config& c, const std::string& input, const std::string& output,
                         const std::string& anti_noise, const std::string& format, py::object progress) {
  io::OfflineJob job;
  job.input = input;
  job.output = output;
  job.anti_noise = anti_noise;
  job.format = io::parse_sample_format(format);
  std::atomic<bool> cancel{false};
  job.cancel = &cancel;
  std::optional<py::error_already_set> error;
  job.progress = [&](const io::OfflineProgress& p) {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!progress.is_none()) progress(p.frames_done, p.frames_total);
    } catch (py::error_already_set& e) {
      if (!error) error.emplace(std::move(e));
      cancel.store(true);
    }
  };
  io::OfflineSummary s;
  bool cancelled = false;
  {
    py::gil_scoped_release release;
    try {
      s = io::process_offline(c.run, job);
    } catch (const PipelineCancelled&) {
      cancelled = true;
    }
  }
  if (error) throw std::move(*error);
  if (cancelled) throw std::runtime_error("process_file: cancelled; no output written");
  return io::summary_json(s);
}

}  // namespace

Config config_from_table(toml::table table, const std::string& name) {
  Config c{io::parse_config(toml_text(table), name), std::move(table)};
  return c;
}

void bind_config(py::module_& m) {
  py::class_<Config>(m, "Config", R"(A configuration of `anc process`: the TOML tables [audio], [rates],
[network], [filter], [paths] of docs/configuration.md, with the same keys,
defaults and checks. Build it with Config.from_toml(path) or
Config.from_dict({...}); a bad key or value raises ValueError (anc.ConfigError)
whose message names it, e.g. "dict: filter.mu_fast must be >= 0".
The object is immutable: change a copy of to_dict() and build a new one.)")
      .def_static(
          "from_toml",
          [](const std::string& path) {
            io::RunConfig rc = io::load_config(path);  // the errors of a file first
            return Config{std::move(rc), io::parse_toml_file(path)};
          },
          py::arg("path"), "Loads a TOML configuration file (as `anc process --config PATH`).")
      .def_static(
          "from_dict",
          [](const py::dict& d, const std::string& name) { return config_from_table(dict_to_table(d, ""), name); },
          py::arg("tables"), py::arg("name") = "dict",
          R"(Builds a configuration from the TOML tables as nested dicts, e.g.
{"network": {"nodes": 4}, "paths": {"secondary": [1.0, 0.5]}}. Lists, tuples
and NumPy arrays are TOML arrays; a None value leaves the key at its default.
Messages start with `name`; relative *_file keys are read from the working
directory.)")
      .def_static(
          "from_toml_text",
          [](const std::string& text, const std::string& name) {
            io::RunConfig rc = io::parse_config(text, name);
            return Config{std::move(rc), toml::parse(text, name)};
          },
          py::arg("text"), py::arg("name") = "text", "Parses TOML text (messages start with `name`).")
      .def(
          "to_toml", [](const Config& c) { return toml_text(c.table); },
          "The configuration as TOML text, the keys as given (absent keys take their defaults).")
      .def(
          "to_dict", [](const Config& c) { return from_toml_node(c.table); },
          "The configuration as nested dicts, the keys as given; Config.from_dict(c.to_dict()) is c.")
      .def_property_readonly(
          "source", [](const Config& c) { return c.run.source; },
          "The name that messages start with (the file path, or the from_dict name).")
      .def_property_readonly(
          "nodes", [](const Config& c) { return c.run.engine.nodes; }, "network.nodes (N)")
      .def_property_readonly(
          "kernel", [](const Config& c) { return std::string(io::to_string(c.run.kernel)); },
          "filter.kernel: 'f32', 'f64' or 'q15'")
      .def_property_readonly(
          "block_size", [](const Config& c) { return c.run.block_size; },
          "audio.block_size: frames per engine call in process_file")
      .def_property_readonly(
          "sample_rate", [](const Config& c) { return c.run.sample_rate; }, "audio.sample_rate, or None (any rate)")
      .def_property_readonly(
          "fast_taps", [](const Config& c) { return c.run.engine.fast_taps; }, "filter.fast_taps (M1)")
      .def_property_readonly(
          "slow_taps", [](const Config& c) { return c.run.engine.slow_taps; }, "filter.slow_taps (M2)")
      .def_property_readonly(
          "mu_fast", [](const Config& c) { return c.run.engine.mu_fast; }, "filter.mu_fast (μ1)")
      .def_property_readonly(
          "mu_slow", [](const Config& c) { return c.run.engine.mu_slow; }, "filter.mu_slow (μ2)")
      .def_property_readonly(
          "decimation", [](const Config& c) { return c.run.engine.decimation; }, "rates.decimation (Δ)")
      .def_property_readonly(
          "phase", [](const Config& c) { return c.run.engine.phase; }, "rates.phase (δ)")
      .def_property_readonly(
          "post_shift", [](const Config& c) { return c.run.post_shift; }, "filter.post_shift (Q15 weight headroom)")
      .def_property_readonly(
          "input_channels", [](const Config& c) { return c.run.input_channels(); },
          "Channels process_file expects: 2N (x, then d), or N with paths.primary")
      .def_property_readonly(
          "secondary", [](const Config& c) { return rows_array(c.run.engine.secondary); },
          "paths.secondary: the plant s, (rows, taps), one row or one per node")
      .def_property_readonly(
          "secondary_model", [](const Config& c) { return rows_array(c.run.engine.secondary_model); },
          "paths.secondary_model: the model ŝ, or None (ŝ = s)")
      .def_property_readonly(
          "primary", [](const Config& c) { return rows_array(c.run.primary); },
          "paths.primary: P (process_file synthesizes d = P ∗ x), or None")
      .def_property_readonly(
          "edges", [](const Config& c) { return c.run.graph.edges(); }, "The network's edges (a, b), a < b")
      .def_property_readonly(
          "combination", [](const Config& c) { return combination_array(c.run.engine.combination); },
          "The combination matrix C, C[l, k] = c_lk (columns sum to one)")
      .def("__repr__", [](const Config& c) {
        return "<anc.Config " + c.run.source + ": " + std::to_string(c.run.engine.nodes) + " nodes, kernel " +
               io::to_string(c.run.kernel) + ">";
      });

  m.def("_process_file", &process_file, py::arg("config"), py::arg("input"), py::arg("output"),
        py::arg("anti_noise") = "", py::arg("format") = "same", py::arg("progress") = py::none());
}

}  // namespace anc::python
