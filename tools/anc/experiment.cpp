// SPDX-License-Identifier: Apache-2.0
// `anc experiment NAME`: the paper's experiments (§7) as CSV + PNG + summary.md.
//
// The C++ side runs the Monte-Carlo trials (anc::experiment) and writes data;
// tools/plot_experiment.py (Debian's python3-matplotlib) draws the figures
// from the CSVs. Every file is written under a temporary name and renamed
// when complete.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "anc/sim/experiment.hpp"
#include "anc/sim/experiment_e4.hpp"
#include "anc/sim/path_change.hpp"
#include "commands.hpp"

#ifndef ANC_SOURCE_DIR
#  define ANC_SOURCE_DIR "."
#endif

extern char** environ;

namespace anc::cli {
namespace {

namespace fs = std::filesystem;
namespace ex = anc::experiment;

/// e3-stepsize's search and grid (the library's defaults).
const ex::E3StepsizeSearch kStepsizeSearch{};
/// The error-microphone SNR of e3-stepsize's second sweep when --error-snr is absent.
std::string stepsize_error_snr() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", ex::kE3StepsizeErrorSnrDb);
  return buf;
}

struct ExperimentOptions {
  std::string name;
  std::size_t trials = 100;
  std::string out;
  std::size_t threads = 0;
  std::uint64_t seed = 7;
  std::size_t iterations = 0;  // 0 = the experiment's default
  bool no_plot = false;
  std::string error_snr;  // "" = none, "DB" or "LO:HI"
};

double db(double v) { return 10.0 * std::log10(v); }

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string g17(double v) { return fmt("%.17g", v); }
std::string db2(double v) { return fmt("%.2f", db(v)); }

/// Writes `text` to dir/name through a temporary file and a rename.
void write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path path = dir / name;
  const fs::path tmp = dir / (name + ".tmp");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("write failed: " + tmp.string());
  }
  fs::rename(tmp, path);
}

/// Progress bar on stderr: "  e1-learning [#####.....] 50/100 trials".
ex::Progress progress_bar(const std::string& label) {
  const bool tty = isatty(STDERR_FILENO) != 0;
  return [label, tty](std::size_t done, std::size_t total) {
    // Not a terminal (a log): one line per tenth instead of a redrawn bar.
    if (!tty && done != total && (done * 10 / total) == ((done - 1) * 10 / total)) return;
    const std::size_t width = 30, fill = done * width / total;
    std::string bar(fill, '#');
    bar.append(width - fill, '.');
    std::fprintf(stderr, "%s  %-12s [%s] %zu/%zu trials", tty ? "\r" : "", label.c_str(), bar.c_str(), done, total);
    if (done == total || !tty) std::fputc('\n', stderr);
    std::fflush(stderr);
  };
}

std::string nodes_csv(const Graph& g, const std::vector<double>& variance, const std::vector<double>* snr,
                      const std::vector<double>* noise) {
  std::ostringstream s;
  s << "node,x,y,degree,variance" << (snr ? ",snr_db,noise_variance" : "") << "\n";
  for (std::size_t k = 0; k < g.nodes; ++k) {
    s << k << ',' << g17(g.positions[k][0]) << ',' << g17(g.positions[k][1]) << ',' << g.degree(k) << ','
      << g17(variance[k]);
    if (snr) s << ',' << g17((*snr)[k]) << ',' << g17((*noise)[k]);
    s << "\n";
  }
  return s.str();
}

std::string edges_csv(const Graph& g) {
  std::ostringstream s;
  s << "a,b\n";
  for (const auto& [a, b] : g.edges()) s << a << ',' << b << "\n";
  return s.str();
}

/// Learning curves in dB, one column per curve, one row per iteration.
std::string curves_csv(const std::vector<std::pair<std::string, const std::vector<double>*>>& cols) {
  std::ostringstream s;
  s << "iteration";
  for (const auto& c : cols) s << ',' << c.first;
  s << "\n";
  const std::size_t rows = cols.empty() ? 0 : cols[0].second->size();
  for (std::size_t i = 0; i < rows; ++i) {
    s << i;
    for (const auto& c : cols) s << ',' << fmt("%.6f", db((*c.second)[i]));
    s << "\n";
  }
  return s.str();
}

std::string graph_summary(const Graph& g) {
  std::size_t dmin = g.nodes, dmax = 0, sum = 0;
  for (std::size_t k = 0; k < g.nodes; ++k) {
    dmin = std::min(dmin, g.degree(k));
    dmax = std::max(dmax, g.degree(k));
    sum += g.degree(k);
  }
  std::ostringstream s;
  s << g.nodes << " nodes, " << g.edges().size() << " edges, closed-neighbourhood size n_k from " << dmin << " to "
    << dmax << " (mean " << fmt("%.2f", static_cast<double>(sum) / static_cast<double>(g.nodes))
    << "), geometric seed used " << g.seed_used;
  return s.str();
}

std::string vec_str(const std::vector<double>& v, const char* f = "%.4f") {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(f, v[i]);
  return s + "]";
}

struct Context {
  ExperimentOptions opt;
  bool e1_listed = false, e3_listed = false;  // parameter blocks already in the summary
  fs::path dir;
  std::ostringstream summary;
  ex::RunOptions run() const {
    ex::RunOptions r;
    r.trials = opt.trials;
    r.threads = opt.threads;
    return r;
  }
};

ex::E1Options e1_options(const Context& cx) {
  ex::E1Options o;
  o.seed = cx.opt.seed;
  if (cx.opt.iterations) o.iterations = cx.opt.iterations;
  return o;
}

/// "DB" or "LO:HI" (dB) into o's error noise; throws naming --error-snr.
void set_error_snr(ex::E3Options& o, const std::string& text) {
  const auto colon = text.find(':');
  auto number = [&](const std::string& t) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != t.size() || !std::isfinite(v))
      throw std::invalid_argument("--error-snr: '" + text + "' is not DB or LO:HI (dB)");
    return v;
  };
  o.error_noise = true;
  o.error_snr_lo_db = number(text.substr(0, colon));
  o.error_snr_hi_db = colon == std::string::npos ? o.error_snr_lo_db : number(text.substr(colon + 1));
  if (o.error_snr_lo_db > o.error_snr_hi_db)
    throw std::invalid_argument("--error-snr: LO must not exceed HI in '" + text + "'");
}

ex::E3Options e3_options(const Context& cx) {
  ex::E3Options o;
  o.scenario.seed = cx.opt.seed;
  if (cx.opt.iterations) o.iterations = cx.opt.iterations;
  if (!cx.opt.error_snr.empty()) set_error_snr(o, cx.opt.error_snr);
  return o;
}

/// The error-noise line of an E3 section's parameters.
void error_noise_line(Context& cx, const ex::E3Scenario& sc) {
  const ex::E3Options& o = sc.options;
  auto& s = cx.summary;
  if (!o.error_noise) {
    s << "- Error microphones: noiseless\n";
    return;
  }
  s << "- Error-microphone noise: white Gaussian v_k added to each measured e_k, SNR_k of d_k over v_k ";
  if (o.error_snr_lo_db == o.error_snr_hi_db)
    s << "= " << o.error_snr_lo_db << " dB at every node";
  else
    s << "~ U[" << o.error_snr_lo_db << ", " << o.error_snr_hi_db
      << "] dB per node (drawn from the seed): " << vec_str(sc.error_snr_db, "%.1f");
  s << "; the controllers adapt on the noisy e_k, every residual below is the acoustic one (e_k − v_k)\n";
}

void e1_parameters(Context& cx, const ex::E1Scenario& sc) {
  const ex::E1Options& o = sc.options;
  std::ostringstream& s = cx.summary;
  if (cx.e1_listed) {
    s << "- E1 scenario and parameters as listed above (same seed)\n";
    return;
  }
  cx.e1_listed = true;
  s << "- Network: geometric, radius " << o.radius << ", " << graph_summary(sc.graph) << "; Metropolis combination\n"
    << "- Filter: M1 = " << o.fast_taps << ", M2 = " << o.slow_taps << ", decimation Δ = " << o.decimation
    << ", phase δ = " << o.phase << ", slow channel = default decimator of the node's own input ("
    << decimator_taps_for(sc.config).size() << "-tap Kaiser low-pass), plain LMS, no leakage\n"
    << "- Inputs: white Gaussian, σ²_k ~ U[" << o.var_lo << ", " << o.var_hi << "]; SNR of z_k over v_k ~ U["
    << o.snr_lo_db << ", " << o.snr_hi_db << "] dB; E[z_k²] = σ²_k · " << fmt("%.4f", sc.output_gain)
    << " (exact, averaged over the Δ phases)\n"
    << "- Unknown system z_k(n) = x_kᵀw° + u_kᵀh° with the same two-rate regressor; [w°; h°] Gaussian, unit norm:"
    << " w° = " << vec_str(sc.w_opt) << ", h° = " << vec_str(sc.h_opt) << "\n"
    << "- Scenario (graph, σ²_k, SNR_k, w°, h°) fixed by the seed; trial t draws x_k and v_k from Rng(seed, t)\n"
    << "- Iterations: " << o.iterations << "; steady state = mean of the trial-averaged curve over the last 10 % ("
    << (o.iterations + 9) / 10 << " iterations)\n";
}

void run_e1_topology(Context& cx) {
  const ex::E1Scenario sc = ex::make_e1_scenario(e1_options(cx));
  write_file(cx.dir, "e1_nodes.csv", nodes_csv(sc.graph, sc.variance, &sc.snr_db, &sc.noise_variance));
  write_file(cx.dir, "e1_edges.csv", edges_csv(sc.graph));
  auto& s = cx.summary;
  s << "## e1-topology (Fig. 3, Fig. 4)\n\n";
  e1_parameters(cx, sc);
  s << "\nFigures: `fig3_e1_topology.png`, `fig4_e1_variance_snr.png`; data: `e1_nodes.csv`, `e1_edges.csv`.\n\n";
}

void run_e1_stepsize(Context& cx) {
  const ex::E1Scenario sc = ex::make_e1_scenario(e1_options(cx));
  const std::vector<double> mu = ex::e1_stepsize_grid();
  ex::RunOptions run = cx.run();
  run.progress = progress_bar("e1-stepsize");
  const ex::StepsizeGrid g = ex::run_e1_stepsize(sc, mu, run);
  std::ostringstream csv;
  csv << "mu_fast,mu_slow,emse_db,emse_all_db,watchdog_resets,best,best_all\n";
  const std::size_t n = mu.size();
  for (std::size_t i1 = 0; i1 < n; ++i1)
    for (std::size_t i2 = 0; i2 < n; ++i2)
      csv << mu[i1] << ',' << mu[i2] << ',' << fmt("%.6f", db(g.emse[i1 * n + i2])) << ','
          << fmt("%.6f", db(g.emse_all[i1 * n + i2])) << ',' << g.resets[i1 * n + i2] << ','
          << (i1 == g.best_fast && i2 == g.best_slow ? 1 : 0) << ','
          << (i1 == g.best_fast_all && i2 == g.best_slow_all ? 1 : 0) << "\n";
  write_file(cx.dir, "e1_stepsize.csv", csv.str());

  auto& s = cx.summary;
  s << "## e1-stepsize (Fig. 5)\n\n";
  e1_parameters(cx, sc);
  s << "- Grid: μ1 × μ2 over " << vec_str(mu, "%.2f") << "; " << cx.opt.trials << " trials per cell\n\n"
    << "Steady-state EMSE [dB] (rows μ1, columns μ2):\n\n| μ1 \\ μ2 |";
  for (double m : mu) s << ' ' << m << " |";
  s << "\n|---|";
  for (std::size_t i = 0; i < n; ++i) s << "---|";
  s << "\n";
  for (std::size_t i1 = 0; i1 < n; ++i1) {
    s << "| " << mu[i1] << " |";
    for (std::size_t i2 = 0; i2 < n; ++i2) {
      const bool best = i1 == g.best_fast && i2 == g.best_slow;
      s << ' ' << (best ? "**" : "") << db2(g.emse[i1 * n + i2]) << (best ? "**" : "") << " |";
    }
    s << "\n";
  }
  std::uint64_t resets = 0;
  for (auto r : g.resets) resets += r;
  // The paper's best cell, μ1 = μ2 = 0.4 (an entry of the grid).
  const auto p4 = static_cast<std::size_t>(std::find(mu.begin(), mu.end(), 0.4) - mu.begin());
  s << "\n**Best cell: μ1 = " << mu[g.best_fast] << ", μ2 = " << mu[g.best_slow] << ", steady-state EMSE "
    << db2(g.emse[g.best_fast * n + g.best_slow])
    << " dB** (the paper reports μ1 = μ2 = 0.4; our μ1 = μ2 = 0.4 cell: " << db2(g.emse[p4 * n + p4])
    << " dB). Watchdog resets over the whole grid: " << resets << ".\n\n"
    << "Averaged over all " << sc.options.iterations << " iterations instead (a figure of merit that also rewards "
    << "fast convergence), the best cell is μ1 = " << mu[g.best_fast_all] << ", μ2 = " << mu[g.best_slow_all] << " ("
    << db2(g.emse_all[g.best_fast_all * n + g.best_slow_all])
    << " dB; the 0.4/0.4 cell: " << db2(g.emse_all[p4 * n + p4]) << " dB).\n\n"
    << "Figure: `fig5_e1_stepsize.png`; data: `e1_stepsize.csv`.\n\n";
}

void run_e1_learning(Context& cx) {
  const ex::E1Scenario sc = ex::make_e1_scenario(e1_options(cx));
  const std::vector<ex::Variant> variants = ex::e1_learning_variants(sc);
  ex::RunOptions run = cx.run();
  run.progress = progress_bar("e1-learning");
  const ex::E1Result r = ex::run_e1(sc, variants, run);
  std::vector<std::pair<std::string, const std::vector<double>*>> cols;
  for (std::size_t v = 0; v < variants.size(); ++v) cols.emplace_back("emse_db_" + r.emse.names[v], &r.emse.values[v]);
  for (std::size_t v = 0; v < variants.size(); ++v) cols.emplace_back("msd_db_" + r.msd.names[v], &r.msd.values[v]);
  write_file(cx.dir, "e1_learning.csv", curves_csv(cols));

  auto& s = cx.summary;
  s << "## e1-learning (Fig. 6, plus MSD and update schedule)\n\n";
  e1_parameters(cx, sc);
  s << "- Step sizes μ1 = " << sc.config.mu_fast << ", μ2 = " << sc.config.mu_slow << " for every curve; "
    << cx.opt.trials << " trials\n"
    << "- Centralized: fusion centre, w ← w + (μ1/N) Σ_k e_k x_k (same for h); non-cooperative: combination = none;"
    << " single-rate DLMS: M2 = 0, Metropolis diffusion; slow_rate: adapt and combine only at n = Δm + δ\n\n"
    << "| curve | steady-state EMSE [dB] | steady-state MSD [dB] |\n|---|---|---|\n";
  for (std::size_t v = 0; v < variants.size(); ++v)
    s << "| " << variants[v].label << " (`" << variants[v].name << "`) | " << db2(ex::steady_state(r.emse.values[v]))
      << " | " << db2(ex::steady_state(r.msd.values[v])) << " |\n";
  s << "\nFigures: `fig6_e1_emse.png`, `fig6b_e1_msd.png`, `fig6c_e1_update.png`; data: `e1_learning.csv` (dB).\n\n";
}

std::string complex_str(std::complex<double> z) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.4f %c %.4fj (|z| = %.4f)", z.real(), z.imag() < 0 ? '-' : '+', std::abs(z.imag()),
                std::abs(z));
  return buf;
}

void e3_parameters(Context& cx, const ex::E3Scenario& sc) {
  const AncScenarioOptions& o = sc.options.scenario;
  std::ostringstream& s = cx.summary;
  if (cx.e3_listed) {
    s << "- E3 scenario, paths, zeros of S and Wiener floor as listed above (same seed): floor **"
      << db2(sc.mean_floor() / sc.mean_d_power()) << " dB**, S "
      << (sc.secondary_minimum_phase ? "minimum phase" : "NOT minimum phase") << "\n";
    return;
  }
  cx.e3_listed = true;
  s << "- Network: geometric, radius " << o.radius << ", " << graph_summary(sc.anc.graph)
    << "; Metropolis combination\n"
    << "- Controller: M1 = " << o.fast_taps << ", M2 = " << o.slow_taps << ", Δ = " << o.decimation
    << ", δ = " << o.phase << ", default decimator (" << decimator_taps_for(sc.anc.config).size()
    << " taps), plain filtered-x LMS, μ1 = μ2 = " << o.mu << ", ŝ = s\n"
    << "- Paths (common to all nodes, drawn from the seed " << o.seed << "): P " << o.primary_taps << " taps, S "
    << o.secondary_taps << " taps, Gaussian under exp(−3i/L), unit energy\n"
    << "  - P = " << vec_str(sc.anc.primary) << "\n  - S = " << vec_str(sc.anc.secondary) << "\n"
    << "- Zeros of S(z):";
  for (auto z : sc.secondary_zeros) s << "\n  - " << complex_str(z);
  s << "\n- **S is " << (sc.secondary_minimum_phase ? "minimum phase" : "NOT minimum phase")
    << "** (largest |zero| = " << fmt("%.4f", sc.secondary_zeros.empty() ? 0.0 : std::abs(sc.secondary_zeros[0]))
    << ")\n- Noise sources: white Gaussian, σ²_k ~ U[" << o.var_lo << ", " << o.var_hi
    << "]; d_k = P ∗ x_k; trial t draws x_k from Rng(seed, t)\n"
    << "- Wiener floor (two-rate M1 = " << o.fast_taps << ", M2 = " << o.slow_taps << "): per node from a separate "
    << sc.options.floor_record << "-sample record, **" << db2(sc.mean_floor() / sc.mean_d_power())
    << " dB** relative to E[d²] (mean residual floor " << db2(sc.mean_floor())
    << " dB); single-rate floor (M2 = 0): " << db2(sc.mean_floor_single() / sc.mean_d_power()) << " dB\n"
    << "- Iterations: " << sc.options.iterations << "; steady state = last 10 % (" << (sc.options.iterations + 9) / 10
    << " iterations)\n";
}

void run_e3_topology(Context& cx) {
  const ex::E3Scenario sc = ex::make_e3_scenario(e3_options(cx));
  write_file(cx.dir, "e3_nodes.csv", nodes_csv(sc.anc.graph, sc.anc.variance, nullptr, nullptr));
  write_file(cx.dir, "e3_edges.csv", edges_csv(sc.anc.graph));
  std::ostringstream paths;
  paths << "tap,primary,secondary\n";
  for (std::size_t i = 0; i < std::max(sc.anc.primary.size(), sc.anc.secondary.size()); ++i)
    paths << i << ',' << (i < sc.anc.primary.size() ? g17(sc.anc.primary[i]) : "") << ','
          << (i < sc.anc.secondary.size() ? g17(sc.anc.secondary[i]) : "") << "\n";
  write_file(cx.dir, "e3_paths.csv", paths.str());
  std::ostringstream zeros;
  zeros << "re,im,abs\n";
  for (auto z : sc.secondary_zeros) zeros << g17(z.real()) << ',' << g17(z.imag()) << ',' << g17(std::abs(z)) << "\n";
  write_file(cx.dir, "e3_secondary_zeros.csv", zeros.str());
  auto& s = cx.summary;
  s << "## e3-topology (Fig. 7, Fig. 8)\n\n";
  e3_parameters(cx, sc);
  s << "\nFigures: `fig7_e3_topology.png`, `fig8_e3_variance.png`, `fig_e3_paths.png` (P, S and the zeros of S);"
    << " data: `e3_nodes.csv`, `e3_edges.csv`, `e3_paths.csv`, `e3_secondary_zeros.csv`.\n\n";
}

void run_e3_learning(Context& cx) {
  const ex::E3Scenario sc = ex::make_e3_scenario(e3_options(cx));
  const std::vector<ex::Variant> variants = ex::e3_learning_experiment_variants(sc);
  ex::RunOptions run = cx.run();
  run.progress = progress_bar("e3-learning");
  const ex::E3Result r = ex::run_e3(sc, variants, run);
  const std::vector<double> floor(r.primary.size(), sc.mean_floor());
  const std::vector<double> floor1(r.primary.size(), sc.mean_floor_single());
  std::vector<std::pair<std::string, const std::vector<double>*>> cols;
  cols.emplace_back("primary_db", &r.primary);
  for (std::size_t v = 0; v < r.residual.names.size(); ++v)
    cols.emplace_back("residual_db_" + r.residual.names[v], &r.residual.values[v]);
  cols.emplace_back("wiener_floor_db", &floor);
  cols.emplace_back("wiener_floor_single_rate_db", &floor1);
  write_file(cx.dir, "e3_learning.csv", curves_csv(cols));

  auto& s = cx.summary;
  s << "## e3-learning (Fig. 9, plus baselines and kernels)\n\n";
  e3_parameters(cx, sc);
  error_noise_line(cx, sc);
  s << "- " << cx.opt.trials << " trials; ρ(n) = (1/N) Σ_k e_k(n)², trial-averaged\n\n"
    << "| curve | steady-state ρ [dB] | attenuation A [dB] | above the two-rate floor [dB] |\n|---|---|---|---|\n";
  const double prim = ex::steady_state(r.primary);
  s << "| primary noise (no control) | " << db2(prim) << " | 0.00 | " << db2(prim / sc.mean_floor()) << " |\n";
  for (std::size_t v = 0; v < r.residual.names.size(); ++v) {
    const double rho = ex::steady_state(r.residual.values[v]);
    std::string label = r.residual.names[v];
    for (const auto& var : variants)
      if (var.name == label) label = var.label + " (`" + var.name + "`)";
    s << "| " << label << " | " << db2(rho) << " | " << db2(rho / prim) << " | " << db2(rho / sc.mean_floor())
      << " |\n";
  }
  s << "| Wiener floor, two-rate | " << db2(sc.mean_floor()) << " | " << db2(sc.mean_floor() / sc.mean_d_power())
    << " | 0.00 |\n| Wiener floor, single-rate | " << db2(sc.mean_floor_single()) << " | "
    << db2(sc.mean_floor_single() / sc.mean_d_power()) << " | " << db2(sc.mean_floor_single() / sc.mean_floor())
    << " |\n\n";
  s << "The f64 FxDMLMS curve is `fxdmlms`. ";
  if (r.skipped.empty()) {
    s << "All kernels ran.\n\n";
  } else {
    s << "Not run (kernel not available in this build):";
    for (const auto& n : r.skipped) s << " `" << n << "`";
    s << ".\n\n";
  }
  s << "Figures: `fig9_e3_residual.png`, `fig9b_e3_kernels.png`; data: `e3_learning.csv` (dB).\n\n";
}

/// One sweep of e3-stepsize: the scenario, the search for FxDMLMS's limit and
/// the grid up to it.
struct SweepRun {
  std::string tag;  // "clean" or "snr<DB>"
  std::string snr;  // "" or the --error-snr text
  ex::E3Scenario sc;
  ex::StepLimit limit;
  ex::E3Sweep sweep;
  std::vector<ex::Variant> variants;
};

SweepRun e3_sweep(const Context& cx, const std::string& snr) {
  ex::E3Options o = e3_options(cx);
  o.error_noise = false;
  if (!snr.empty()) set_error_snr(o, snr);
  SweepRun r{snr.empty() ? "clean" : "snr" + snr, snr, ex::make_e3_scenario(o), {}, {}, {}};
  const ex::RunOptions run = cx.run();
  std::fprintf(stderr, "  e3-stepsize %s: the largest μ at which FxDMLMS converges, %zu trials per probe\n",
               r.tag.c_str(), run.trials);
  ex::RunOptions sweep_run = run;
  sweep_run.progress = progress_bar("e3-stepsize " + r.tag);
  ex::E3StepsizeExperiment e = ex::run_e3_stepsize_experiment(r.sc, run, sweep_run, [&](const ex::StepProbe& p) {
    std::fprintf(stderr, "    μ = %.5f: %s (%zu of %zu trials diverged)\n", p.mu,
                 p.converged ? "converges" : "diverges", p.diverged_trials, run.trials);
  });
  r.limit = std::move(e.limit);
  r.sweep = std::move(e.sweep);
  r.variants = std::move(e.variants);
  return r;
}

/// Attenuation of a sweep point relative to the primary noise [dB]; NaN if it diverged in every trial.
double attenuation_db(const ex::E3Sweep& sw, const ex::E3SweepPoint& p) { return db(p.residual / sw.primary); }

/// "−18.20" or "diverged (3/100, 12 resets)" or "−18.20 (1/100 diverged)".
std::string point_cell(const ex::E3Sweep& sw, const ex::E3SweepPoint& p) {
  if (!p.diverged()) return fmt("%.2f", attenuation_db(sw, p));
  return "diverged (" + std::to_string(p.diverged_trials) + "/" + std::to_string(sw.trials) + ", " +
         std::to_string(p.resets) + " resets)";
}

/// The first grid μ at which non-cooperative FxLMS is more than 3 dB worse
/// than FxDMLMS or diverges; with the log-interpolated crossing when both converge.
std::string three_db_point(const ex::E3Sweep& sw) {
  const auto& fx = sw.at("fxdmlms");
  const auto& non = sw.at("fxlms_noncooperative");
  double prev_gap = 0.0;
  for (std::size_t i = 0; i < sw.mu.size(); ++i) {
    if (fx[i].diverged()) return "not reached before FxDMLMS itself diverges";
    if (non[i].diverged())
      return "μ = " + fmt("%.4g", sw.mu[i]) + ", where non-cooperative FxLMS diverges (" +
             std::to_string(non[i].diverged_trials) + " of " + std::to_string(sw.trials) + " trials)";
    const double gap = attenuation_db(sw, non[i]) - attenuation_db(sw, fx[i]);
    if (gap > 3.0) {
      std::string s = "μ = " + fmt("%.4g", sw.mu[i]) + " (gap " + fmt("%.2f", gap) + " dB)";
      if (i > 0) {
        const double f = (3.0 - prev_gap) / (gap - prev_gap);
        s += "; interpolated in log μ, the gap reaches 3 dB at μ ≈ " +
             fmt("%.4g", sw.mu[i - 1] * std::pow(sw.mu[i] / sw.mu[i - 1], f));
      }
      return s;
    }
    prev_gap = gap;
  }
  return "not reached on the grid (largest gap " + fmt("%.2f", prev_gap) + " dB)";
}

void run_e3_stepsize(Context& cx) {
  std::vector<SweepRun> runs;
  runs.push_back(e3_sweep(cx, ""));
  runs.push_back(e3_sweep(cx, cx.opt.error_snr.empty() ? stepsize_error_snr() : cx.opt.error_snr));
  std::ostringstream csv, search;
  csv << "sweep,error_snr_db,mu,curve,attenuation_db,residual_db,above_floor_db,floor_attenuation_db,"
         "settle_iterations,diverged_trials,trials,watchdog_resets,mu_max\n";
  search << "sweep,error_snr_db,mu,converged,diverged_trials,trials\n";
  auto num = [](double v, const char* f) { return std::isfinite(v) ? fmt(f, v) : std::string(); };
  for (const SweepRun& r : runs) {
    const double floor = r.sc.mean_floor(), floor_att = db(r.sc.mean_floor() / r.sc.mean_d_power());
    for (std::size_t v = 0; v < r.sweep.names.size(); ++v)
      for (std::size_t i = 0; i < r.sweep.mu.size(); ++i) {
        const ex::E3SweepPoint& p = r.sweep.points[v][i];
        csv << r.tag << ',' << r.snr << ',' << g17(r.sweep.mu[i]) << ',' << r.sweep.names[v] << ','
            << num(attenuation_db(r.sweep, p), "%.6f") << ',' << num(db(p.residual), "%.6f") << ','
            << num(db(p.residual / floor), "%.6f") << ',' << fmt("%.6f", floor_att) << ',' << num(p.settle, "%.0f")
            << ',' << p.diverged_trials << ',' << r.sweep.trials << ',' << p.resets << ',' << g17(r.limit.mu_max)
            << "\n";
      }
    for (const auto& p : r.limit.probes)
      search << r.tag << ',' << r.snr << ',' << g17(p.mu) << ',' << (p.converged ? 1 : 0) << ',' << p.diverged_trials
             << ',' << cx.opt.trials << "\n";
  }
  write_file(cx.dir, "e3_stepsize.csv", csv.str());
  write_file(cx.dir, "e3_stepsize_search.csv", search.str());

  auto& s = cx.summary;
  s << "## e3-stepsize (steady state and convergence time against μ1 = μ2)\n\n";
  e3_parameters(cx, runs[0].sc);
  s << "- Curves: FxDMLMS (Metropolis), centralized FxLMS (fusion centre, w ← w + (μ1/N) Σ_k e_k x'_k), "
    << "non-cooperative FxLMS (combination = none), single-rate FxDLMS (M2 = 0, Metropolis); μ1 = μ2 = μ; "
    << cx.opt.trials << " trials per point, the same trials for every curve and μ\n"
    << "- Grid: μ = " << kStepsizeSearch.mu_start << " · 2^(i/" << kStepsizeSearch.per_octave
    << ") up to μ_max, the largest step at which "
    << "FxDMLMS converges in every trial, and μ_max itself\n"
    << "- Search for μ_max: from μ = " << kStepsizeSearch.mu_start
    << " the step doubles until a probe fails, then geometric "
    << "bisection (√(lo·hi)) until hi/lo ≤ " << 1.0 + kStepsizeSearch.tolerance << "; every probe runs all "
    << cx.opt.trials << " trials of FxDMLMS\n"
    << "- A trial **diverged** when the watchdog reset a node, or ρ in its steady-state window is non-finite or "
    << "not below the primary noise there; a point with diverged trials is shown as diverged (never averaged in), "
    << "the mean of its converged trials is in the CSV\n"
    << "- Attenuation = steady-state ρ over the steady-state primary power (last 10 %); settle = first iteration "
    << "at which the 200-sample moving average of the trial-averaged ρ(n) is within 1 dB of its own steady state\n\n";
  for (const SweepRun& r : runs) {
    const ex::E3Sweep& sw = r.sweep;
    s << "### " << (r.snr.empty() ? "Noiseless error microphones" : "Error-microphone SNR " + r.snr + " dB") << "\n\n";
    error_noise_line(cx, r.sc);
    s << "- μ_max = **" << fmt("%.4g", r.limit.mu_max) << "** (FxDMLMS converges in all " << sw.trials
      << " trials; at μ = " << (r.limit.mu_fail > 0 ? fmt("%.4g", r.limit.mu_fail) : std::string("—"))
      << " it does not); probes:";
    for (const auto& p : r.limit.probes)
      s << ' ' << fmt("%.4g", p.mu) << (p.converged ? " ✓" : " ✗ (" + std::to_string(p.diverged_trials) + ")");
    s << "\n- Wiener floor (two-rate) " << fmt("%.2f", db(r.sc.mean_floor() / r.sc.mean_d_power()))
      << " dB; non-cooperative FxLMS first loses more than 3 dB against FxDMLMS at " << three_db_point(sw)
      << "\n\nAttenuation [dB] (settle time [iterations]):\n\n| μ |";
    for (const auto& v : r.variants) s << ' ' << v.label << " |";
    s << "\n|---|";
    for (std::size_t v = 0; v < r.variants.size(); ++v) s << "---|";
    s << "\n";
    for (std::size_t i = 0; i < sw.mu.size(); ++i) {
      s << "| " << fmt("%.4g", sw.mu[i]) << " |";
      for (std::size_t v = 0; v < sw.names.size(); ++v) {
        const auto& p = sw.points[v][i];
        s << ' ' << point_cell(sw, p);
        if (!p.diverged()) s << " (" << fmt("%.0f", p.settle) << ")";
        s << " |";
      }
      s << "\n";
    }
    s << "\n";
  }
  s << "Figure: `fig10_e3_stepsize.png`; data: `e3_stepsize.csv` (one row per sweep, μ and curve), "
    << "`e3_stepsize_search.csv` (the probes of the μ_max search).\n\n";
}

// ------------------------------------------------------------ E4 --------

std::string point3(const Point3& p) { return g17(p[0]) + ',' + g17(p[1]) + ',' + g17(p[2]); }

void run_e4_coupling(Context& cx) {
  ex::E4Options o;
  o.seed = cx.opt.seed;
  if (cx.opt.iterations) o.iterations = cx.opt.iterations;
  std::fprintf(stderr, "  e4-coupling: the room and the multichannel Wiener floors\n");
  const ex::E4Scenario sc = ex::make_e4_scenario(o);
  ex::RunOptions run = cx.run();
  run.progress = progress_bar("e4-coupling");
  const ex::E4Result r = ex::run_e4(sc, run);
  const auto& algs = ex::e4_algorithms();
  const std::vector<double> floor_db = sc.floor_db();
  const std::size_t nc = o.couplings.size(), last = nc - 1;

  std::ostringstream csv;
  csv << "coupling,wiener_floor_db";
  for (Algorithm a : algs)
    csv << ",attenuation_db_" << to_string(a) << ",resets_" << to_string(a) << ",diverged_" << to_string(a);
  csv << "\n";
  for (std::size_t c = 0; c < nc; ++c) {
    csv << g17(o.couplings[c]) << ',' << fmt("%.6f", floor_db[c]);
    for (std::size_t a = 0; a < algs.size(); ++a)
      csv << ',' << fmt("%.6f", r.points[a][c].attenuation_db) << ',' << r.points[a][c].resets << ','
          << r.points[a][c].diverged_trials;
    csv << "\n";
  }
  write_file(cx.dir, "e4_coupling.csv", csv.str());
  // Learning curves at the last coupling, with the floor in ρ's units
  // (the floor's power per node and unit source power; x has unit variance).
  const std::vector<double> floor_rho(r.primary.size(), sc.floor_power[last] / static_cast<double>(o.nodes));
  std::vector<std::pair<std::string, const std::vector<double>*>> cols;
  cols.emplace_back("primary_db", &r.primary);
  for (std::size_t a = 0; a < algs.size(); ++a)
    cols.emplace_back("residual_db_" + r.learning.names[a], &r.learning.values[a]);
  cols.emplace_back("wiener_floor_db", &floor_rho);
  write_file(cx.dir, "e4_learning.csv", curves_csv(cols));
  std::ostringstream lay;
  lay << "node,speaker_x,speaker_y,speaker_z,mic_x,mic_y,mic_z\n";
  for (std::size_t k = 0; k < o.nodes; ++k)
    lay << k << ',' << point3(sc.layout.speakers[k]) << ',' << point3(sc.layout.mics[k]) << "\n";
  lay << "source," << point3(sc.layout.source) << ",,,\n";
  write_file(cx.dir, "e4_layout.csv", lay.str());
  write_file(cx.dir, "e4_edges.csv", edges_csv(sc.graph));
  std::ostringstream room;
  room << "size_x,size_y,size_z\n" << point3(o.room.size) << "\n";
  write_file(cx.dir, "e4_room.csv", room.str());

  auto& s = cx.summary;
  s << "## e4-coupling (beyond the paper: every loudspeaker reaches every error microphone)\n\n"
    << "- room: " << fmt("%g", o.room.size[0]) << " × " << fmt("%g", o.room.size[1]) << " × "
    << fmt("%g", o.room.size[2]) << " m, beta = " << fmt("%g", o.room.beta) << ", image-source order " << o.room.order
    << ", fs = " << fmt("%g", o.room.sample_rate) << " Hz, c = " << fmt("%g", o.room.sound_speed) << " m/s; source at ("
    << fmt("%g", o.source[0]) << ", " << fmt("%g", o.source[1]) << ", " << fmt("%g", o.source[2])
    << ") m, its signal (white, unit variance) is the shared reference x\n"
    << "- nodes: " << graph_summary(sc.graph) << " (radius " << fmt("%g", o.radius)
    << "); speakers at the graph positions scaled to the floor plan (0.5 m margin) at 1.2 m, each error mic 0.1 m "
       "from its speaker towards the room's centre\n"
    << "- paths: p_l " << o.primary_taps << " taps (bulk delay " << o.primary_delay << "), s_lk " << o.secondary_taps
    << " taps (every direct path kept); the cross paths s_lk, l ≠ k, scaled by the coupling; ŝ = s\n"
    << "- controllers: M1 = " << o.fast_taps << ", M2 = " << o.slow_taps << ", Δ = " << o.decimation
    << ", plain LMS, μ1 = μ2 = " << fmt("%g", o.mu) << " (multichannel: μ/N), Metropolis weights, f64 reference path\n"
    << "- " << o.iterations << " iterations, " << cx.opt.trials
    << " trials; attenuation A = 10 log10(Σ_l e_l² / Σ_l d_l²) "
    << "over the last " << fmt("%g", 100.0 * o.tail_fraction) << " % of the iterations, all trials; the multichannel "
    << "Wiener floor from a record of " << o.floor_record << " samples\n\n";
  s << "| coupling | Wiener floor [dB] |";
  for (Algorithm a : algs) s << ' ' << to_string(a) << " [dB] |";
  s << "\n|---|---|";
  for (std::size_t a = 0; a < algs.size(); ++a) s << "---|";
  s << "\n";
  for (std::size_t c = 0; c < nc; ++c) {
    s << "| " << fmt("%g", o.couplings[c]) << " | " << fmt("%.2f", floor_db[c]) << " |";
    for (std::size_t a = 0; a < algs.size(); ++a) {
      const ex::E4Point& p = r.points[a][c];
      s << ' ' << fmt("%.2f", p.attenuation_db);
      if (p.diverged_trials)
        s << " (diverged in " << p.diverged_trials << " of " << cx.opt.trials << " trials, " << p.resets
          << " watchdog resets)";
      s << " |";
    }
    s << "\n";
  }
  const std::size_t mc = 2, ad = 1;  // e4_algorithms(): fxdmlms, adfxlms, multichannel, none
  double worst = -1e300;
  for (std::size_t c = 0; c < nc; ++c) worst = std::max(worst, r.points[mc][c].attenuation_db - floor_db[c]);
  s << "\n- multichannel above the multichannel Wiener floor: at most " << fmt("%.2f", worst)
    << " dB over the coupling values\n"
    << "- adfxlms above multichannel at coupling " << fmt("%g", o.couplings[last]) << ": "
    << fmt("%.2f", r.points[ad][last].attenuation_db - r.points[mc][last].attenuation_db) << " dB\n\n"
    << "Figures: `fig_e4_coupling.png` (attenuation against coupling), `fig_e4_learning.png` (learning curves at "
       "coupling "
    << fmt("%g", o.couplings[last])
    << "), `fig_e4_room.png` (layout); data: `e4_coupling.csv`, `e4_learning.csv` (dB), "
    << "`e4_layout.csv`, `e4_edges.csv`, `e4_room.csv`.\n\n";
}

// ------------------------------------------------------- path change ----

void run_path_change(Context& cx) {
  ex::PathChangeOptions o;
  o.scenario.seed = cx.opt.seed;
  std::fprintf(stderr, "  path-change: fixed model, online modelling, two noise-free references\n");
  ex::RunOptions run = cx.run();
  run.progress = progress_bar("path-change");
  const ex::PathChangeResult r = ex::run_path_change(o, run);
  const ex::PathChangeSummary m = ex::summarize(r);
  const auto att = [](double e, double d) { return fmt("%.4f", 10.0 * std::log10(e / d)); };
  std::ostringstream csv;
  csv << "time_s,primary_db,attenuation_db_fixed,attenuation_db_online,attenuation_db_ideal_before,"
         "attenuation_db_ideal_after,model_error_db_online,model_error_db_fixed,noise_rms_online\n";
  for (std::size_t i = 0; i < r.time.size(); ++i)
    csv << fmt("%.4f", r.time[i]) << ',' << fmt("%.4f", db(r.primary[i])) << ',' << att(r.fixed[i], r.primary[i]) << ','
        << att(r.online[i], r.primary[i]) << ',' << att(r.ideal_before[i], r.primary[i]) << ','
        << att(r.ideal_after[i], r.primary[i]) << ',' << fmt("%.4f", db(r.model_error[i])) << ','
        << fmt("%.4f", db(r.fixed_model_error[i])) << ',' << fmt("%.6f", r.noise_rms[i]) << "\n";
  write_file(cx.dir, "path_change.csv", csv.str());
  std::ostringstream ev;
  ev << "change_at_s,extra_delay,gain\n" << g17(o.change_at) << ',' << o.extra_delay << ',' << g17(o.gain) << "\n";
  write_file(cx.dir, "path_change_event.csv", ev.str());

  const OnlineModelConfig& om = o.online;
  auto& s = cx.summary;
  s << "## path-change (beyond the paper: online secondary-path modelling)\n\n"
    << "- scenario: E3 (" << o.scenario.nodes << " nodes, M1 = " << o.scenario.fast_taps
    << ", M2 = " << o.scenario.slow_taps << ", Δ = " << o.scenario.decimation
    << ", plain LMS μ = " << fmt("%g", o.scenario.mu) << ", seed " << o.scenario.seed << ") with P delayed by "
    << o.primary_delay << " samples, at " << fmt("%g", o.sample_rate) << " Hz for " << fmt("%g", o.duration)
    << " s; the watchdog's output limit " << fmt("%g", o.output_limit) << "\n"
    << "- at " << fmt("%g", o.change_at) << " s every s_k becomes " << fmt("%g", o.gain) << " × (" << o.extra_delay
    << " zeros, then s_k)\n"
    << "- fixed: the identified ŝ = s throughout; online: "
    << (om.method == OnlineMethod::akhtar ? "akhtar" : "eriksson")
    << " from ŝ = s, L = s's length + 8, NLMS μ_s = " << fmt("%g", om.mu) << ", residual schedule at "
    << fmt("%g", om.noise_ratio_db) << " dB up to RMS " << fmt("%g", om.noise_rms)
    << ", refilter = " << (om.refilter == OnlineModelConfig::Refilter::recompute ? "recompute" : "transient")
    << "; ideal: noise-free runs with the true model, before (plant s) and after (plant s_new)\n"
    << "- " << cx.opt.trials << " trials; attenuation A = 10 log10(Σ e² / Σ d²) per " << fmt("%g", o.window)
    << " s window, all nodes and trials\n\n"
    << "| figure | value |\n|---|---|\n"
    << "| A before the change (online; fixed) | " << fmt("%.2f", m.before_db) << " dB; "
    << fmt("%.2f", m.fixed_before_db) << " dB |\n"
    << "| A over the last second, fixed ŝ | " << fmt("%.2f", m.fixed_after_db) << " dB (" << m.fixed_resets
    << " watchdog resets) |\n"
    << "| A over the last second, online | " << fmt("%.2f", m.online_after_db) << " dB (" << m.online_resets
    << " watchdog resets) |\n"
    << "| A of online over change + [2.5, 3] s | " << fmt("%.2f", m.online_at_3s_db) << " dB |\n"
    << "| online back within 3 dB of before | " << fmt("%.2f", m.recovery_s) << " s after the change |\n"
    << "| model error ‖s − ŝ‖²/‖s‖² at the end | " << fmt("%.2f", m.model_error_end_db) << " dB |\n"
    << "| cost of the auxiliary noise (A online − A ideal), before; end | " << fmt("%.2f", m.cost_before_db) << " dB; "
    << fmt("%.2f", m.cost_after_db) << " dB |\n\n"
    << "Figure: `fig_path_change.png` (attenuation and model error over time); data: `path_change.csv`, "
    << "`path_change_event.csv`.\n\n";
}

/// Runs `python script dir`; throws with the exit status on failure.
void run_plot_script(const fs::path& dir) {
  const char* py_env = std::getenv("ANC_PYTHON");
  const char* script_env = std::getenv("ANC_PLOT_SCRIPT");
  const std::string python = py_env ? py_env : "/usr/bin/python3";
  const std::string script = script_env ? script_env : ANC_SOURCE_DIR "/tools/plot_experiment.py";
  if (!fs::exists(script)) throw std::runtime_error("plot script not found: " + script + " (set ANC_PLOT_SCRIPT)");
  std::string d = dir.string();
  std::vector<char*> argv = {const_cast<char*>(python.c_str()), const_cast<char*>(script.c_str()), d.data(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot run " + python + " (set ANC_PYTHON)");
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("plot script failed: " + python + " " + script + " " + d);
}

/// --out: created if missing, and writable, before any work.
void check_out_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw std::runtime_error(dir.string() + " (--out): cannot create the folder" +
                             (ec ? ": " + ec.message() : std::string()));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw std::runtime_error(dir.string() + " (--out): cannot write in the folder: " + std::strerror(errno));
}

void run_experiment(const ExperimentOptions& o) {
  Context cx;
  cx.opt = o;
  cx.dir = o.out;
  if (!o.error_snr.empty()) {  // a bad --error-snr fails before any experiment runs
    ex::E3Options check;
    set_error_snr(check, o.error_snr);
  }
  check_out_dir(cx.dir);  // before the simulation, not after it
  const std::vector<std::string> names = o.name == "all" ? ex::experiment_names() : std::vector<std::string>{o.name};
  const std::size_t threads = o.threads ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  cx.summary << "# anc experiment " << o.name << "\n\n"
             << "Command options: trials = " << o.trials << ", seed = " << o.seed
             << ", iterations = " << (o.iterations ? std::to_string(o.iterations) : std::string("experiment default"))
             << ", threads = " << threads << " (results do not depend on the thread count)"
             << (o.error_snr.empty() ? std::string() : ", error SNR = " + o.error_snr + " dB") << "\n\n";
  std::ostringstream timing;
  const auto t_all = std::chrono::steady_clock::now();
  for (const auto& name : names) {
    const auto t0 = std::chrono::steady_clock::now();
    if (name == "e1-topology")
      run_e1_topology(cx);
    else if (name == "e1-stepsize")
      run_e1_stepsize(cx);
    else if (name == "e1-learning")
      run_e1_learning(cx);
    else if (name == "e3-topology")
      run_e3_topology(cx);
    else if (name == "e3-learning")
      run_e3_learning(cx);
    else if (name == "e3-stepsize")
      run_e3_stepsize(cx);
    else if (name == "e4-coupling")
      run_e4_coupling(cx);
    else if (name == "path-change")
      run_path_change(cx);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    timing << "- " << name << ": " << fmt("%.1f", secs) << " s\n";
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  cx.summary << "## Wall time (simulation, without plotting)\n\n"
             << timing.str() << "- total: " << fmt("%.1f", total) << " s on " << threads << " threads\n";
  write_file(cx.dir, "summary.md", cx.summary.str());
  if (!o.no_plot) run_plot_script(cx.dir);
  std::printf("anc experiment %s: %zu trials, %.1f s; results in %s\n", o.name.c_str(), o.trials, total,
              (cx.dir / "summary.md").c_str());
}

}  // namespace

void add_experiment(CLI::App& app) {
  auto opt = std::make_shared<ExperimentOptions>();
  CLI::App* sub = app.add_subcommand("experiment", "Reproduce the paper's experiments: CSV, PNG figures, summary.md");
  std::vector<std::string> choices = ex::experiment_names();
  choices.push_back("all");
  sub->add_option("name", opt->name, "Experiment")->required()->check(CLI::IsMember(choices));
  sub->add_option("--trials", opt->trials, "Monte-Carlo trials")->check(CLI::Range(1, 1000000))->capture_default_str();
  sub->add_option("--out", opt->out, "Output directory")->required();
  sub->add_option("--threads", opt->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  sub->add_option("--seed", opt->seed, "Scenario and trial seed")->capture_default_str();
  sub->add_option("--iterations", opt->iterations, "Iterations per trial (0 = E1 2000, E3 20000, E4 40000)")
      ->check(CLI::Range(0, 100000000))
      ->capture_default_str();
  sub->add_flag("--no-plot", opt->no_plot, "Write CSV and summary.md only, no PNG");
  sub->add_option("--error-snr", opt->error_snr,
                  "E3: white noise on each error microphone at this SNR over d_k [dB], or LO:HI for per-node SNRs "
                  "drawn uniformly (e3-stepsize: its second sweep, default " +
                      stepsize_error_snr() + ")");
  sub->callback([opt] { run_experiment(*opt); });
}

}  // namespace anc::cli
