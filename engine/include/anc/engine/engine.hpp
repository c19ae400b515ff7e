// SPDX-License-Identifier: Apache-2.0
// The network engine: N nodes of two-rate (Fx)DMLMS, processed block by block.
//
// Modes (§3, §4 of the spec):
//   estimation   DMLMS: inputs x_k, d_k; e_k = d_k − y_k.
//   anc_offline  FxDMLMS with a simulated plant: inputs x_k and the primary
//                noise d_k; e_k = d_k − (s_k ∗ y_k); the regressors are
//                filtered by the model ŝ_k (= s_k unless given).
//   anc_live     FxDMLMS with measured error: inputs x_k and e_k (from the
//                error microphones); outputs y_k to the loudspeakers.
//
// Real-time contract: the constructor allocates everything and validates the
// configuration (throwing std::invalid_argument naming the config key);
// process() is noexcept, allocates nothing, takes no lock and makes no system
// call (unless EngineConfig::measure_time asks for the monotonic clock, which
// is a vDSO read). Control arrives over a lock-free SPSC queue drained at the
// start of each block; telemetry leaves over another. A watchdog resets any
// node whose output or weights go non-finite or explode; no NaN/Inf ever
// reaches an output.
//
// The interface does not expose the state layout, so the per-node state can be
// rearranged (e.g. structure of arrays across nodes) without changing callers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "anc/dsp/realtime.hpp"
#include "anc/engine/network.hpp"
#include "anc/platform/spsc_queue.hpp"

namespace anc {

enum class Mode { estimation, anc_offline, anc_live };
enum class Update { every_sample, slow_rate };
enum class Strategy { diffusion, centralized };
/// The controller of a coupled plant (SPEC §12, filter.algorithm):
///   fxdmlms       node k adapts on e_k with its own-path regressors and
///                 combines its neighbours' weights (§3, §4; the default);
///   adfxlms       augmented diffusion FxLMS: node k adapts a copy of every
///                 neighbour's controller on e_k through the cross path
///                 ŝ_kl, node l combines the copies of itself;
///   multichannel  the fusion-centre multichannel FxLMS,
///                 w_k ← w_k + (μ/N) Σ_l e_l x'_lk over every mic l;
///   none          own-path FxLMS per node, no exchange.
enum class Algorithm : std::uint8_t { fxdmlms, adfxlms, multichannel, none };

/// A link the single-process engine drops at a combine step (tests only,
/// SPEC §13: the oracle of a networked run that lost a neighbour): from the
/// combine step `step` on (0 = the first combine of the run), node `node`
/// no longer uses neighbour `neighbour`'s estimate; its weight c_lk moves to
/// c_kk. Directed: the neighbour still uses the node's estimate.
struct DroppedLink {
  std::uint32_t node = 0;
  std::uint32_t neighbour = 0;
  std::uint64_t step = 0;
};

/// Online secondary-path modelling (docs/online-modelling.md): node k adds
/// zero-mean white auxiliary noise g_k to its loudspeaker signal and adapts
/// its model ŝ_k on ê_k = e_k + ŝ_kᵀ g_k (Eriksson & Allie 1989); akhtar
/// adds the variable model step of Akhtar, Abe & Kawamata (2006) and
/// adapts the controller on ê_k instead of e_k.
enum class OnlineMethod : std::uint8_t { none, eriksson, akhtar };

struct OnlineModelConfig {
  OnlineMethod method = OnlineMethod::none;
  /// L, the model length; 0 = the initial model's length + 8.
  std::size_t taps = 0;
  /// The auxiliary noise's RMS; with schedule = residual, its largest value.
  double noise_rms = 0.01;
  /// residual: the noise's RMS follows the residual the noise is not part
  /// of, rms = clip(10^(ratio/20)·sqrt(P_ê)/‖ŝ‖, noise_rms_min, noise_rms),
  /// so that the noise heard at the mic is `noise_ratio_db` below it.
  enum class Schedule : std::uint8_t { fixed, residual };
  Schedule schedule = Schedule::fixed;
  double noise_rms_min = 0.0;
  double noise_ratio_db = -6.0;
  double mu = 0.005;       // μ_s (eriksson)
  bool normalized = true;  // NLMS: μ_s / (ε + ‖g_k‖²), ε = filter.epsilon
  double mu_min = 0.001;   // akhtar: μ_s = r μ_min + (1 − r) μ_max, r = clip(P_ê/P_e, 0, 1)
  double mu_max = 0.01;
  double smoothing = 0.999;  // λ of the smoothed powers P ← λP + (1 − λ)v²
  std::uint64_t seed = 1;    // g_k from Rng(seed, k)
  /// How the filtered histories x', u' follow a changing ŝ: recompute
  /// every entry from the raw histories with the current ŝ at every sample,
  /// or keep each entry as it was filtered when it entered (transient).
  enum class Refilter : std::uint8_t { recompute, transient };
  Refilter refilter = Refilter::recompute;
  bool enabled() const noexcept { return method != OnlineMethod::none; }
};

/// A change of the simulated plant (anc_offline): from fast sample `at` on,
/// e_k = d_k − s_new,k ∗ (loudspeaker signal). Rows as `secondary`.
struct PlantChange {
  std::uint64_t at = UINT64_MAX;  // UINT64_MAX = never
  std::vector<std::vector<double>> secondary;
  bool enabled() const noexcept { return !secondary.empty(); }
};

struct EngineConfig {
  Mode mode = Mode::anc_offline;
  std::size_t nodes = 1;

  // [filter]
  std::size_t fast_taps = 16;  // M1 >= 1
  std::size_t slow_taps = 8;   // M2 >= 0 (0 = single-rate)
  double mu_fast = 0.005;      // μ1 >= 0
  double mu_slow = 0.005;      // μ2 >= 0
  bool normalized = false;     // NLMS on ‖x‖² + ‖u‖²
  double epsilon = 1e-6;       // NLMS regularisation
  double leakage = 0.0;        // γ >= 0
  Update update = Update::every_sample;
  std::size_t combine_every = 1;  // combine every K-th adaptation

  // [rates]
  std::size_t decimation = 2;            // Δ >= 1
  std::size_t phase = 0;                 // δ < Δ
  std::vector<double> decimator_coeffs;  // explicit taps; empty = default design
  std::size_t decimator_taps = 0;        // default design length; 0 = 16Δ + 1

  // [network]
  Strategy strategy = Strategy::diffusion;
  CombinationMatrix combination;  // nodes == 0: identity (non-cooperative)
  /// network.drop_link (tests only): runs on the reference path.
  std::vector<DroppedLink> drop_links;

  // [paths]: one row per node, or a single row shared by all nodes.
  std::vector<std::vector<double>> secondary;        // s_k, the simulated plant (anc_offline)
  std::vector<std::vector<double>> secondary_model;  // ŝ_k; empty = secondary

  /// The coupled plant (SPEC §12): every loudspeaker k reaches every error
  /// microphone l through s_lk. N² rows in row-major order l, k (row l·N + k
  /// is s_lk); given instead of `secondary`. With a coupled plant the
  /// reference is shared: BlockIo::x has one channel, x(n), wired to every
  /// node; d and e keep one channel per node.
  std::vector<std::vector<double>> secondary_matrix;        // the plant (anc_offline)
  std::vector<std::vector<double>> secondary_model_matrix;  // ŝ_lk; empty = secondary_matrix
  Algorithm algorithm = Algorithm::fxdmlms;
  /// [online_model]: runs on the reference path (the optimized layouts do
  /// not implement it; the engine selects the reference backend).
  OnlineModelConfig online;
  /// The simulated plant's change ([path_change]); the reference path too.
  PlantChange plant_change;
  bool coupled() const noexcept { return !secondary_matrix.empty() || !secondary_model_matrix.empty(); }

  /// Slow channel source: false = the node's own reference (default), true =
  /// a separate input channel per node (BlockIo::slow).
  bool separate_slow_input = false;

  // Watchdog: reset a node whose |y| exceeds the output limit or is
  // non-finite, or whose weight norm ‖w‖² + ‖h‖² exceeds weight_limit²
  // (checked per block). The output limit (filter.output_limit) is also a
  // clamp: every e_k and y_k sample the engine writes lies in
  // [−limit, limit] (counted in limited_samples()). Q15: in full-scale units,
  // a limit >= 1 writes the whole int16 range. The default here suits
  // simulations whose signals are not scaled to full scale; a configuration
  // file's default is 1.0 (0 dBFS, docs/configuration.md).
  double watchdog_output_limit = 1e6;
  double watchdog_weight_limit = 1e6;

  std::size_t control_capacity = 256;
  std::size_t telemetry_capacity = 0;  // 0 = no telemetry
  bool measure_time = false;           // block compute time in telemetry

  // Q15 kernel (EngineQ15): weight headroom p, weights span [−2^p, 2^p)
  // (arm_lms_q15's postShift), 0 <= p <= 7. 2 (also filter.post_shift's
  // default): room for controllers that must amplify, weights up to ±4
  // (docs/q15.md#weight-headroom-post_shift).
  int q15_post_shift = 2;
  // Implementation (internal; the paths give the same outputs within rounding,
  // see docs/performance.md).
  /// true: the scalar reference path (one node after the other), kept as the
  /// tested reference; false: the structure-of-arrays path (vector lanes run nodes).
  bool reference = false;
  /// Instruction set of the optimized paths, a cap on the Highway target the
  /// dispatcher picks from those the CPU has: best and avx512 the best one,
  /// avx2 none better than AVX2 (x86), generic the 128-bit baseline (SSE4 or
  /// below on x86, NEON on Arm).
  enum class Simd : std::uint8_t { best, generic, avx2, avx512 };
  Simd simd = Simd::best;
  /// Structure-of-arrays path only. false: dot products with partial sums and
  /// FMAs (fast; equal to the reference path within rounding, see test_soa);
  /// true: every sum in the reference path's order without FMA contraction, so
  /// bit-identical to it on the portable build (slower).
  bool bit_exact = false;
  /// Layout of the optimized path. node_lanes: structure of arrays, the
  /// vector lanes run nodes (soa-*); tap_lanes: node-major, the lanes run
  /// taps, sparse combine (taps-*; diffusion only, no bit-exact variant);
  /// automatic: tap_lanes from a filter length (M1 + M2) that depends on the
  /// node count and the vector width the CPU runs (an internal, measured
  /// policy: docs/performance.md), where it supports the configuration, else
  /// node_lanes.
  enum class Layout : std::uint8_t { automatic, node_lanes, tap_lanes };
  Layout layout = Layout::automatic;
};

/// The vector width in bytes (64, 32, or 0 for the generic kernels) that the
/// optimized path runs for `simd` on this CPU.
std::size_t simd_vector_bytes(EngineConfig::Simd simd) noexcept;
/// "fxdmlms", "adfxlms", "multichannel" or "none" (filter.algorithm); throws
/// std::invalid_argument for anything else.
Algorithm parse_algorithm(const std::string& name);
const char* to_string(Algorithm a) noexcept;
/// "auto", "lanes" or "taps" (filter.layout, anc bench --layout); throws
/// std::invalid_argument for anything else.
EngineConfig::Layout parse_layout(const std::string& name);

/// Planar channel view: channel k starts at data + k·stride.
template <class T>
struct PlanarView {
  T* data = nullptr;
  std::size_t stride = 0;
  T* channel(std::size_t k) const noexcept { return data + k * stride; }
  explicit operator bool() const noexcept { return data != nullptr; }
};

template <class T>
struct BlockIo {
  std::size_t frames = 0;
  PlanarView<const T> x;     // references x_k (coupled plant: the one shared x)
  PlanarView<const T> d;     // primary noise / desired d_k, or the measured e_k (anc_live)
  PlanarView<const T> slow;  // slow-channel sources (separate_slow_input; absent = x)
  PlanarView<T> e;           // residual e_k (optional)
  PlanarView<T> y;           // controller output y_k (optional)
};

struct ControlMessage {
  enum class Kind : std::uint8_t { set_mu_fast, set_mu_slow, freeze, resume, reset, bypass_on, bypass_off };
  Kind kind = Kind::freeze;
  std::int32_t node = -1;  // reset: one node, or -1 for all
  double value = 0.0;      // set_mu_*: the new step size
};

struct TelemetryRecord {
  enum class Kind : std::uint8_t { node_block, divergence };
  Kind kind = Kind::node_block;
  std::uint32_t node = 0;
  std::uint64_t block = 0;
  float error_power = 0.f;        // mean e² over the block
  float disturbance_power = 0.f;  // mean d² over the block (anc_live: mean e², no d)
  float weight_norm = 0.f;        // sqrt(‖w‖² + ‖h‖²) at block end
  float compute_us = 0.f;         // block compute time (measure_time)
  std::uint32_t resets = 0;       // watchdog resets of this node so far
};

template <class T>
class Engine {
 public:
  explicit Engine(const EngineConfig& config);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Processes io.frames fast samples for every node.
  ANC_REALTIME void process(const BlockIo<T>& io) noexcept;

  /// Clears every node's weights and histories (and the simulated plant).
  void reset() noexcept;

  /// Frames from now to the end of the next combine step, that frame
  /// included: a block of this many frames ends right after a combine
  /// (SIZE_MAX while adaptation is frozen or bypassed). Between blocks.
  std::size_t frames_to_combine() const noexcept;
  /// Replaces node k's weights w_k, h_k (between blocks; the networked
  /// node's combine, node.hpp). false when the backend cannot (the
  /// optimized paths): only the reference path supports it.
  ANC_REALTIME bool load_weights(std::size_t k, std::span<const T> w, std::span<const T> h) noexcept;

  platform::SpscQueue<ControlMessage>& control() noexcept;
  platform::SpscQueue<TelemetryRecord>& telemetry() noexcept;

  // Inspection (not thread-safe against process()). The weight spans are
  // valid until the next process() or reset().
  const EngineConfig& config() const noexcept;
  std::span<const T> fast_weights(std::size_t k) const noexcept;  // w_k
  std::span<const T> slow_weights(std::size_t k) const noexcept;  // h_k
  std::span<const T> decimator_taps() const noexcept;
  double decimator_group_delay() const noexcept;
  std::uint32_t watchdog_resets(std::size_t k) const noexcept;
  /// ŝ_k as the engine uses it now (L taps; online modelling adapts it).
  std::span<const T> secondary_model(std::size_t k) const noexcept;
  /// The RMS of node k's auxiliary noise at the last sample (0 without
  /// online modelling).
  double auxiliary_rms(std::size_t k) const noexcept;
  /// Samples of node k's e and y clamped to ±watchdog_output_limit so far.
  std::uint64_t limited_samples(std::size_t k) const noexcept;
  std::uint64_t samples_processed() const noexcept;
  /// "reference", or "soa-" (EngineConfig::Layout::node_lanes; "-exact"
  /// appended when EngineConfig::bit_exact) or "taps-"
  /// (EngineConfig::Layout::tap_lanes) and the Highway target the dispatcher
  /// picked: "avx512" (Highway's AVX3), "avx2", "sse4", "neon", "sve",
  /// "sve2", "sve_256", "sve2_128", "emu128", "scalar"; e.g. "soa-avx512",
  /// "soa-neon-exact", "taps-avx2".
  const char* kernel_name() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

extern template class Engine<float>;
extern template class Engine<double>;

/// L of online modelling: online.taps, or the initial model's length + 8.
std::size_t online_model_taps(const EngineConfig& config);

/// The decimator taps an EngineConfig selects (explicit, or the default design).
std::vector<double> decimator_taps_for(const EngineConfig& config);

}  // namespace anc
