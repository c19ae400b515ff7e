// SPDX-License-Identifier: Apache-2.0
#include "anc/sim/path_change.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

#include "anc/dsp/random.hpp"

namespace anc::experiment {
namespace {

/// 10 log10(Σ num / Σ den) over the windows whose end lies in (t0, t1].
double ratio_db(const std::vector<double>& time, const std::vector<double>& num, const std::vector<double>& den,
                double t0, double t1) {
  double a = 0.0, b = 0.0;
  for (std::size_t i = 0; i < time.size(); ++i)
    if (time[i] > t0 + 1e-9 && time[i] <= t1 + 1e-9) {
      a += num[i];
      b += den[i];
    }
  return 10.0 * std::log10(a / b);
}

/// Σ_k ‖s_k − ŝ_k‖² / ‖s_k‖² / N for the engine's current models.
template <class T>
double model_error(const Engine<T>& engine, const std::vector<std::vector<double>>& plant) {
  double sum = 0.0;
  const std::size_t n = engine.config().nodes;
  for (std::size_t k = 0; k < n; ++k) {
    const auto& s = plant.size() == 1 ? plant[0] : plant[k];
    const auto m = engine.secondary_model(k);
    double num = 0.0, den = 0.0;
    for (std::size_t j = 0; j < std::max(s.size(), m.size()); ++j) {
      const double sj = j < s.size() ? s[j] : 0.0;
      const double mj = j < m.size() ? static_cast<double>(m[j]) : 0.0;
      num += (sj - mj) * (sj - mj);
      den += sj * sj;
    }
    sum += num / den;
  }
  return sum / static_cast<double>(n);
}

std::vector<double> delayed(const std::vector<double>& s, std::size_t delay, double gain) {
  std::vector<double> out(delay, 0.0);
  for (double v : s) out.push_back(gain * v);
  return out;
}

// Layout of one trial's flat output: 9 curves of W windows, then 2 reset counts.
enum Curve : std::size_t {
  kPrimary,
  kFixed,
  kOnline,
  kIdealBefore,
  kIdealAfter,
  kModelError,
  kFixedModelError,
  kNoiseRms,
  kCurves
};

}  // namespace

OnlineModelConfig path_change_online_model() {
  OnlineModelConfig o;
  o.method = OnlineMethod::eriksson;
  o.schedule = OnlineModelConfig::Schedule::residual;
  o.noise_rms = 0.3;
  o.noise_rms_min = 0.0;
  o.noise_ratio_db = -3.0;
  o.mu = 0.004;
  o.mu_min = 0.002;  // akhtar
  o.mu_max = 0.02;
  o.smoothing = 0.999;
  o.refilter = OnlineModelConfig::Refilter::recompute;
  return o;
}

double PathChangeResult::attenuation_db(const std::vector<double>& run, double t0, double t1) const {
  return ratio_db(time, run, primary, t0, t1);
}

PathChangeResult run_path_change(const PathChangeOptions& o, const RunOptions& run) {
  if (!(o.change_at > 0.0 && o.change_at < o.duration))
    throw std::invalid_argument("path-change: change_at must lie inside the run");
  PathChangeResult r;
  r.options = o;
  r.trials = run.trials;
  AncScenario sc = make_anc_scenario(o.scenario);
  sc.primary.insert(sc.primary.begin(), o.primary_delay, 0.0);
  const std::size_t n = sc.config.nodes;
  const auto frames = static_cast<std::size_t>(std::llround(o.duration * o.sample_rate));
  const auto at = static_cast<std::uint64_t>(std::llround(o.change_at * o.sample_rate));
  r.window_frames = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(o.window * o.sample_rate)));
  const std::size_t windows = (frames + r.window_frames - 1) / r.window_frames;
  for (std::size_t w = 0; w < windows; ++w)
    r.time.push_back(static_cast<double>(std::min(frames, (w + 1) * r.window_frames)) / o.sample_rate);
  r.secondary_before = {sc.secondary};
  r.secondary_after = {delayed(sc.secondary, o.extra_delay, o.gain)};

  EngineConfig fixed = sc.config;
  fixed.reference = true;
  fixed.watchdog_output_limit = o.output_limit;
  fixed.plant_change.at = at;
  fixed.plant_change.secondary = r.secondary_after;
  EngineConfig online = fixed;
  online.online = o.online;
  EngineConfig ideal_before = sc.config;
  ideal_before.reference = true;
  ideal_before.watchdog_output_limit = o.output_limit;
  EngineConfig ideal_after = ideal_before;
  ideal_after.secondary = r.secondary_after;

  const std::size_t size = kCurves * windows + 2;
  const auto trial = [&](std::uint64_t t, std::span<double> out) {
    const AncSignals sig = make_anc_signals(sc, frames, o.scenario.seed, t);
    Engine<double> e_fixed(fixed), e_online(online), e_before(ideal_before), e_after(ideal_after);
    Engine<double>* engines[] = {&e_fixed, &e_online, &e_before, &e_after};
    const Curve curve_of[] = {kFixed, kOnline, kIdealBefore, kIdealAfter};
    std::vector<double> e(n * o.block), y(n * o.block);
    for (std::size_t w = 0; w < windows; ++w) {
      const std::size_t w0 = w * r.window_frames, w1 = std::min(frames, w0 + r.window_frames);
      for (std::size_t k = 0; k < n; ++k)
        for (std::size_t i = w0; i < w1; ++i)
          out[kPrimary * windows + w] += sig.d[k * frames + i] * sig.d[k * frames + i];
      for (std::size_t v = 0; v < 4; ++v) {
        for (std::size_t b0 = w0; b0 < w1; b0 += o.block) {
          BlockIo<double> io;
          io.frames = std::min(o.block, w1 - b0);
          io.x = {sig.x.data() + b0, frames};
          io.d = {sig.d.data() + b0, frames};
          io.e = {e.data(), o.block};
          io.y = {y.data(), o.block};
          engines[v]->process(io);
          for (std::size_t k = 0; k < n; ++k)
            for (std::size_t i = 0; i < io.frames; ++i)
              out[curve_of[v] * windows + w] += e[k * o.block + i] * e[k * o.block + i];
        }
      }
      const bool after = w1 > at;
      const auto& plant = after ? r.secondary_after : r.secondary_before;
      out[kModelError * windows + w] = model_error(e_online, plant);
      out[kFixedModelError * windows + w] = model_error(e_fixed, plant);
      double rms = 0.0;
      for (std::size_t k = 0; k < n; ++k) rms += e_online.auxiliary_rms(k);
      out[kNoiseRms * windows + w] = rms / static_cast<double>(n);
      const double len = static_cast<double>(n * (w1 - w0));
      for (Curve c : {kPrimary, kFixed, kOnline, kIdealBefore, kIdealAfter}) out[c * windows + w] /= len;
    }
    for (std::size_t k = 0; k < n; ++k) {
      out[kCurves * windows] += e_fixed.watchdog_resets(k);
      out[kCurves * windows + 1] += e_online.watchdog_resets(k);
    }
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, size, trial, run.progress);
  const auto curve = [&](Curve c) {
    return std::vector<double>(mean.begin() + c * windows, mean.begin() + (c + 1) * windows);
  };
  r.primary = curve(kPrimary);
  r.fixed = curve(kFixed);
  r.online = curve(kOnline);
  r.ideal_before = curve(kIdealBefore);
  r.ideal_after = curve(kIdealAfter);
  r.model_error = curve(kModelError);
  r.fixed_model_error = curve(kFixedModelError);
  r.noise_rms = curve(kNoiseRms);
  r.fixed_resets = static_cast<std::uint64_t>(std::llround(mean[kCurves * windows] * static_cast<double>(run.trials)));
  r.online_resets =
      static_cast<std::uint64_t>(std::llround(mean[kCurves * windows + 1] * static_cast<double>(run.trials)));
  return r;
}

PathChangeSummary summarize(const PathChangeResult& r) {
  const double c = r.options.change_at, end = r.options.duration;
  PathChangeSummary s;
  s.before_db = r.attenuation_db(r.online, c - 1.0, c);
  s.fixed_before_db = r.attenuation_db(r.fixed, c - 1.0, c);
  s.fixed_after_db = r.attenuation_db(r.fixed, end - 1.0, end);
  s.online_after_db = r.attenuation_db(r.online, end - 1.0, end);
  s.online_at_3s_db = r.attenuation_db(r.online, c + 2.5, c + 3.0);
  s.recovery_s = NAN;
  for (std::size_t i = 0; i < r.time.size(); ++i) {
    if (r.time[i] <= c + 1e-9) continue;
    if (10.0 * std::log10(r.online[i] / r.primary[i]) <= s.before_db + 3.0) {
      s.recovery_s = r.time[i] - c;
      break;
    }
  }
  s.model_error_end_db = 10.0 * std::log10(r.model_error.back());
  s.cost_before_db = s.before_db - r.attenuation_db(r.ideal_before, c - 1.0, c);
  s.cost_after_db = s.online_after_db - r.attenuation_db(r.ideal_after, end - 1.0, end);
  s.fixed_resets = r.fixed_resets;
  s.online_resets = r.online_resets;
  return s;
}

// ------------------------------------------------------------ tonal ------

TonalFromZeroOptions default_tonal_from_zero() {
  TonalFromZeroOptions o;
  RoomConfig& room = o.room;  // tools/live/plant_tonal.toml, anc plant's default paths
  room.nodes = 4;
  room.sample_rate = 16000.0;
  room.source = RoomSource::tonal;
  room.level = 0.1;
  room.frequency = 150.0;
  room.harmonics = 4;
  room.primary_delay = 96;
  room.secondary_delay = 4;
  room.seed = 1;
  Rng p(room.seed, 1000), s(room.seed, 1001);
  room.primary = {random_path(p, 16)};
  room.secondary = {random_path(s, 8)};
  EngineConfig& c = o.controller;  // tools/live/live.toml
  c.mode = Mode::anc_live;
  c.nodes = 4;
  c.combination = combination_matrix(make_ring(4), Combination::metropolis);
  c.fast_taps = 64;
  c.slow_taps = 16;
  c.mu_fast = c.mu_slow = 0.02;
  c.normalized = true;
  c.decimation = 2;
  c.reference = true;
  c.secondary_model = {{0.0}};    // no identification at all
  c.watchdog_output_limit = 1.0;  // full scale, a configuration file's default
  c.online.method = OnlineMethod::eriksson;
  c.online.schedule = OnlineModelConfig::Schedule::residual;
  c.online.noise_rms = 0.03;
  c.online.noise_ratio_db = -6.0;
  c.online.mu = 0.005;
  c.online.refilter = OnlineModelConfig::Refilter::transient;
  return o;
}

double TonalFromZeroResult::attenuation_db(double t0, double t1) const {
  return ratio_db(time, residual, primary, t0, t1);
}

TonalFromZeroResult run_tonal_from_zero(const TonalFromZeroOptions& o) {
  Room room(o.room);
  EngineConfig c = o.controller;
  c.online.taps = o.model_taps;
  Engine<float> engine(c);
  const std::size_t n = c.nodes, b = o.block;
  TonalFromZeroResult r;
  for (std::size_t k = 0; k < n; ++k) r.loop_path.push_back(delayed(room.secondary_response(k), b, 1.0));
  const auto frames = static_cast<std::size_t>(std::llround(o.duration * o.room.sample_rate));
  const auto per_window = static_cast<std::size_t>(std::llround(o.window * o.room.sample_rate));
  std::vector<float> x(n * b), e(n * b), y(n * b, 0.f), yo(n * b);
  std::vector<const float*> yp(n);
  std::vector<float*> xp(n), ep(n);
  for (std::size_t k = 0; k < n; ++k) {
    yp[k] = y.data() + k * b;
    xp[k] = x.data() + k * b;
    ep[k] = e.data() + k * b;
  }
  double d2 = 0.0, e2 = 0.0;
  std::size_t in_window = 0;
  for (std::size_t t = 0; t + b <= frames; t += b) {
    RoomBlock stats;
    room.process(yp, xp, ep, b, stats);  // y of the previous block: one period of loop delay
    BlockIo<float> io;
    io.frames = b;
    io.x = {x.data(), b};
    io.d = {e.data(), b};
    io.y = {yo.data(), b};
    engine.process(io);
    std::copy(yo.begin(), yo.end(), y.begin());
    for (std::size_t k = 0; k < n; ++k) {
      d2 += stats.d2[k];
      e2 += stats.e2[k];
    }
    in_window += b;
    if (in_window >= per_window) {
      r.time.push_back(static_cast<double>(t + b) / o.room.sample_rate);
      r.primary.push_back(d2 / static_cast<double>(n * in_window));
      r.residual.push_back(e2 / static_cast<double>(n * in_window));
      r.model_error.push_back(model_error(engine, r.loop_path));
      d2 = e2 = 0.0;
      in_window = 0;
    }
  }
  for (std::size_t k = 0; k < n; ++k) r.resets += engine.watchdog_resets(k);
  return r;
}

}  // namespace anc::experiment
