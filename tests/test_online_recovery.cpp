// SPDX-License-Identifier: Apache-2.0
// What online secondary-path modelling must show (docs/online-modelling.md):
//   1. the E3 scenario (P delayed by 4 samples) at 8 kHz whose secondary
//      paths change at 5 s (+3 samples of bulk delay, gain 0.7), the
//      watchdog's output limit at 10 (unit-variance signals): with the
//      identified ŝ fixed the
//      controller loses >= 10 dB or the watchdog trips; with online
//      modelling the attenuation is back within 3 dB of the pre-change value
//      within 3 s, the model error is <= −20 dB at the end, and the residual
//      costs <= 3 dB over a noise-free run with the true model;
//   2. the tonal loopback offline, from ŝ = 0: >= 15 dB over the last 2 s.
// The watchdog resets (controllers that diverged while the model was
// wrong) are printed, not bounded.
// On failure the curves are printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "anc/sim/path_change.hpp"

using namespace anc;
using namespace anc::experiment;

namespace {

void print_curves(const PathChangeResult& r) {
  std::printf("t [s], fixed, online, ideal_before, ideal_after [dB re d], model error [dB], noise rms\n");
  for (std::size_t i = 0; i < r.time.size(); i += 5)
    std::printf("%.2f %.2f %.2f %.2f %.2f %.2f %.4f\n", r.time[i], 10 * std::log10(r.fixed[i] / r.primary[i]),
                10 * std::log10(r.online[i] / r.primary[i]), 10 * std::log10(r.ideal_before[i] / r.primary[i]),
                10 * std::log10(r.ideal_after[i] / r.primary[i]), 10 * std::log10(r.model_error[i]), r.noise_rms[i]);
}

TEST(OnlineRecovery, PathChangeRecoversWithOnlineModelling) {
  PathChangeOptions o;  // E3 (10 nodes), 8 kHz, change at 5 s: +3 samples, gain 0.7
  RunOptions run;
  run.trials = 1;
  run.threads = 1;
  const PathChangeResult r = run_path_change(o, run);
  const PathChangeSummary s = summarize(r);
  std::printf(
      "before %.2f dB (fixed %.2f), fixed after %.2f dB, %llu resets; online after %.2f dB, at 3 s %.2f dB, "
      "recovery %.2f s, model error %.2f dB, cost before %.2f dB, after %.2f dB\n",
      s.before_db, s.fixed_before_db, s.fixed_after_db, static_cast<unsigned long long>(s.fixed_resets),
      s.online_after_db, s.online_at_3s_db, s.recovery_s, s.model_error_end_db, s.cost_before_db, s.cost_after_db);
  const bool fixed_lost = s.fixed_after_db - s.fixed_before_db >= 10.0 || s.fixed_resets > 0;
  EXPECT_TRUE(fixed_lost);
  EXPECT_LE(s.online_at_3s_db, s.before_db + 3.0);
  EXPECT_LE(s.recovery_s, 3.0);
  EXPECT_LE(s.model_error_end_db, -20.0);
  EXPECT_LE(s.cost_before_db, 3.0);
  EXPECT_LE(s.cost_after_db, 3.0);
  if (HasFailure()) print_curves(r);
}

TEST(OnlineRecovery, TonalLoopFromZeroModel) {
  const TonalFromZeroOptions o = default_tonal_from_zero();
  const TonalFromZeroResult r = run_tonal_from_zero(o);
  const double a = r.attenuation_db(o.duration - 2.0, o.duration);
  std::printf("tonal from ŝ = 0: %.2f dB over the last 2 s, model error %.2f dB, %llu resets\n", a,
              10 * std::log10(r.model_error.back()), static_cast<unsigned long long>(r.resets));
  EXPECT_LE(a, -15.0);
  if (HasFailure())
    for (std::size_t i = 0; i < r.time.size(); ++i)
      std::printf("%.2f %.2f %.2f\n", r.time[i], 10 * std::log10(r.residual[i] / r.primary[i]),
                  10 * std::log10(r.model_error[i]));
}

}  // namespace
