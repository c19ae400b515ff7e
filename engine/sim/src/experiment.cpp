#include "anc/sim/experiment.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "anc/dsp/kernels.hpp"
#include "anc/dsp/two_rate_regressor.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/dsp/random.hpp"
#include "anc/sim/wiener.hpp"

namespace anc::experiment {
namespace {

// Stream tags of the scenario draws (trials use streams 0, 1, 2, …).
constexpr std::uint64_t kE1ScenarioStream = 0x6531736365ull;  // "e1sce"
constexpr std::uint64_t kE3FloorStream = 0x6533666c72ull;     // "e3flr"

std::size_t resolve_threads(std::size_t threads, std::size_t trials) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return std::max<std::size_t>(1, std::min(threads, trials));
}

/// Runs `engine` over a whole record held in planar buffers of stride `frames`.
template <class T>
void run_record(Engine<T>& engine, const T* x, const T* d, T* e, T* y, std::size_t frames) {
  BlockIo<T> io;
  io.frames = frames;
  io.x = {x, frames};
  io.d = {d, frames};
  if (e) io.e = {e, frames};
  if (y) io.y = {y, frames};
  engine.process(io);
}

}  // namespace

std::vector<double> mean_over_trials(std::size_t trials, std::size_t threads, std::size_t size,
                                     const std::function<void(std::uint64_t, std::span<double>)>& trial_fn,
                                     const Progress& progress) {
  if (trials == 0) throw std::invalid_argument("experiment: --trials must be >= 1");
  const std::size_t workers = resolve_threads(threads, trials);
  std::vector<double> sum(size, 0.0);
  // Finished trials wait in `pending` until every earlier trial is summed.
  std::map<std::uint64_t, std::vector<double>> pending;
  std::uint64_t next_to_sum = 0;
  std::size_t done = 0;
  std::mutex mutex;
  std::atomic<std::uint64_t> next_trial{0};
  std::exception_ptr failure;
  std::atomic<bool> failed{false};

  auto worker = [&] {
    for (;;) {
      const std::uint64_t t = next_trial.fetch_add(1);
      if (t >= trials || failed.load()) return;
      std::vector<double> out(size, 0.0);
      try {
        trial_fn(t, out);
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        failed = true;
        return;
      }
      std::lock_guard lock(mutex);
      pending.emplace(t, std::move(out));
      for (auto it = pending.find(next_to_sum); it != pending.end(); it = pending.find(next_to_sum)) {
        for (std::size_t i = 0; i < size; ++i) sum[i] += it->second[i];
        pending.erase(it);
        ++next_to_sum;
      }
      ++done;
      if (progress) progress(done, trials);
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t i = 1; i < workers; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
  const double inv = 1.0 / static_cast<double>(trials);
  for (double& v : sum) v *= inv;
  return sum;
}

double steady_state(std::span<const double> curve, double fraction) {
  if (curve.empty()) return 0.0;
  const auto tail = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(curve.size()))), 1, curve.size());
  double acc = 0.0;
  for (std::size_t i = curve.size() - tail; i < curve.size(); ++i) acc += curve[i];
  return acc / static_cast<double>(tail);
}

const std::vector<double>& Curves::at(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return values[i];
  throw std::invalid_argument("experiment: no curve named '" + name + "'");
}

const char* to_string(Kernel k) {
  switch (k) {
    case Kernel::f64: return "f64";
    case Kernel::f32: return "f32";
    case Kernel::q15: return "q15";
  }
  return "?";
}

bool kernel_available(Kernel) { return true; }

// ---------------------------------------------------------------- E1 ------

E1Scenario make_e1_scenario(const E1Options& o) {
  if (o.nodes < 1 || o.fast_taps < 1 || o.decimation < 1 || o.phase >= o.decimation || o.iterations < 1)
    throw std::invalid_argument("e1: invalid sizes (nodes, taps, decimation, phase, iterations)");
  E1Scenario sc;
  sc.options = o;
  sc.graph = make_geometric(o.nodes, o.radius, o.seed);
  Rng rng(o.seed, kE1ScenarioStream);
  sc.variance.resize(o.nodes);
  sc.snr_db.resize(o.nodes);
  for (double& v : sc.variance) v = rng.uniform(o.var_lo, o.var_hi);
  for (double& v : sc.snr_db) v = rng.uniform(o.snr_lo_db, o.snr_hi_db);
  std::vector<double> theta(o.fast_taps + o.slow_taps);
  double norm2 = 0.0;
  for (double& v : theta) {
    v = rng.gaussian();
    norm2 += v * v;
  }
  for (double& v : theta) v /= std::sqrt(norm2);
  sc.w_opt.assign(theta.begin(), theta.begin() + static_cast<std::ptrdiff_t>(o.fast_taps));
  sc.h_opt.assign(theta.begin() + static_cast<std::ptrdiff_t>(o.fast_taps), theta.end());

  EngineConfig& c = sc.config;
  c.mode = Mode::estimation;
  c.nodes = o.nodes;
  c.fast_taps = o.fast_taps;
  c.slow_taps = o.slow_taps;
  c.decimation = o.decimation;
  c.phase = o.phase;
  c.mu_fast = o.mu_fast;
  c.mu_slow = o.mu_slow;
  c.combination = combination_matrix(sc.graph, Combination::metropolis);

  // z(n) = Σ_j w_j x(n−j) + Σ_i h_i Σ_l b_l x(n − p − Δi − l), p = n − (Δm(n) + δ):
  // the output's impulse response on the white input, for each phase p.
  const std::vector<double> b = decimator_taps_for(c);
  double gain = 0.0;
  for (std::size_t p = 0; p < o.decimation; ++p) {
    std::vector<double> imp(std::max(o.fast_taps, p + o.decimation * o.slow_taps + b.size()), 0.0);
    for (std::size_t j = 0; j < o.fast_taps; ++j) imp[j] += sc.w_opt[j];
    for (std::size_t i = 0; i < o.slow_taps; ++i)
      for (std::size_t l = 0; l < b.size(); ++l) imp[p + o.decimation * i + l] += sc.h_opt[i] * b[l];
    for (double v : imp) gain += v * v;
  }
  sc.output_gain = gain / static_cast<double>(o.decimation);
  sc.noise_variance.resize(o.nodes);
  for (std::size_t k = 0; k < o.nodes; ++k)
    sc.noise_variance[k] = sc.variance[k] * sc.output_gain / std::pow(10.0, sc.snr_db[k] / 10.0);
  return sc;
}

std::vector<Variant> e1_learning_variants(const E1Scenario& sc) {
  std::vector<Variant> v;
  v.push_back({"dmlms", "DMLMS (diffusion, Metropolis)", sc.config, Kernel::f64});
  Variant cen{"centralized", "Centralized multi-rate LMS", sc.config, Kernel::f64};
  cen.config.strategy = Strategy::centralized;
  v.push_back(cen);
  Variant non{"noncooperative", "Non-cooperative multi-rate LMS", sc.config, Kernel::f64};
  non.config.combination = combination_matrix(sc.graph, Combination::none);
  v.push_back(non);
  Variant single{"single_rate_dlms", "Single-rate DLMS (M2 = 0)", sc.config, Kernel::f64};
  single.config.slow_taps = 0;
  v.push_back(single);
  Variant slow{"dmlms_slow_rate", "DMLMS, update = slow_rate", sc.config, Kernel::f64};
  slow.config.update = Update::slow_rate;
  v.push_back(slow);
  return v;
}

namespace {

/// One E1 trial's signals: x_k, the noiseless output z_k and d_k = z_k + v_k.
struct E1Signals {
  std::size_t frames = 0;
  std::vector<double> x, z, d;
};

E1Signals make_e1_signals(const E1Scenario& sc, std::uint64_t trial) {
  const E1Options& o = sc.options;
  const std::size_t n = o.nodes, frames = o.iterations;
  E1Signals s;
  s.frames = frames;
  s.x.resize(n * frames);
  s.z.resize(n * frames);
  s.d.resize(n * frames);
  Rng rng(o.seed, trial);
  for (std::size_t k = 0; k < n; ++k) {
    const double sd = std::sqrt(sc.variance[k]);
    for (std::size_t t = 0; t < frames; ++t) s.x[k * frames + t] = sd * rng.gaussian();
  }
  const std::vector<double> b = decimator_taps_for(sc.config);
  const dsp::TwoRateShape shape{o.fast_taps, o.slow_taps, o.decimation, o.phase, b.size(), 0};
  std::vector<double> storage(dsp::TwoRateRegressor<double>::storage_size(shape));
  for (std::size_t k = 0; k < n; ++k) {
    dsp::TwoRateRegressor<double> reg(shape, b, {}, storage);
    const double sv = std::sqrt(sc.noise_variance[k]);
    for (std::size_t t = 0; t < frames; ++t) {
      const double xv = s.x[k * frames + t];
      reg.step(xv, xv);
      const double z = dsp::dot(sc.w_opt.data(), reg.fast(), o.fast_taps) +
                       dsp::dot(sc.h_opt.data(), reg.slow(), o.slow_taps);
      s.z[k * frames + t] = z;
      s.d[k * frames + t] = z + sv * rng.gaussian();
    }
  }
  return s;
}

/// Squared distance of node k's weights to [w°; h°] (missing taps count as zero).
double node_msd(const E1Scenario& sc, std::span<const double> w, std::span<const double> h) {
  double acc = 0.0;
  for (std::size_t j = 0; j < sc.w_opt.size(); ++j) {
    const double diff = sc.w_opt[j] - (j < w.size() ? w[j] : 0.0);
    acc += diff * diff;
  }
  for (std::size_t i = 0; i < sc.h_opt.size(); ++i) {
    const double diff = sc.h_opt[i] - (i < h.size() ? h[i] : 0.0);
    acc += diff * diff;
  }
  return acc;
}

void check_e1_variant(const E1Scenario& sc, const Variant& v) {
  if (v.config.mode != Mode::estimation || v.config.nodes != sc.options.nodes ||
      v.config.decimation != sc.options.decimation || v.config.phase != sc.options.phase)
    throw std::invalid_argument("e1: variant '" + v.name + "' does not match the scenario");
  if (v.kernel != Kernel::f64) throw std::invalid_argument("e1: variant '" + v.name + "' must use the f64 kernel");
}

}  // namespace

E1Result run_e1(const E1Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run) {
  for (const auto& v : variants) check_e1_variant(sc, v);
  const std::size_t n = sc.options.nodes, frames = sc.options.iterations, nv = variants.size();
  const double inv_n = 1.0 / static_cast<double>(n);
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const E1Signals s = make_e1_signals(sc, t);
    std::vector<double> y(n);
    for (std::size_t v = 0; v < nv; ++v) {
      Engine<double> engine(variants[v].config);
      double* emse = out.data() + (2 * v) * frames;
      double* msd = out.data() + (2 * v + 1) * frames;
      // One frame per block: the weights after each update give the MSD curve.
      for (std::size_t i = 0; i < frames; ++i) {
        BlockIo<double> io;
        io.frames = 1;
        io.x = {s.x.data() + i, frames};
        io.d = {s.d.data() + i, frames};
        io.y = {y.data(), 1};
        engine.process(io);
        double ze = 0.0, md = 0.0;
        for (std::size_t k = 0; k < n; ++k) {
          const double err = s.z[k * frames + i] - y[k];
          ze += err * err;
          md += node_msd(sc, engine.fast_weights(k), engine.slow_weights(k));
        }
        emse[i] = ze * inv_n;
        msd[i] = md * inv_n;
      }
    }
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, 2 * nv * frames, trial, run.progress);
  E1Result r;
  for (std::size_t v = 0; v < nv; ++v) {
    const auto* base = mean.data();
    r.emse.names.push_back(variants[v].name);
    r.emse.values.emplace_back(base + (2 * v) * frames, base + (2 * v + 1) * frames);
    r.msd.names.push_back(variants[v].name);
    r.msd.values.emplace_back(base + (2 * v + 1) * frames, base + (2 * v + 2) * frames);
  }
  return r;
}

StepsizeGrid run_e1_stepsize(const E1Scenario& sc, const std::vector<double>& mu, const RunOptions& run,
                             double tail_fraction) {
  if (mu.empty()) throw std::invalid_argument("e1-stepsize: empty step-size grid");
  const std::size_t n = sc.options.nodes, frames = sc.options.iterations, g = mu.size();
  const auto tail = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(tail_fraction * static_cast<double>(frames))), 1, frames);
  // Per trial and cell: the tail-mean EMSE, then the watchdog reset count.
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const E1Signals s = make_e1_signals(sc, t);
    std::vector<double> y(n * frames);
    for (std::size_t i1 = 0; i1 < g; ++i1) {
      for (std::size_t i2 = 0; i2 < g; ++i2) {
        EngineConfig c = sc.config;
        c.mu_fast = mu[i1];
        c.mu_slow = mu[i2];
        Engine<double> engine(c);
        run_record(engine, s.x.data(), s.d.data(), static_cast<double*>(nullptr), y.data(), frames);
        double acc = 0.0, all = 0.0;
        for (std::size_t k = 0; k < n; ++k)
          for (std::size_t i = 0; i < frames; ++i) {
            const double err = s.z[k * frames + i] - y[k * frames + i];
            all += err * err;
            if (i >= frames - tail) acc += err * err;
          }
        std::uint32_t resets = 0;
        for (std::size_t k = 0; k < n; ++k) resets += engine.watchdog_resets(k);
        out[i1 * g + i2] = acc / static_cast<double>(n * tail);
        out[g * g + i1 * g + i2] = static_cast<double>(resets);
        out[2 * g * g + i1 * g + i2] = all / static_cast<double>(n * frames);
      }
    }
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, 3 * g * g, trial, run.progress);
  StepsizeGrid r;
  r.mu = mu;
  r.tail_fraction = tail_fraction;
  r.emse.assign(mean.begin(), mean.begin() + static_cast<std::ptrdiff_t>(g * g));
  r.emse_all.assign(mean.begin() + static_cast<std::ptrdiff_t>(2 * g * g), mean.end());
  r.resets.resize(g * g);
  for (std::size_t i = 0; i < g * g; ++i)
    r.resets[i] = static_cast<std::uint32_t>(std::lround(mean[g * g + i] * static_cast<double>(run.trials)));
  const auto best = static_cast<std::size_t>(std::min_element(r.emse.begin(), r.emse.end()) - r.emse.begin());
  r.best_fast = best / g;
  r.best_slow = best % g;
  const auto best_all =
      static_cast<std::size_t>(std::min_element(r.emse_all.begin(), r.emse_all.end()) - r.emse_all.begin());
  r.best_fast_all = best_all / g;
  r.best_slow_all = best_all % g;
  return r;
}

// ---------------------------------------------------------------- E3 ------

double E3Scenario::mean_floor() const {
  double a = 0.0;
  for (double v : floor_power) a += v;
  return a / static_cast<double>(floor_power.size());
}
double E3Scenario::mean_floor_single() const {
  double a = 0.0;
  for (double v : floor_power_single) a += v;
  return a / static_cast<double>(floor_power_single.size());
}
double E3Scenario::mean_d_power() const {
  double a = 0.0;
  for (double v : d_power) a += v;
  return a / static_cast<double>(d_power.size());
}

std::vector<std::complex<double>> fir_zeros(std::span<const double> taps) {
  std::size_t len = taps.size();
  while (len > 0 && taps[len - 1] == 0.0) --len;  // trailing zeros are poles at 0 of z^{-j}, not zeros
  std::size_t first = 0;
  while (first < len && taps[first] == 0.0) ++first;  // leading zeros are pure delays
  if (len - first < 2) return {};
  const auto deg = static_cast<Eigen::Index>(len - first - 1);
  // Monic polynomial z^deg + a_1 z^{deg−1} + … + a_deg, a_i = b_{first+i} / b_first.
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(deg, deg);
  for (Eigen::Index i = 0; i < deg; ++i) companion(0, i) = -taps[first + 1 + static_cast<std::size_t>(i)] / taps[first];
  for (Eigen::Index i = 1; i < deg; ++i) companion(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, false);
  std::vector<std::complex<double>> z(solver.eigenvalues().data(), solver.eigenvalues().data() + deg);
  std::sort(z.begin(), z.end(), [](auto a, auto b) {
    if (std::abs(a) != std::abs(b)) return std::abs(a) > std::abs(b);
    if (a.real() != b.real()) return a.real() < b.real();
    return a.imag() < b.imag();
  });
  return z;
}

E3Scenario make_e3_scenario(const E3Options& o) {
  if (o.iterations < 1) throw std::invalid_argument("e3: iterations must be >= 1");
  E3Scenario sc;
  sc.options = o;
  sc.anc = make_anc_scenario(o.scenario);
  const std::size_t n = sc.anc.config.nodes;
  EngineConfig single = sc.anc.config;
  single.slow_taps = 0;
  // The floor record: independent of every trial (its own stream), long
  // enough that the estimated R, p are close to their expectations.
  AncScenario floor_sc = sc.anc;
  const AncSignals rec = make_anc_signals(floor_sc, o.floor_record, o.scenario.seed, kE3FloorStream);
  const std::size_t skip = 256;
  for (std::size_t k = 0; k < n; ++k) {
    std::span<const double> x(rec.x.data() + k * rec.frames, rec.frames);
    std::span<const double> d(rec.d.data() + k * rec.frames, rec.frames);
    const WienerResult two = anc_wiener_floor(x, d, sc.anc.secondary, sc.anc.config, skip);
    const WienerResult one = anc_wiener_floor(x, d, sc.anc.secondary, single, skip);
    sc.d_power.push_back(two.d_power);
    sc.floor_power.push_back(two.floor_power);
    sc.floor_power_single.push_back(one.floor_power);
  }
  sc.secondary_zeros = fir_zeros(sc.anc.secondary);
  sc.secondary_minimum_phase = std::all_of(sc.secondary_zeros.begin(), sc.secondary_zeros.end(),
                                           [](std::complex<double> z) { return std::abs(z) < 1.0; });
  return sc;
}

std::vector<Variant> e3_learning_variants(const E3Scenario& sc) {
  std::vector<Variant> v;
  v.push_back({"fxdmlms", "FxDMLMS (diffusion, two-rate)", sc.anc.config, Kernel::f64});
  Variant single{"fxdlms_single_rate", "FxDLMS single-rate (M2 = 0)", sc.anc.config, Kernel::f64};
  single.config.slow_taps = 0;
  v.push_back(single);
  Variant non{"fxlms_noncooperative", "Non-cooperative two-rate FxLMS", sc.anc.config, Kernel::f64};
  non.config.combination = combination_matrix(sc.anc.graph, Combination::none);
  v.push_back(non);
  return v;
}

std::vector<Variant> e3_kernel_variants(const E3Scenario& sc) {
  return {{"fxdmlms_f64", "FxDMLMS, f64 kernels", sc.anc.config, Kernel::f64},
          {"fxdmlms_f32", "FxDMLMS, f32 kernels", sc.anc.config, Kernel::f32},
          {"fxdmlms_q15", "FxDMLMS, Q15 kernels", sc.anc.config, Kernel::q15}};
}

namespace {

/// Residual power (1/N) Σ_k e_k(n)² of one run, added into `rho`.
template <class T>
void anc_residual(const EngineConfig& c, const AncSignals& s, double* rho) {
  const std::size_t n = c.nodes, frames = s.frames;
  std::vector<T> x(s.x.begin(), s.x.end()), d(s.d.begin(), s.d.end()), e(n * frames);
  Engine<T> engine(c);
  run_record(engine, x.data(), d.data(), e.data(), static_cast<T*>(nullptr), frames);
  const double inv_n = 1.0 / static_cast<double>(n);
  for (std::size_t i = 0; i < frames; ++i) {
    double acc = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto v = static_cast<double>(e[k * frames + i]);
      acc += v * v;
    }
    rho[i] = acc * inv_n;
  }
}

/// The Q15 engine on the same record. The sources' variances (0.5–1.5) exceed
/// full scale, so the signals enter at kQ15Gain (−20 dBFS) and μ is scaled by
/// 1/kQ15Gain² so that μσ² — speed and misadjustment — equals the float runs';
/// the residual is scaled back by 1/kQ15Gain² so every curve is in d's units.
constexpr double kQ15Gain = 0.1;

void anc_residual_q15(EngineConfig c, const AncSignals& s, double* rho) {
  const std::size_t n = c.nodes, frames = s.frames;
  c.mu_fast /= kQ15Gain * kQ15Gain;
  c.mu_slow /= kQ15Gain * kQ15Gain;
  std::vector<std::int16_t> x(n * frames), d(n * frames), e(n * frames);
  bool in_range = true;  // at −20 dBFS a clipped sample is an 8σ event; saturating is fine
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = dsp::to_q15(kQ15Gain * s.x[i], in_range);
    d[i] = dsp::to_q15(kQ15Gain * s.d[i], in_range);
  }
  EngineQ15 engine(c);
  BlockIoQ15 io;
  io.frames = frames;
  io.x = {x.data(), frames};
  io.d = {d.data(), frames};
  io.e = {e.data(), frames};
  engine.process(io);
  const double inv = 1.0 / (static_cast<double>(n) * kQ15Gain * kQ15Gain);
  for (std::size_t i = 0; i < frames; ++i) {
    double acc = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double v = dsp::from_q15(e[k * frames + i]);
      acc += v * v;
    }
    rho[i] = acc * inv;
  }
}

void run_anc_trial(const Variant& v, const AncSignals& s, double* rho) {
  switch (v.kernel) {
    case Kernel::f64: anc_residual<double>(v.config, s, rho); return;
    case Kernel::f32: anc_residual<float>(v.config, s, rho); return;
    case Kernel::q15: anc_residual_q15(v.config, s, rho); return;
  }
  throw std::invalid_argument("e3: kernel " + std::string(to_string(v.kernel)) + " is not available");
}

}  // namespace

E3Result run_e3(const E3Scenario& sc, const std::vector<Variant>& variants, const RunOptions& run) {
  E3Result r;
  std::vector<const Variant*> active;
  for (const auto& v : variants) {
    if (v.config.mode != Mode::anc_offline || v.config.nodes != sc.anc.config.nodes)
      throw std::invalid_argument("e3: variant '" + v.name + "' does not match the scenario");
    if (kernel_available(v.kernel)) {
      active.push_back(&v);
    } else {
      r.skipped.push_back(v.name);
    }
  }
  const std::size_t n = sc.anc.config.nodes, frames = sc.options.iterations, nv = active.size();
  const double inv_n = 1.0 / static_cast<double>(n);
  auto trial = [&](std::uint64_t t, std::span<double> out) {
    const AncSignals s = make_anc_signals(sc.anc, frames, sc.options.scenario.seed, t);
    for (std::size_t v = 0; v < nv; ++v) run_anc_trial(*active[v], s, out.data() + v * frames);
    double* prim = out.data() + nv * frames;
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = 0; i < frames; ++i) prim[i] += s.d[k * frames + i] * s.d[k * frames + i] * inv_n;
  };
  const std::vector<double> mean = mean_over_trials(run.trials, run.threads, (nv + 1) * frames, trial, run.progress);
  for (std::size_t v = 0; v < nv; ++v) {
    r.residual.names.push_back(active[v]->name);
    r.residual.values.emplace_back(mean.begin() + static_cast<std::ptrdiff_t>(v * frames),
                                   mean.begin() + static_cast<std::ptrdiff_t>((v + 1) * frames));
  }
  r.primary.assign(mean.begin() + static_cast<std::ptrdiff_t>(nv * frames), mean.end());
  return r;
}

}  // namespace anc::experiment
