// SPDX-License-Identifier: Apache-2.0
// The live loop without audio hardware: anc plant's room (engine/room.hpp)
// and anc live's engine (tools/live/live.toml) in the loop exactly as on the
// JACK loopback (the plant hears y one period late), plus the divergence
// supervisor of anc live (tools/anc/live_supervisor.hpp), and its summary of
// the last third with and without the rows an xrun touched (live_common.hpp);
// the coupled room with adfxlms, and the loader's coupled model.
//
// Why: a tonal FxNLMS loop diverges once the step is too large for the loop
// delay and the phase error of the identified model at the tone (measured on
// the loopback: μ = 0.05 diverged with models off by 20–40° at 150 Hz; the
// loop alignment itself never moved). These tests pin the default step's
// margin and the recovery.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "anc/io/config_error.hpp"
#include "anc/sim/image_source.hpp"
#include "anc/sim/room.hpp"
#include "anc/sim/scenario.hpp"
#include "live_common.hpp"
#include "live_config.hpp"
#include "live_report.hpp"
#include "live_supervisor.hpp"

namespace anc {
namespace {

constexpr std::size_t kPeriod = 64;
constexpr double kRate = 16000.0;
constexpr double kPi = 3.14159265358979323846;

RoomConfig loopback_room() {  // tools/live/plant_tonal.toml
  RoomConfig r;
  r.nodes = 4;
  r.sample_rate = kRate;
  r.source = RoomSource::tonal;
  r.level = 0.1;
  r.frequency = 150.0;
  r.harmonics = 4;
  Rng p(1, 1000), s(1, 1001);  // anc plant's default paths
  r.primary = {random_path(p, 16)};
  r.secondary = {random_path(s, 8)};
  return r;
}

/// The true secondary response as anc live sees it (one JACK period of loop
/// delay in front), `taps` long, every frequency's phase shifted by `deg`.
std::vector<double> rotated_model(const Room& room, std::size_t taps, double deg) {
  std::vector<double> h(kPeriod, 0.0);
  for (double v : room.secondary_response(0)) h.push_back(v);
  h.resize(taps, 0.0);
  const std::size_t n = 1024;
  std::vector<std::complex<double>> H(n / 2 + 1);
  const std::complex<double> rot = std::polar(1.0, deg * kPi / 180.0);
  for (std::size_t f = 0; f <= n / 2; ++f) {
    std::complex<double> acc;
    for (std::size_t i = 0; i < h.size(); ++i) acc += h[i] * std::polar(1.0, -2.0 * kPi * double(f * i) / double(n));
    H[f] = (f == 0 || f == n / 2) ? std::complex<double>(acc.real(), 0.0) : acc * rot;
  }
  std::vector<double> out(taps);
  for (std::size_t i = 0; i < taps; ++i) {
    double v = H[0].real() + H[n / 2].real() * ((i % 2) ? -1.0 : 1.0);
    for (std::size_t f = 1; f < n / 2; ++f)
      v += 2.0 * (H[f] * std::polar(1.0, 2.0 * kPi * double(f * i) / double(n))).real();
    out[i] = v / double(n);
  }
  return out;
}

struct LoopResult {
  double final_db = 0.0;  // e²/d² over the last 2 s
  std::size_t recoveries = 0;
  bool gave_up = false;
  double mu_end = 0.0;
};

/// 1 s of the room alone, 1 s of bypassed warm-up (the ANC-off reference), then
/// ANC on until `seconds`; the supervisor (if given) acts like anc live's control thread.
LoopResult run_loop(double model_deg, double mu, double seconds, const cli::SupervisorSettings* sup_settings) {
  cli::LiveConfig lc = cli::load_live_config(ANC_SOURCE_DIR "/tools/live/live.toml");
  EngineConfig c = lc.run.engine;
  RoomConfig rc = loopback_room();
  Room room(rc);
  c.secondary_model = {rotated_model(room, 128, model_deg)};
  if (mu > 0) c.mu_fast = c.mu_slow = mu;
  c.telemetry_capacity = 1 << 12;
  const std::size_t n = c.nodes;
  Engine<float> engine(c);
  cli::LiveSupervisor sup(sup_settings ? *sup_settings : cli::SupervisorSettings{}, n, c.mu_fast, c.mu_slow);

  std::vector<float> x(n * kPeriod), e(n * kPeriod), y(n * kPeriod, 0.f), heard(n * kPeriod, 0.f);
  std::vector<const float*> yp(n);
  std::vector<float*> xp(n), ep(n);
  for (std::size_t k = 0; k < n; ++k) {
    yp[k] = heard.data() + k * kPeriod;
    xp[k] = x.data() + k * kPeriod;
    ep[k] = e.data() + k * kPeriod;
  }
  const std::size_t second = static_cast<std::size_t>(kRate) / kPeriod;
  const std::size_t blocks = static_cast<std::size_t>(seconds * kRate) / kPeriod;
  const std::size_t tail_from = blocks - 2 * second;
  (void)engine.control().try_push({ControlMessage::Kind::bypass_on, -1, 0.0});
  std::vector<double> ref(n, 0.0);
  double sd = 0, se = 0;
  LoopResult res;
  for (std::size_t b = 0; b < blocks; ++b) {
    RoomBlock rb;
    room.process(yp, xp, ep, kPeriod, rb);
    if (b >= second) {  // the engine connects after the room's ANC-off second
      const double t = double((b - second + 1) * kPeriod) / kRate;  // the engine's audio time
      if (b == 2 * second) {
        (void)engine.control().try_push({ControlMessage::Kind::bypass_off, -1, 0.0});
        for (double& r : ref) r /= double(second);
        if (sup_settings) sup.start(t, ref);
      }
      BlockIo<float> io;
      io.frames = kPeriod;
      io.x = {x.data(), kPeriod};
      io.d = {e.data(), kPeriod};
      io.y = {y.data(), kPeriod};
      engine.process(io);
      heard = y;  // the next period's plant input
      TelemetryRecord tr;
      while (engine.telemetry().try_pop(tr)) {
        if (tr.kind != TelemetryRecord::Kind::node_block) continue;
        if (b < 2 * second)
          ref[tr.node] += tr.error_power;
        else
          sup.add(tr.node, tr.error_power);
      }
      switch (sup.poll(t)) {
        case cli::LiveSupervisor::Action::stop_and_reset:
          (void)engine.control().try_push({ControlMessage::Kind::bypass_on, -1, 0.0});
          (void)engine.control().try_push({ControlMessage::Kind::reset, -1, 0.0});
          break;
        case cli::LiveSupervisor::Action::resume:
          (void)engine.control().try_push({ControlMessage::Kind::set_mu_fast, -1, sup.mu_fast()});
          (void)engine.control().try_push({ControlMessage::Kind::set_mu_slow, -1, sup.mu_slow()});
          (void)engine.control().try_push({ControlMessage::Kind::bypass_off, -1, 0.0});
          break;
        case cli::LiveSupervisor::Action::give_up:
          res.gave_up = true;
          break;
        case cli::LiveSupervisor::Action::none:
          break;
      }
    }
    if (b >= tail_from)
      for (std::size_t k = 0; k < n; ++k) {
        sd += rb.d2[k];
        se += rb.e2[k];
      }
  }
  res.final_db = 10.0 * std::log10(std::max(se, 1e-300) / sd);
  res.recoveries = sup.recoveries();
  res.mu_end = sup.mu_fast();
  return res;
}

// The default step of tools/live/live.toml converges on the loopback's tonal
// noise with models off by ±45° at every frequency (identified models were off
// by up to ±42° at 150 Hz), without the supervisor.
TEST(LiveLoop, DefaultStepToleratesModelPhaseErrors) {
  for (double deg : {0.0, 45.0, -45.0}) {
    const LoopResult r = run_loop(deg, 0.0, 8.0, nullptr);
    EXPECT_LT(r.final_db, -25.0) << "model phase error " << deg << " degrees";
  }
}

// The old default (μ = 0.05) with a 30° model error diverges (the +133 dB
// failure of the loopback test; filter.output_limit = 1 now bounds the
// loudspeaker, and with it the residual, to about +15 dB over ANC off: still
// well beyond the supervisor's 6 dB) ...
TEST(LiveLoop, TooLargeStepDivergesWithoutSupervisor) {
  const LoopResult r = run_loop(30.0, 0.05, 6.0, nullptr);
  EXPECT_GT(r.final_db, 10.0);
}

// ... and the supervisor recovers it: ANC off, reset, half the step, on again.
TEST(LiveLoop, SupervisorRecoversFromDivergence) {
  cli::SupervisorSettings s;
  const LoopResult r = run_loop(30.0, 0.05, 8.0, &s);
  EXPECT_GE(r.recoveries, 1u);
  EXPECT_FALSE(r.gave_up);
  EXPECT_LE(r.mu_end, 0.025 + 1e-12);
  EXPECT_LT(r.final_db, -25.0);
}

// A step that no back-off rescues in time: ANC is left off (e = d, not louder).
TEST(LiveLoop, SupervisorGivesUpAndLeavesAncOff) {
  cli::SupervisorSettings s;
  s.max_recoveries = 1;
  const LoopResult r = run_loop(30.0, 1.0, 8.0, &s);
  EXPECT_TRUE(r.gave_up);
  EXPECT_EQ(r.recoveries, 2u);
  EXPECT_NEAR(r.final_db, 0.0, 0.5);
}

/// Feeds `sup` the per-node powers every 4 ms from t until `until` (t advances)
/// and returns its first action other than none, or none.
cli::LiveSupervisor::Action run_until(cli::LiveSupervisor& sup, double& t, double until,
                                      std::initializer_list<double> powers) {
  while (t < until) {
    t += 0.004;
    std::size_t k = 0;
    for (const double p : powers) sup.add(k++, p);
    const auto a = sup.poll(t);
    if (a != cli::LiveSupervisor::Action::none) return a;
  }
  return cli::LiveSupervisor::Action::none;
}

TEST(LiveSupervisor, StateMachine) {
  cli::SupervisorSettings s;  // +6 dB over 0.2 s, flush 0.2 s, back-off 0.5, 4 recoveries
  cli::LiveSupervisor sup(s, 2, 0.04, 0.02);
  using A = cli::LiveSupervisor::Action;
  EXPECT_EQ(sup.poll(10.0), A::none);  // not started
  sup.start(1.0, {1.0, 2.0});
  double t = 1.0;
  const auto feed = [&](double p0, double p1, double until) { return run_until(sup, t, until, {p0, p1}); };
  EXPECT_EQ(feed(0.1, 7.0, 3.0), A::none);            // node 2 at +5.4 dB: below the threshold
  EXPECT_EQ(feed(0.1, 9.0, 4.0), A::stop_and_reset);  // +6.5 dB
  EXPECT_EQ(sup.diverged_node(), 1);
  EXPECT_DOUBLE_EQ(sup.mu_fast(), 0.02);
  EXPECT_DOUBLE_EQ(sup.mu_slow(), 0.01);
  const double stopped = t;
  EXPECT_EQ(feed(100.0, 100.0, 10.0), A::resume);  // ignored while flushing
  EXPECT_NEAR(t - stopped, 0.2, 0.005);
  sup.set_mu(0.08, 0.08);                              // a key press: later back-offs start there
  EXPECT_EQ(feed(5.0, 1.0, 10.0), A::stop_and_reset);  // node 1 at +7 dB
  EXPECT_EQ(sup.diverged_node(), 0);
  EXPECT_DOUBLE_EQ(sup.mu_fast(), 0.04);
  for (int i = 0; i < 3; ++i) {  // recoveries 3 and 4
    EXPECT_EQ(feed(0.0, 0.0, 100.0), A::resume);
    EXPECT_EQ(feed(5.0, 1.0, 100.0), A::stop_and_reset);
  }
  EXPECT_EQ(sup.recoveries(), 5u);
  EXPECT_DOUBLE_EQ(sup.mu_fast(), 0.08 / 8);  // recoveries 2–4 halved it; the fifth does not
  EXPECT_EQ(feed(0.0, 0.0, 100.0), A::give_up);
  EXPECT_EQ(sup.state(), cli::LiveSupervisor::State::gave_up);
  EXPECT_EQ(feed(50.0, 50.0, 110.0), A::none);

  cli::LiveSupervisor late(s, 1, 0.1, 0.1);  // silent warm-up: the first window with signal is the reference
  late.start(0.0, {0.0});
  t = 0.0;
  const auto feed1 = [&](double p, double until) { return run_until(late, t, until, {p}) != A::none; };
  EXPECT_FALSE(feed1(0.0, 0.5));
  EXPECT_FALSE(feed1(1.0, 1.0));
  EXPECT_TRUE(feed1(5.0, 2.0));

  // The delay-limited cap, and the watchdog's grace window (once per 5 windows).
  cli::LiveSupervisor capped(s, 1, 0.1, 0.1, 0.015);
  capped.start(0.0, {1.0});
  t = 0.0;
  const auto feed2 = [&](double p, double until) { return run_until(capped, t, until, {p}); };
  capped.watchdog_reset(0.0);
  EXPECT_EQ(feed2(50.0, 0.39), A::none);  // the grace window and the first judged one started at 0.2 s
  EXPECT_EQ(feed2(50.0, 0.42), A::stop_and_reset);
  EXPECT_DOUBLE_EQ(capped.mu_fast(), 0.015);
  EXPECT_EQ(feed2(1.0, 1.0), A::resume);
  capped.watchdog_reset(t);  // within 5 windows of the last grace: none
  EXPECT_EQ(feed2(50.0, t + 0.25), A::stop_and_reset);
  EXPECT_DOUBLE_EQ(capped.mu_fast(), 0.0075);

  cli::SupervisorSettings off;
  off.enabled = false;
  cli::LiveSupervisor idle(off, 1, 0.1, 0.1);
  idle.start(0.0, {1.0});
  for (double u = 0.0; u < 2.0; u += 0.01) {
    idle.add(0, 1e6);
    EXPECT_EQ(idle.poll(u), A::none);
  }
}

}  // namespace
}  // namespace anc

// anc live's summary: rows before `from` never count (a row at `from` does);
// without skipping, the plain mean of the rest; skipping, the row in which the
// xrun count rose and the row before it go (the glitch sits in the row before:
// the callback after an xrun reports it), the row after stays. Expected
// values by hand, in dB of the mean power.
TEST(LiveSummary, TailWithAndWithoutTheXrunRows) {
  using anc::cli::summarize_tail;
  // 10 rows at t = 0.0, 0.1, ..., 2 nodes, ANC-off level 1 and 2; the tail
  // from t = 0.5 (rows 5..9).
  std::vector<std::vector<double>> rows(10, std::vector<double>{0.01, 0.02});
  std::vector<double> t(10);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.1 * static_cast<double>(i);
  const double from = t[5];
  rows[2] = {5.0, 5.0};                                                     // before the tail: ignored
  rows[7] = {1.0, 2.0};                                                     // the glitch of an xrun ...
  rows[9] = {0.04, 0.08};                                                   // after it: stays
  const std::vector<std::uint64_t> xruns = {1, 1, 1, 1, 1, 1, 1, 1, 2, 2};  // ... counted in row 8
  const std::vector<double> ref = {1.0, 2.0};

  const anc::cli::LiveTail all = summarize_tail(rows, t, xruns, 2, ref, from, false);
  ASSERT_EQ(all.rows, 5u);
  const double mean_all = (3 * 0.01 + 1.0 + 0.04) / 5;  // node 1; node 2 is twice it against twice the level
  EXPECT_NEAR(all.att[0], 10 * std::log10(mean_all), 1e-9);
  EXPECT_NEAR(all.att[1], 10 * std::log10(mean_all), 1e-9);
  EXPECT_NEAR(all.total, 10 * std::log10(3 * mean_all / 3.0), 1e-9);

  // The count rose in row 8: rows 7 and 8 go; 5, 6 and 9 stay.
  const anc::cli::LiveTail clean = summarize_tail(rows, t, xruns, 2, ref, from, true);
  ASSERT_EQ(clean.rows, 3u);
  const double mean_clean = (2 * 0.01 + 0.04) / 3;
  EXPECT_NEAR(clean.att[0], 10 * std::log10(mean_clean), 1e-9);
  EXPECT_NEAR(clean.att[1], 10 * std::log10(mean_clean), 1e-9);
  EXPECT_NEAR(clean.total, 10 * std::log10(mean_clean), 1e-9);

  // An xrun counted only at the end of the run marks the last row.
  EXPECT_EQ(summarize_tail(rows, t, xruns, 3, ref, from, true).rows, 2u);
  // No xrun: both figures are the same rows.
  const std::vector<std::uint64_t> none(10, 4);
  EXPECT_EQ(summarize_tail(rows, t, none, 4, ref, from, true).rows, 5u);
  // No ANC-off level heard (0): no figure for that node, nor in total; the
  // other node keeps its own.
  const anc::cli::LiveTail unknown = summarize_tail(rows, t, none, 4, {0.0, 2.0}, from, true);
  EXPECT_TRUE(std::isnan(unknown.att[0]));
  EXPECT_NEAR(unknown.att[1], 10 * std::log10(mean_all), 1e-9);
  EXPECT_TRUE(std::isnan(unknown.total));
}

// Rows in which the inputs were silent (or not finite) never count: a plant
// that stopped leaves rows of digital silence, which would read as -300 dB.
TEST(LiveSummary, SilentRowsDoNotCount) {
  using anc::cli::summarize_tail;
  std::vector<std::vector<double>> rows(6, std::vector<double>{0.01, 0.02});
  std::vector<double> t(6);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.1 * static_cast<double>(i);
  rows[4] = {1e-30, 1e-30};  // the plant stopped in row 4: what the sounding blocks left
  rows[5] = {0.0, 0.0};
  const std::vector<char> silent = {0, 0, 0, 0, 1, 1};
  const std::vector<std::uint64_t> none(6, 0);
  const std::vector<double> ref = {1.0, 2.0};
  const anc::cli::LiveTail tail = summarize_tail(rows, t, none, 0, ref, 0.0, false, silent);
  ASSERT_EQ(tail.rows, 4u);
  EXPECT_NEAR(tail.att[0], -20.0, 1e-9);
  EXPECT_NEAR(tail.att[1], -20.0, 1e-9);
  EXPECT_NEAR(tail.total, -20.0, 1e-9);
  // Only silent rows in the tail: no figure at all.
  const anc::cli::LiveTail none_left = summarize_tail(rows, t, none, 0, ref, t[4], false, silent);
  EXPECT_EQ(none_left.rows, 0u);
  EXPECT_TRUE(std::isnan(none_left.att[0]) && std::isnan(none_left.att[1]) && std::isnan(none_left.total));
}

// A node that ends louder than with ANC off fails the run; a quieter one does not.
TEST(LiveSummary, LouderThanAncOffIsNotOk) {
  anc::cli::LiveResult r;
  r.nodes = 2;
  r.rate = 16000;
  r.on_at = 0.0;
  r.t_end = 0.6;
  r.row_s = 0.1;
  r.reference = {1.0, 1.0};
  for (int i = 0; i < 6; ++i) {
    r.history.push_back({0.1, 2.0});  // node 2: +3 dB
    r.history_t.push_back(0.1 * i);
    r.history_xruns.push_back(0);
    r.history_void.push_back(0);
  }
  anc::cli::LiveResult louder = r;
  anc::cli::judge_live_result(louder);
  EXPECT_EQ(louder.exit_code, 1);
  EXPECT_NE(louder.stop_reason.find("node 2 ended louder"), std::string::npos) << louder.stop_reason;
  for (auto& row : r.history) row[1] = 0.5;
  anc::cli::LiveResult quiet = r;
  anc::cli::judge_live_result(quiet);
  EXPECT_EQ(quiet.exit_code, 0);
  // Watchdog resets before the last third (a NaN input) are fine; one in it
  // (a model the engine cannot use) is not.
  r.history_resets = {0, 4, 4, 4, 4, 4};
  r.watchdog_resets = 4;
  anc::cli::LiveResult early = r;
  anc::cli::judge_live_result(early);
  EXPECT_EQ(early.exit_code, 0) << early.stop_reason;
  r.watchdog_resets = 5;
  anc::cli::judge_live_result(r);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stop_reason.find("watchdog"), std::string::npos) << r.stop_reason;
}

// The coupled room of tools/loopback --coupled without JACK: the room of
// tools/live/plant_coupled.toml (built here with the same figures), anc
// live's engine from tools/live/live_coupled.toml (adfxlms, plain LMS) with
// the plant's true N x N matrix behind one period as its model (what anc
// identify measures), in the loop with one period of delay. And the loader's
// handling of a coupled model.
namespace anc {
namespace {

RoomConfig coupled_room_config() {  // tools/live/plant_coupled.toml
  ShoeboxRoom shoebox;
  shoebox.size = {4.0, 3.0, 2.5};
  shoebox.beta = 0.5;
  shoebox.order = 2;
  shoebox.sample_rate = kRate;
  const RoomLayout layout = default_room_layout(shoebox, make_ring(4), {1.0, 1.2, 1.5});
  RoomPaths paths = room_paths(shoebox, layout, 256, 256, 0, 1.0);
  RoomConfig r;
  r.nodes = 4;
  r.sample_rate = kRate;
  r.source = RoomSource::tonal;
  r.level = 0.1;
  r.frequency = 150.0;
  r.harmonics = 4;
  r.primary = std::move(paths.primary);
  r.secondary_matrix = std::move(paths.secondary);
  return r;
}

/// e²/d² in dB per node over the last 3 s of `seconds` of ANC (after 1 s of
/// the room alone and 1 s of bypassed warm-up).
std::vector<double> run_coupled_loop(double seconds) {
  const std::string model_path = ::testing::TempDir() + "coupled_loop_model.txt";
  Room room(coupled_room_config());
  const std::size_t n = room.nodes();
  {
    std::ofstream f(model_path);
    for (std::size_t l = 0; l < n; ++l)
      for (std::size_t k = 0; k < n; ++k) {
        std::vector<double> h(kPeriod, 0.0);
        for (double v : room.secondary_response(l, k)) h.push_back(v);
        for (std::size_t i = 0; i < h.size(); ++i) f << (i ? " " : "") << h[i];
        f << "\n";
      }
  }
  cli::LiveConfig lc = cli::load_live_config(ANC_SOURCE_DIR "/tools/live/live_coupled.toml", model_path);
  std::remove(model_path.c_str());
  EngineConfig c = lc.run.engine;
  EXPECT_TRUE(c.coupled());
  EXPECT_EQ(c.algorithm, Algorithm::adfxlms);
  EXPECT_EQ(c.secondary_model_matrix.size(), n * n);
  Engine<float> engine(c);
  std::vector<float> x(n * kPeriod), e(n * kPeriod), y(n * kPeriod, 0.f), heard(n * kPeriod, 0.f);
  std::vector<const float*> yp(n);
  std::vector<float*> xp(n), ep(n);
  for (std::size_t k = 0; k < n; ++k) {
    yp[k] = heard.data() + k * kPeriod;
    xp[k] = x.data() + k * kPeriod;
    ep[k] = e.data() + k * kPeriod;
  }
  const std::size_t second = static_cast<std::size_t>(kRate) / kPeriod;
  const std::size_t blocks = static_cast<std::size_t>((seconds + 2.0) * kRate) / kPeriod;
  std::vector<double> sd(n, 0.0), se(n, 0.0);
  (void)engine.control().try_push({ControlMessage::Kind::bypass_on, -1, 0.0});
  for (std::size_t b = 0; b < blocks; ++b) {
    RoomBlock rb;
    room.process(yp, xp, ep, kPeriod, rb);
    if (b >= second) {
      if (b == 2 * second) (void)engine.control().try_push({ControlMessage::Kind::bypass_off, -1, 0.0});
      BlockIo<float> io;
      io.frames = kPeriod;
      io.x = {x.data(), kPeriod};  // x_1: the shared reference (every x_k carries it)
      io.d = {e.data(), kPeriod};
      io.y = {y.data(), kPeriod};
      engine.process(io);
      heard = y;
    }
    if (b + 3 * second >= blocks)
      for (std::size_t k = 0; k < n; ++k) {
        sd[k] += rb.d2[k];
        se[k] += rb.e2[k];
      }
  }
  std::vector<double> att(n);
  for (std::size_t k = 0; k < n; ++k) att[k] = 10.0 * std::log10(std::max(se[k], 1e-300) / sd[k]);
  EXPECT_EQ(
      engine.watchdog_resets(0) + engine.watchdog_resets(1) + engine.watchdog_resets(2) + engine.watchdog_resets(3),
      0u);
  return att;
}

// The requirement of the JACK loopback (>= 15 dB at every node, coupling 1)
// holds in the same loop without JACK's scheduling, with the true matrix.
TEST(LiveLoop, CoupledRoomAdfxlmsAttenuatesEveryNode) {
  const std::vector<double> att = run_coupled_loop(16.0);
  for (std::size_t k = 0; k < att.size(); ++k) EXPECT_LT(att[k], -15.0) << "node " << k + 1;
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string load_error(const std::string& config, const std::string& model = "") {
  try {
    (void)cli::load_live_config(config, model);
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(LiveConfig, CoupledModelRowsAndAlgorithm) {
  const std::string base = "[network]\nnodes = 2\ntopology = \"full\"\n[filter]\nalgorithm = \"adfxlms\"\n";
  const std::string cfg = write_file("coupled_live.toml", base);
  const std::string four = write_file("coupled_model4.txt", "1 0.5\n0 0.1\n0 0.2\n1 0.4\n");
  const std::string two = write_file("coupled_model2.txt", "1 0.5\n1 0.4\n");
  const cli::LiveConfig lc = cli::load_live_config(cfg, four);
  EXPECT_TRUE(lc.run.engine.coupled());
  EXPECT_TRUE(lc.run.engine.secondary_model.empty());
  ASSERT_EQ(lc.run.engine.secondary_model_matrix.size(), 4u);
  EXPECT_EQ(lc.run.engine.secondary_model_matrix[2], (std::vector<double>{0, 0.2}));
  EXPECT_EQ(lc.run.engine.algorithm, Algorithm::adfxlms);
  // N rows: the decoupled model, which adfxlms cannot use.
  EXPECT_NE(load_error(cfg, two).find("filter.algorithm = adfxlms needs the coupled plant's model"), std::string::npos)
      << load_error(cfg, two);
  // No model yet (anc identify): the algorithm is kept for anc live.
  EXPECT_EQ(cli::load_live_config(cfg).run.engine.algorithm, Algorithm::adfxlms);
  // The coupled model inline; the plant (secondary_matrix, [room]) is the room's.
  const std::string inline_model =
      write_file("coupled_inline.toml", base + "[paths]\nsecondary_model_matrix = [[1.0], [0.1], [0.2], [1.0]]\n");
  EXPECT_EQ(cli::load_live_config(inline_model).run.engine.secondary_model_matrix.size(), 4u);
  const std::string plant =
      write_file("coupled_plant.toml", base + "[paths]\nsecondary_matrix = [[1.0], [0.1], [0.2], [1.0]]\n");
  EXPECT_NE(load_error(plant).find("paths.secondary_matrix is the coupled plant"), std::string::npos)
      << load_error(plant);
  const std::string room = write_file("coupled_room.toml", base + "[room]\nsize = [4.0, 3.0, 2.5]\n");
  EXPECT_NE(load_error(room).find("[room] is not used live"), std::string::npos) << load_error(room);
  for (const std::string& f : {cfg, four, two, inline_model, plant, room}) std::remove(f.c_str());
}

}  // namespace
}  // namespace anc
