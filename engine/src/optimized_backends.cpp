// SPDX-License-Identifier: Apache-2.0
// The optimized backends: nodes in vector lanes (structure of arrays, soa-*)
// and node-major with taps in lanes (taps-*), each a thin owner of its
// store (soa_build.hpp, taps_build.hpp) whose kernels are chosen per CPU at
// build time. make_optimized_backend picks the layout.
#include <vector>

#include "backend.hpp"
#include "engine_common.hpp"
#include "layout_policy.hpp"
#include "soa_build.hpp"
#include "taps_build.hpp"

namespace anc::detail {
namespace {

template <class T>
SoaShape shape_of(const BackendInputs<T>& in) {
  const EngineConfig& c = *in.cfg;
  SoaShape sh;
  sh.nodes = c.nodes;
  sh.m1 = c.fast_taps;
  sh.m2 = c.slow_taps;
  sh.factor = c.decimation;
  sh.ld = in.dec_taps.size();
  sh.ls = in.ls_model;
  sh.lp = in.ls_plant;
  sh.mode = c.mode;
  sh.normalized = c.normalized;
  sh.separate_slow = c.separate_slow_input;
  sh.centralized = c.strategy == Strategy::centralized;
  sh.every_sample = c.update == Update::every_sample;
  sh.telemetry = c.telemetry_capacity != 0;
  sh.combine_every = c.combine_every;
  sh.eps = c.epsilon;
  sh.leakage = c.leakage;
  sh.out_limit = c.watchdog_output_limit;
  return sh;
}

/// c_lk column-major (nodes × nodes), as both stores take it.
std::vector<double> combination_columns(const EngineConfig& c) {
  std::vector<double> comb(c.nodes * c.nodes, 0.0);
  for (std::size_t k = 0; k < c.nodes; ++k)
    for (std::size_t l = 0; l < c.nodes; ++l) comb[l + k * c.nodes] = combination_weight(c, l, k);
  return comb;
}

template <class T>
std::vector<T> vec(std::span<const T> s) {
  return {s.begin(), s.end()};
}

/// Shared by both layouts: the AoS copies that weights() hands out.
template <class T>
class Mirrors {
 public:
  /// Allocates after the store, so that the kernels' buffers keep the heap
  /// placement they were tuned with.
  void allocate(std::size_t n, std::size_t m1, std::size_t m2) {
    m1_ = m1;
    m2_ = m2;
    w_.assign(n * m1, T{});
    h_.assign(n * m2, T{});
  }
  T* row(std::size_t k, bool slow) const noexcept { return (slow ? h_ : w_).data() + k * (slow ? m2_ : m1_); }
  std::size_t len(bool slow) const noexcept { return slow ? m2_ : m1_; }

 private:
  std::size_t m1_ = 0, m2_ = 0;
  mutable std::vector<T> w_, h_;
};

// Each layout's operations under one set of names, so that one backend
// class serves both stores.
template <class T>
void build(SoaStore<T>& st, const BackendInputs<T>& in) {
  st.build(shape_of(in), vec(in.dec_taps), vec(in.model_taps), vec(in.plant_taps), combination_columns(*in.cfg),
           in.acc_e, in.acc_d, in.cfg->simd, in.cfg->bit_exact);
}
template <class T>
void build(TapsStore<T>& st, const BackendInputs<T>& in) {
  st.build(shape_of(in), vec(in.dec_taps), vec(in.model_taps), vec(in.plant_taps), combination_columns(*in.cfg),
           in.acc_e, in.acc_d, in.cfg->simd);
}
template <class T>
void reset_node(SoaCore<T>& c, std::size_t k) noexcept {
  soa_reset_lane(c, k);
}
template <class T>
void reset_node(TapsCore<T>& c, std::size_t k) noexcept {
  taps_reset_node(c, k);
}
template <class T>
void reset_rest(SoaCore<T>& c) noexcept {
  soa_reset_all(c);
}
template <class T>
void reset_rest(TapsCore<T>& c) noexcept {
  taps_reset_all(c);
}
template <class T>
void weights_of(const SoaCore<T>& c, std::size_t k, bool slow, T* out) noexcept {
  soa_weights(c, k, slow, out);
}
template <class T>
void weights_of(const TapsCore<T>& c, std::size_t k, bool slow, T* out) noexcept {
  taps_weights(c, k, slow, out);
}
template <class T>
T energy_of(const SoaCore<T>& c, std::size_t k) noexcept {
  return soa_weight_energy(c, k);
}
template <class T>
T energy_of(const TapsCore<T>& c, std::size_t k) noexcept {
  return taps_weight_energy(c, k);
}
template <class T>
void energies_of(const SoaCore<T>& c, T* out, std::size_t) noexcept {
  soa_weight_energies(c, out);
}  // all lanes at once
template <class T>
void energies_of(const TapsCore<T>& c, T* out, std::size_t nodes) noexcept {
  for (std::size_t k = 0; k < nodes; ++k) out[k] = taps_weight_energy(c, k);
}

/// The optimized backend over either store: SoaStore (nodes in lanes) or
/// TapsStore (taps in lanes).
template <class T, class Store>
class StoreBackend final : public Backend<T> {
 public:
  explicit StoreBackend(const BackendInputs<T>& in) : n_(in.cfg->nodes) {
    build(store_, in);
    mirrors_.allocate(in.cfg->nodes, in.cfg->fast_taps, in.cfg->slow_taps);
  }
  void process(const BlockIo<T>& io, BlockSched<T>& sched) noexcept override { store_.fn(store_.core, io, sched); }
  void reset_node(std::size_t k) noexcept override { detail::reset_node(store_.core, k); }
  void reset_all() noexcept override {
    for (std::size_t k = 0; k < n_; ++k) detail::reset_node(store_.core, k);
    reset_rest(store_.core);
  }
  std::span<const T> weights(std::size_t k, bool slow) const noexcept override {
    T* out = mirrors_.row(k, slow);
    weights_of(store_.core, k, slow, out);
    return {out, mirrors_.len(slow)};
  }
  T weight_energy(std::size_t k) const noexcept override { return energy_of(store_.core, k); }
  const T* block_energies() const noexcept override { return store_.core.wenergy; }
  void weight_energies(T* out, std::size_t nodes) const noexcept override { energies_of(store_.core, out, nodes); }
  const char* name() const noexcept override { return store_.isa; }

 private:
  std::size_t n_;
  Mirrors<T> mirrors_;
  Store store_;
};

}  // namespace

template <class T>
std::unique_ptr<Backend<T>> make_optimized_backend(const BackendInputs<T>& in) {
  const EngineConfig& c = *in.cfg;
  // automatic: filters long for the fraction of the lanes the nodes fill
  // (layout_policy.hpp). The node-major layout has no bit-exact variant and
  // no fusion centre.
  const bool long_filters =
      c.fast_taps + c.slow_taps >= tap_lanes_min_taps(c.nodes, simd_vector_bytes(c.simd), sizeof(T));
  const bool tap_lanes =
      !c.bit_exact && c.strategy == Strategy::diffusion &&
      (c.layout == EngineConfig::Layout::tap_lanes || (c.layout == EngineConfig::Layout::automatic && long_filters));
  if (tap_lanes) return std::make_unique<StoreBackend<T, TapsStore<T>>>(in);
  return std::make_unique<StoreBackend<T, SoaStore<T>>>(in);
}

template std::unique_ptr<Backend<float>> make_optimized_backend(const BackendInputs<float>&);
template std::unique_ptr<Backend<double>> make_optimized_backend(const BackendInputs<double>&);

}  // namespace anc::detail
