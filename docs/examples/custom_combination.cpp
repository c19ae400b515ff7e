// SPDX-License-Identifier: Apache-2.0
// A combination rule of one's own, run through the experiment API: the E3
// ANC scenario (SPEC §7, fewer iterations and trials) with Metropolis
// weights and with a "lazy" rule, c_kk = 1/2 and the other half shared
// equally by the neighbours. Both run as variants of anc::experiment::run_e3
// (trials in parallel, identical for any thread count). Prints the
// steady-state residual of each against the Wiener floor; exits 0 when both
// converge (residual under a tenth of the primary noise power).
#include <cmath>
#include <cstdio>

#include "anc/sim/experiment.hpp"

namespace ex = anc::experiment;

// Column-stochastic: column k holds the weights node k gives to its
// neighbourhood, and sums to one.
anc::CombinationMatrix lazy_rule(const anc::Graph& g) {
  anc::CombinationMatrix m;
  m.nodes = g.nodes;
  m.c.assign(g.nodes * g.nodes, 0.0);
  for (std::size_t k = 0; k < g.nodes; ++k) {
    const auto& nb = g.adjacency[k];
    m.c[k + k * g.nodes] = nb.empty() ? 1.0 : 0.5;
    for (const auto l : nb) m.c[l + k * g.nodes] = 0.5 / static_cast<double>(nb.size());
  }
  return m;
}

int main() {
  ex::E3Options o;
  o.iterations = 6000;
  o.floor_record = 20000;
  const ex::E3Scenario sc = ex::make_e3_scenario(o);

  ex::Variant metropolis{"metropolis", "Metropolis", sc.anc.config, ex::Kernel::f64};
  ex::Variant lazy{"lazy", "c_kk = 1/2", sc.anc.config, ex::Kernel::f64};
  lazy.config.combination = lazy_rule(sc.anc.graph);
  ex::RunOptions run;
  run.trials = 4;
  const ex::E3Result r = ex::run_e3(sc, {metropolis, lazy}, run);

  const double floor_db = 10.0 * std::log10(sc.mean_floor());
  const double d_db = 10.0 * std::log10(sc.mean_d_power());
  bool ok = true;
  for (const char* name : {"metropolis", "lazy"}) {
    const double rho = ex::steady_state(r.residual.at(name));
    std::printf("%-10s steady-state residual %.1f dB (primary %.1f dB, Wiener floor %.1f dB)\n", name,
                10.0 * std::log10(rho), d_db, floor_db);
    ok = ok && rho < 0.1 * sc.mean_d_power();
  }
  return ok ? 0 : 1;
}
