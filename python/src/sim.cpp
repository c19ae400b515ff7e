// SPDX-License-Identifier: Apache-2.0
// The simulator from Python: the paper's scenarios (E1, E3) and the coupled
// room (E4) as arrays, the Wiener floor, and the experiments of
// `anc experiment` (anc::experiment) returning their curves (linear units,
// trial-averaged) and a summary.
#include <pybind11/complex.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "anc/sim/experiment.hpp"
#include "anc/sim/experiment_e4.hpp"
#include "anc/sim/path_change.hpp"
#include "anc/sim/scenario.hpp"
#include "anc/sim/wiener.hpp"
#include "bindings.hpp"

namespace anc::python {
namespace {

namespace ex = anc::experiment;

py::array_t<double> array1(const std::vector<double>& v) { return py::array_t<double>(v.size(), v.data()); }

/// Planar node-major samples (node k at [k·frames, (k+1)·frames)) as (nodes, frames).
py::array_t<double> array2(const std::vector<double>& v, std::size_t nodes, std::size_t frames) {
  return py::array_t<double>({nodes, frames}, v.data());
}

py::dict graph_dict(const Graph& g) {
  py::array_t<double> pos({g.nodes, std::size_t{2}});
  auto w = pos.mutable_unchecked<2>();
  for (std::size_t k = 0; k < g.nodes; ++k) {
    w(k, 0) = g.positions[k][0];
    w(k, 1) = g.positions[k][1];
  }
  py::dict d;
  d["positions"] = pos;
  d["edges"] = g.edges();
  std::vector<std::size_t> degree(g.nodes);
  for (std::size_t k = 0; k < g.nodes; ++k) degree[k] = g.degree(k);
  d["degree"] = degree;
  d["seed_used"] = g.seed_used;
  return d;
}

/// The E3 scenario's controller as an anc.Config (geometric graph of the
/// same radius and seed, Metropolis, the E3 sizes and μ, ŝ = s = S, kernel
/// f64 and the output limit of the experiment's FxDMLMS engine: the
/// simulation is in physical units, not full scale).
Config e3_config(const ex::E3Scenario& sc) {
  const AncScenarioOptions& o = sc.options.scenario;
  toml::array s;
  for (double v : sc.anc.secondary) s.push_back(v);
  toml::table t{{"rates", toml::table{{"decimation", static_cast<std::int64_t>(o.decimation)},
                                      {"phase", static_cast<std::int64_t>(o.phase)}}},
                {"network", toml::table{{"nodes", static_cast<std::int64_t>(o.nodes)},
                                        {"topology", "geometric"},
                                        {"radius", o.radius},
                                        {"seed", static_cast<std::int64_t>(o.seed)},
                                        {"combination", "metropolis"}}},
                {"filter", toml::table{{"kernel", "f64"},
                                       {"fast_taps", static_cast<std::int64_t>(o.fast_taps)},
                                       {"slow_taps", static_cast<std::int64_t>(o.slow_taps)},
                                       {"mu_fast", o.mu},
                                       {"mu_slow", o.mu},
                                       {"output_limit", sc.anc.config.watchdog_output_limit}}},
                {"paths", toml::table{{"secondary", std::move(s)}}}};
  return config_from_table(std::move(t), "scenario e3");
}

ex::E3Options e3_options(std::uint64_t seed, std::size_t iterations, std::size_t floor_record) {
  ex::E3Options o;
  o.scenario.seed = seed;
  if (iterations) o.iterations = iterations;
  if (floor_record) o.floor_record = floor_record;
  return o;
}

ex::E1Options e1_options(std::uint64_t seed, std::size_t iterations) {
  ex::E1Options o;
  o.seed = seed;
  if (iterations) o.iterations = iterations;
  return o;
}

py::dict e3_scenario_dict(const ex::E3Scenario& sc) {
  py::dict d;
  d["graph"] = graph_dict(sc.anc.graph);
  d["primary"] = array1(sc.anc.primary);
  d["secondary"] = array1(sc.anc.secondary);
  d["variance"] = array1(sc.anc.variance);
  d["d_power"] = array1(sc.d_power);
  d["floor_power"] = array1(sc.floor_power);
  d["floor_power_single"] = array1(sc.floor_power_single);
  d["mean_floor"] = sc.mean_floor();
  d["mean_floor_single"] = sc.mean_floor_single();
  d["mean_d_power"] = sc.mean_d_power();
  d["secondary_zeros"] = sc.secondary_zeros;
  d["secondary_minimum_phase"] = sc.secondary_minimum_phase;
  d["seed"] = sc.options.scenario.seed;
  d["iterations"] = sc.options.iterations;
  return d;
}

/// anc.scenario.e3: the scenario, one trial's signals and its anc.Config.
py::dict scenario_e3(std::uint64_t seed, std::uint64_t trial, std::size_t frames, std::size_t floor_record) {
  ex::E3Scenario sc;
  AncSignals s;
  {
    py::gil_scoped_release release;
    sc = ex::make_e3_scenario(e3_options(seed, frames, floor_record));
    s = make_anc_signals(sc.anc, sc.options.iterations, seed, trial);
  }
  py::dict d = e3_scenario_dict(sc);
  const std::size_t n = sc.anc.config.nodes;
  d["x"] = array2(s.x, n, s.frames);
  d["d"] = array2(s.d, n, s.frames);
  d["trial"] = trial;
  d["config"] = e3_config(sc);
  return d;
}

py::dict e1_scenario_dict(const ex::E1Scenario& sc) {
  py::dict d;
  d["graph"] = graph_dict(sc.graph);
  d["variance"] = array1(sc.variance);
  d["snr_db"] = array1(sc.snr_db);
  d["noise_variance"] = array1(sc.noise_variance);
  d["w_opt"] = array1(sc.w_opt);
  d["h_opt"] = array1(sc.h_opt);
  d["output_gain"] = sc.output_gain;
  d["seed"] = sc.options.seed;
  d["iterations"] = sc.options.iterations;
  return d;
}

py::dict wiener_floor(const py::array_t<double, py::array::c_style | py::array::forcecast>& x,
                      const py::array_t<double, py::array::c_style | py::array::forcecast>& d,
                      const py::array_t<double, py::array::c_style | py::array::forcecast>& secondary, const Config& c,
                      std::size_t skip) {
  if (x.ndim() != 1 || d.ndim() != 1 || secondary.ndim() != 1)
    throw py::value_error("wiener_floor: x, d and secondary must be one-dimensional (one node)");
  if (x.size() != d.size()) throw py::value_error("wiener_floor: x and d must have the same length");
  WienerResult r;
  {
    py::gil_scoped_release release;
    r = anc_wiener_floor({x.data(), static_cast<std::size_t>(x.size())}, {d.data(), static_cast<std::size_t>(d.size())},
                         {secondary.data(), static_cast<std::size_t>(secondary.size())}, c.run.engine, skip);
  }
  py::dict out;
  out["d_power"] = r.d_power;
  out["floor_power"] = r.floor_power;
  out["theta"] = array1(r.theta);
  out["attenuation_db"] = r.attenuation_db();
  return out;
}

/// anc.scenario.e1: the scenario and one trial's signals.
py::dict scenario_e1(std::uint64_t seed, std::uint64_t trial, std::size_t frames) {
  ex::E1Scenario sc;
  ex::E1Signals s;
  {
    py::gil_scoped_release release;
    sc = ex::make_e1_scenario(e1_options(seed, frames));
    s = ex::make_e1_signals(sc, trial);
  }
  py::dict d = e1_scenario_dict(sc);
  const std::size_t n = sc.options.nodes;
  d["x"] = array2(s.x, n, s.frames);
  d["z"] = array2(s.z, n, s.frames);
  d["d"] = array2(s.d, n, s.frames);
  d["trial"] = trial;
  return d;
}

/// Rows (one vector each) as a (rows, columns) array, short rows zero-padded.
py::array_t<double> rows_array(const std::vector<std::vector<double>>& rows) {
  std::size_t cols = 0;
  for (const auto& r : rows) cols = std::max(cols, r.size());
  py::array_t<double> a({rows.size(), cols});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < cols; ++j) w(i, j) = j < rows[i].size() ? rows[i][j] : 0.0;
  return a;
}

py::array_t<double> points_array(const std::vector<Point3>& p) {
  py::array_t<double> a({p.size(), std::size_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < 3; ++j) w(i, j) = p[i][j];
  return a;
}

ex::E4Options e4_options(std::uint64_t seed, std::size_t iterations) {
  ex::E4Options o;
  o.seed = seed;
  if (iterations) o.iterations = iterations;
  return o;
}

py::dict e4_scenario_dict(const ex::E4Scenario& sc) {
  const ex::E4Options& o = sc.options;
  py::dict d;
  d["graph"] = graph_dict(sc.graph);
  d["room_size"] = py::make_tuple(o.room.size[0], o.room.size[1], o.room.size[2]);
  d["beta"] = o.room.beta;
  d["sample_rate"] = o.room.sample_rate;
  d["source"] = py::make_tuple(sc.layout.source[0], sc.layout.source[1], sc.layout.source[2]);
  d["speakers"] = points_array(sc.layout.speakers);
  d["mics"] = points_array(sc.layout.mics);
  d["primary"] = rows_array(sc.primary);
  py::list secondary;
  for (const auto& m : sc.secondary) secondary.append(rows_array(m));
  d["secondary"] = secondary;
  d["couplings"] = array1(o.couplings);
  d["d_power"] = array1(sc.d_power);
  d["floor_power"] = array1(sc.floor_power);
  d["floor_db"] = array1(sc.floor_db());
  d["seed"] = o.seed;
  d["iterations"] = o.iterations;
  return d;
}

/// anc.scenario.e4: the coupled room, its paths at every coupling value and
/// the multichannel Wiener floors.
py::dict scenario_e4(std::uint64_t seed) {
  ex::E4Scenario sc;
  {
    py::gil_scoped_release release;
    sc = ex::make_e4_scenario(e4_options(seed, 0));
  }
  return e4_scenario_dict(sc);
}

/// anc.experiment("e4-coupling"): attenuation against coupling per
/// controller, the learning curves at the last coupling value.
py::dict e4_experiment(const ex::RunOptions& run, std::uint64_t seed, std::size_t iterations, py::dict summary) {
  ex::E4Scenario sc;
  ex::E4Result r;
  {
    py::gil_scoped_release release;
    sc = ex::make_e4_scenario(e4_options(seed, iterations));
    r = ex::run_e4(sc, run);
  }
  py::dict curves, resets, diverged;
  curves["coupling"] = array1(sc.options.couplings);
  curves["wiener_floor_db"] = array1(sc.floor_db());
  const auto& algs = ex::e4_algorithms();
  for (std::size_t a = 0; a < algs.size(); ++a) {
    const std::string n = to_string(algs[a]);
    std::vector<double> att;
    std::vector<std::uint64_t> res, div;
    for (const ex::E4Point& p : r.points[a]) {
      att.push_back(p.attenuation_db);
      res.push_back(p.resets);
      div.push_back(p.diverged_trials);
    }
    curves[py::str("attenuation_db_" + n)] = array1(att);
    resets[py::str(n)] = res;
    diverged[py::str(n)] = div;
    curves[py::str("residual_" + r.learning.names[a])] = array1(r.learning.values[a]);
  }
  curves["primary"] = array1(r.primary);
  summary["scenario"] = e4_scenario_dict(sc);
  summary["watchdog_resets"] = resets;
  summary["diverged_trials"] = diverged;
  return py::dict(py::arg("curves") = curves, py::arg("summary") = summary);
}

/// anc.experiment("path-change"): fixed model against online modelling
/// through a change of the secondary paths, per window.
py::dict path_change_experiment(const ex::RunOptions& run, std::uint64_t seed, py::dict summary) {
  ex::PathChangeOptions o;
  o.scenario.seed = seed;
  ex::PathChangeResult r;
  ex::PathChangeSummary m;
  {
    py::gil_scoped_release release;
    r = ex::run_path_change(o, run);
    m = ex::summarize(r);
  }
  py::dict curves;
  curves["time"] = array1(r.time);
  curves["primary"] = array1(r.primary);
  curves["residual_fixed"] = array1(r.fixed);
  curves["residual_online"] = array1(r.online);
  curves["residual_ideal_before"] = array1(r.ideal_before);
  curves["residual_ideal_after"] = array1(r.ideal_after);
  curves["model_error_online"] = array1(r.model_error);
  curves["model_error_fixed"] = array1(r.fixed_model_error);
  curves["noise_rms_online"] = array1(r.noise_rms);
  summary["change_at"] = o.change_at;
  summary["extra_delay"] = o.extra_delay;
  summary["gain"] = o.gain;
  summary["before_db"] = m.before_db;
  summary["fixed_before_db"] = m.fixed_before_db;
  summary["fixed_after_db"] = m.fixed_after_db;
  summary["online_after_db"] = m.online_after_db;
  summary["online_at_3s_db"] = m.online_at_3s_db;
  summary["recovery_s"] = m.recovery_s;
  summary["model_error_end_db"] = m.model_error_end_db;
  summary["cost_before_db"] = m.cost_before_db;
  summary["cost_after_db"] = m.cost_after_db;
  summary["fixed_resets"] = m.fixed_resets;
  summary["online_resets"] = m.online_resets;
  return py::dict(py::arg("curves") = curves, py::arg("summary") = summary);
}

/// error_snr: None (noiseless error microphones), a number (dB, every node)
/// or (lo, hi) (dB, per node ~ U[lo, hi]), as --error-snr DB or LO:HI.
void set_error_snr(ex::E3Options& o, const py::object& snr) {
  if (snr.is_none()) return;
  double lo = 0.0, hi = 0.0;
  if (py::isinstance<py::tuple>(snr) || py::isinstance<py::list>(snr)) {
    const auto t = snr.cast<std::vector<double>>();
    if (t.size() != 2) throw py::value_error("experiment: error_snr must be a number or (lo, hi) in dB");
    lo = t[0];
    hi = t[1];
  } else {
    lo = hi = snr.cast<double>();
  }
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
    throw py::value_error("experiment: error_snr must be finite, lo <= hi");
  o.error_noise = true;
  o.error_snr_lo_db = lo;
  o.error_snr_hi_db = hi;
}

/// The progress callback on the worker threads: with the GIL.
ex::RunOptions run_options(std::size_t trials, std::size_t threads, const py::object& progress) {
  ex::RunOptions r;
  r.trials = trials;
  r.threads = threads;
  if (!progress.is_none())
    r.progress = [progress](std::size_t done, std::size_t total) {
      py::gil_scoped_acquire gil;
      progress(done, total);
    };
  return r;
}

/// The experiments of `anc experiment NAME` (tools/anc/experiment.cpp runs
/// the same variants and writes these curves to CSV in dB).
py::dict experiment(const std::string& name, std::size_t trials, std::uint64_t seed, std::size_t threads,
                    std::size_t iterations, const py::object& error_snr, const py::object& progress) {
  if (trials < 1) throw py::value_error("experiment: trials must be >= 1");
  const ex::RunOptions run = run_options(trials, threads, progress);
  py::dict curves, summary;
  summary["name"] = name;
  summary["trials"] = trials;
  summary["seed"] = seed;
  const auto& names = ex::experiment_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw py::value_error("experiment: unknown name '" + name + "' (" + list + ")");
  }
  if (!error_snr.is_none() && name.rfind("e3-", 0) != 0)
    throw py::value_error("experiment: error_snr applies to the E3 experiments only");
  if (name == "e4-coupling") return e4_experiment(run, seed, iterations, summary);
  if (name == "path-change") {
    if (iterations) throw py::value_error("experiment: path-change has a fixed length (10 s at 8 kHz)");
    return path_change_experiment(run, seed, summary);
  }
  ex::E3Options e3o = e3_options(seed, iterations, 0);
  set_error_snr(e3o, error_snr);
  if (name == "e3-stepsize") {
    ex::E3Scenario sc;
    ex::E3StepsizeExperiment r;
    {
      py::gil_scoped_release release;
      sc = ex::make_e3_scenario(e3o);
      ex::RunOptions search = run;
      search.progress = {};
      r = ex::run_e3_stepsize_experiment(sc, search, run);
    }
    summary["scenario"] = e3_scenario_dict(sc);
    summary["error_snr_db"] = error_snr.is_none() ? py::object(py::none()) : py::cast(sc.error_snr_db);
    const ex::E3Sweep& sw = r.sweep;
    curves["mu"] = array1(sw.mu);
    py::dict labels;
    for (std::size_t v = 0; v < sw.names.size(); ++v) {
      std::vector<double> residual, settle;
      std::vector<std::uint64_t> diverged, resets;
      for (const auto& p : sw.points[v]) {
        residual.push_back(p.residual);
        settle.push_back(p.settle);
        diverged.push_back(p.diverged_trials);
        resets.push_back(p.resets);
      }
      const std::string& n = sw.names[v];
      curves[py::str("residual_" + n)] = array1(residual);
      curves[py::str("settle_" + n)] = array1(settle);
      curves[py::str("diverged_trials_" + n)] = py::array_t<std::uint64_t>(diverged.size(), diverged.data());
      curves[py::str("watchdog_resets_" + n)] = py::array_t<std::uint64_t>(resets.size(), resets.data());
    }
    for (const auto& v : r.variants) labels[py::str(v.name)] = v.label;
    py::list probes;
    for (const auto& p : r.limit.probes)
      probes.append(py::dict(py::arg("mu") = p.mu, py::arg("converged") = p.converged,
                             py::arg("diverged_trials") = p.diverged_trials));
    summary["mu_max"] = r.limit.mu_max;
    summary["mu_fail"] = r.limit.mu_fail;
    summary["probes"] = probes;
    summary["primary"] = sw.primary;
    summary["labels"] = labels;
  } else if (name == "e3-learning" || name == "e3-topology") {
    ex::E3Scenario sc;
    std::vector<ex::Variant> variants;
    ex::E3Result r;
    {
      py::gil_scoped_release release;
      sc = ex::make_e3_scenario(e3o);
      if (name == "e3-learning") {
        variants = ex::e3_learning_experiment_variants(sc);
        r = ex::run_e3(sc, variants, run);
      }
    }
    summary["scenario"] = e3_scenario_dict(sc);
    if (name == "e3-topology") return py::dict(py::arg("curves") = curves, py::arg("summary") = summary);
    curves["primary"] = array1(r.primary);
    py::dict steady, labels;
    for (std::size_t v = 0; v < r.residual.names.size(); ++v) {
      curves[py::str("residual_" + r.residual.names[v])] = array1(r.residual.values[v]);
      steady[py::str(r.residual.names[v])] = ex::steady_state(r.residual.values[v]);
    }
    for (const auto& v : variants) labels[py::str(v.name)] = v.label;
    curves["wiener_floor"] = array1(std::vector<double>(r.primary.size(), sc.mean_floor()));
    curves["wiener_floor_single_rate"] = array1(std::vector<double>(r.primary.size(), sc.mean_floor_single()));
    steady["primary"] = ex::steady_state(r.primary);
    summary["steady_state"] = steady;
    summary["labels"] = labels;
    summary["skipped"] = r.skipped;
  } else if (name == "e1-learning" || name == "e1-topology" || name == "e1-stepsize") {
    ex::E1Scenario sc;
    std::vector<ex::Variant> variants;
    ex::E1Result r;
    ex::StepsizeGrid g;
    const std::vector<double> mu = ex::e1_stepsize_grid();
    {
      py::gil_scoped_release release;
      sc = ex::make_e1_scenario(e1_options(seed, iterations));
      if (name == "e1-learning") {
        variants = ex::e1_learning_variants(sc);
        r = ex::run_e1(sc, variants, run);
      } else if (name == "e1-stepsize") {
        g = ex::run_e1_stepsize(sc, mu, run);
      }
    }
    summary["scenario"] = e1_scenario_dict(sc);
    if (name == "e1-learning") {
      py::dict emse, msd, labels;
      for (std::size_t v = 0; v < r.emse.names.size(); ++v) {
        curves[py::str("emse_" + r.emse.names[v])] = array1(r.emse.values[v]);
        emse[py::str(r.emse.names[v])] = ex::steady_state(r.emse.values[v]);
      }
      for (std::size_t v = 0; v < r.msd.names.size(); ++v) {
        curves[py::str("msd_" + r.msd.names[v])] = array1(r.msd.values[v]);
        msd[py::str(r.msd.names[v])] = ex::steady_state(r.msd.values[v]);
      }
      for (const auto& v : variants) labels[py::str(v.name)] = v.label;
      summary["steady_state_emse"] = emse;
      summary["steady_state_msd"] = msd;
      summary["labels"] = labels;
    } else if (name == "e1-stepsize") {
      const std::size_t n = g.mu.size();
      curves["mu"] = array1(g.mu);
      curves["emse"] = array2(g.emse, n, n);
      curves["emse_all"] = array2(g.emse_all, n, n);
      curves["watchdog_resets"] = py::array_t<std::uint32_t>({n, n}, g.resets.data());
      summary["best"] = py::make_tuple(g.mu[g.best_fast], g.mu[g.best_slow]);
      summary["best_all"] = py::make_tuple(g.mu[g.best_fast_all], g.mu[g.best_slow_all]);
      summary["tail_fraction"] = g.tail_fraction;
    }
  }
  return py::dict(py::arg("curves") = curves, py::arg("summary") = summary);
}

}  // namespace

void bind_sim(py::module_& m) {
  m.def("_scenario_e3", &scenario_e3, py::arg("seed"), py::arg("trial"), py::arg("frames"), py::arg("floor_record"));
  m.def("_scenario_e1", &scenario_e1, py::arg("seed"), py::arg("trial"), py::arg("frames"));
  m.def("_scenario_e4", &scenario_e4, py::arg("seed"));
  m.def("wiener_floor", &wiener_floor, py::arg("x"), py::arg("d"), py::arg("secondary"), py::arg("config"),
        py::arg("skip") = 0,
        R"(The Wiener bound of one node (SPEC §6): the least mean-square residual
E[d²] − pᵀR⁻¹p that a two-rate controller of config's lengths (M1, M2, Δ, δ,
decimator) reaches on the record x, d (1-D) with the secondary path
`secondary`, leaving out `skip` leading samples. Returns a dict: d_power,
floor_power, theta (the optimal [w; h]) and attenuation_db.)");
  m.def("_experiment", &experiment, py::arg("name"), py::arg("trials"), py::arg("seed"), py::arg("threads"),
        py::arg("iterations"), py::arg("error_snr"), py::arg("progress"));
  m.def("_experiment_names", &ex::experiment_names);
}

}  // namespace anc::python
