// SPDX-License-Identifier: Apache-2.0
// Internal: the interface between Engine<T> (the shell) and the code that
// processes blocks (the backends).
//
// The shell owns everything that is the same whatever the layout: the
// validated configuration, the control queue and its state (step sizes,
// freeze, bypass), the slow-rate and combine schedules, the watchdog counts,
// the per-block e² and d² sums and the telemetry. A backend owns the filter
// state in its own layout and processes blocks:
//   reference_backend.cpp   the scalar reference path, one node after the other
//   coupled_backend.cpp     the coupled plant of SPEC §12 (N × N secondary
//                           paths, shared reference) and its four controllers
//   optimized_backends.cpp  StoreBackend over SoaStore: structure of arrays,
//                           vector lanes run nodes (soa-*); over TapsStore:
//                           node-major, vector lanes run taps (taps-*)
//
// Real-time: process(), reset_node() and reset_all() allocate nothing, take
// no lock and make no system call; everything is allocated when the backend
// is built.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "anc/dsp/realtime.hpp"
#include "anc/engine/engine.hpp"
#include "block_sched.hpp"

namespace anc::detail {

template <class T>
class Backend {
 public:
  virtual ~Backend() = default;

  /// Advances *sched.until_slow and *sched.until_combine, reads the step
  /// sizes and the adaptation state, adds every node's e² and d² into the
  /// sums it was built with and calls sched.trip(ctx, k) for every node the
  /// watchdog must reset (which counts, reports and calls reset_node back).
  ANC_REALTIME virtual void process(const BlockIo<T>& io, BlockSched<T>& sched) noexcept = 0;
  /// Clears node k's weights and histories (a watchdog trip or a reset
  /// message); the simulated plant and the slow-rate schedule stay.
  ANC_REALTIME virtual void reset_node(std::size_t k) noexcept = 0;
  /// Clears everything, the simulated plants included.
  ANC_REALTIME virtual void reset_all() noexcept = 0;

  /// Replaces w_k and h_k (tap order, m1 and m2 values); false when the
  /// backend does not support it (only the reference does: the networked
  /// node, node.hpp, runs on it).
  ANC_REALTIME virtual bool load_weights(std::size_t, const T*, const T*) noexcept { return false; }
  /// w_k (slow = false) or h_k in tap order. Not thread-safe against process().
  virtual std::span<const T> weights(std::size_t k, bool slow) const noexcept = 0;
  /// ‖w_k‖² + ‖h_k‖² now.
  virtual T weight_energy(std::size_t k) const noexcept = 0;
  /// The same for every node into out[0..n), as the last block left them, or
  /// nullptr when the backend does not compute them during the block.
  virtual const T* block_energies() const noexcept { return nullptr; }
  /// The same for every node now (after a trip changed the weights).
  virtual void weight_energies(T* out, std::size_t nodes) const noexcept {
    for (std::size_t k = 0; k < nodes; ++k) out[k] = weight_energy(k);
  }
  /// ŝ_k as the backend uses it now (online modelling adapts it), or an
  /// empty span when the backend keeps the models as built.
  virtual std::span<const T> model(std::size_t) const noexcept { return {}; }
  /// RMS of node k's auxiliary noise at the last sample (online modelling).
  virtual double auxiliary_rms(std::size_t) const noexcept { return 0.0; }
  /// "reference", "soa-avx512", "taps-avx2", ... (Engine::kernel_name).
  virtual const char* name() const noexcept = 0;
};

/// What every backend is built from: the validated configuration, the
/// decimator taps, the per-node model and plant rows (padded to ls_model and
/// ls_plant; n² rows, l·n + k = ŝ_lk and s_lk, for a coupled plant) and the
/// shell's e² and d² sums (n each).
template <class T>
struct BackendInputs {
  const EngineConfig* cfg = nullptr;
  std::span<const T> dec_taps;
  std::span<const T> model_taps;  // n × ls_model (FxDMLMS modes)
  std::size_t ls_model = 0;
  std::span<const T> plant_taps;  // n × ls_plant (anc_offline)
  std::size_t ls_plant = 0;
  std::span<const T> plant_taps_new;  // n × ls_plant after EngineConfig::plant_change (or empty)
  double* acc_e = nullptr;
  double* acc_d = nullptr;
};

template <class T>
std::unique_ptr<Backend<T>> make_reference_backend(const BackendInputs<T>& in);
/// The coupled plant (EngineConfig::coupled()), every filter.algorithm.
template <class T>
std::unique_ptr<Backend<T>> make_coupled_backend(const BackendInputs<T>& in);
/// The optimized path: Layout::automatic picks the layout (layout_policy.hpp).
template <class T>
std::unique_ptr<Backend<T>> make_optimized_backend(const BackendInputs<T>& in);

}  // namespace anc::detail
