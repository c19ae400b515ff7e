// SPDX-License-Identifier: Apache-2.0
// Internal: the node-major ("taps in lanes") state of the optimized engine
// path, for long filters.
//
// The structure-of-arrays layout of soa_core.hpp puts the nodes in the vector
// lanes. With few nodes and many taps that wastes most of the combine (a
// 16-lane vector holds 10 nodes, of which ~4.6 are neighbours of a given node)
// and pads every row. Here every node owns contiguous arrays and the vector
// lanes run over taps:
//
// - weights w_k and h_k are stored *reversed* and front-padded with zeros to a
//   multiple of 64 bytes ("pad units"), one row of wstride = m1p + m2p values
//   per node, so that y = Σ_i w_i·x(n − i) is a dot product of the row with
//   the newest m1p entries of an ascending-time history;
// - every history is a *linear* buffer per node in ascending time, newest
//   entry at `cur` (shared by all nodes). A window of length L ends at cur;
//   when a line has no room for another sub-block, the newest `hist` entries
//   are moved to the front (every few sub-blocks, not every call).
//   The raw inputs of a whole sub-block are copied in at once (planar input
//   channels are already node-major), so x and s need no per-sample push;
//   the signals that do not depend on the weights (u, ū, x′, f) are computed
//   for the whole sub-block at its start, as FIRs vectorized over time, and
//   recomputed for one node after a watchdog reset of that node; only y, e
//   and the plant's y history are written sample by sample;
// - the strided slow regressor u′ = [f(n), f(n − Δ), …] is read from one of Δ
//   "phase" lines, each receiving every Δ-th f value, so it is contiguous too;
// - the combine w_k = Σ_{l∈N_k} c_lk φ_l runs over the CSR neighbour list:
//   only the non-zero c_lk, chunk by chunk over the taps right after the
//   adapt of that chunk, in place (no whole-row φ array).
//
// Padding: windows are read padded (the extra, older entries are finite and
// meet zero weights); the adapt writes zeros to the padding lanes (a select,
// so a non-finite regressor cannot leak into them), and the NLMS power masks
// them out.
//
// Plain data: the kernel (taps_kernel.cpp, every Highway target) and the
// portable set-up code (taps_core.cpp) share it.
// Real-time: the kernels never allocate, lock, throw or make system calls.
#pragma once

#include <cstddef>
#include <cstdint>

#include "soa_core.hpp"  // BlockSched, kSoaSubBlock

namespace anc::detail {

template <class T>
struct TapsLine {
  T* buf = nullptr;        // nodes × stride
  std::size_t stride = 0;  // elements per node
  std::size_t hist = 0;    // entries kept across a sub-block boundary (longest padded window − 1)
  std::size_t cur = 0;     // index of the newest entry (all nodes)
  std::size_t fresh = 0;   // most new entries in one sub-block
  std::size_t room = 0;    // entries usable before a rebase (hist + several sub-blocks)
  std::size_t base = 0;    // kernel: index of the current sub-block's first entry
};

/// Pad units per chunk of the adapt-combine (taps_kernel.cpp).
inline constexpr std::size_t kTapsChunk = 8;
/// Sub-blocks of fresh entries a history line holds between rebases.
inline constexpr std::size_t kTapsRebaseEvery = 4;

template <class T>
struct TapsCore : CoreOptions<T> {
  std::size_t n = 0;
  std::size_t m1 = 0, m2 = 0, m1p = 0, m2p = 0;  // taps and padded lengths
  std::size_t wstride = 0;                       // m1p + m2p
  std::size_t factor = 1;
  std::size_t ldp = 0, lsp = 0, lpp = 0;  // padded decimator, model ŝ, plant s lengths

  TapsLine<T> x, s, u, xf, ub, pl;  // s.buf == nullptr: the decimator reads x
  TapsLine<T>* f = nullptr;         // `factor` phase lines of the filtered slow signal
  std::size_t fphase = 0;           // the phase line of the newest f value

  T* w = nullptr;            // n × wstride, [w reversed | h reversed], front-padded
  T* phi = nullptr;          // n × kTapsChunk pad units: φ of one chunk of taps (scratch)
  const T** rows = nullptr;  // 2n: the fast and slow regressor windows of the current sample
  T* steps = nullptr;        // 2n: μ1'e_k, μ2'e_k of the current sample
  T* dec = nullptr;          // ldp shared decimator taps, reversed, front-padded
  T* model = nullptr;        // n × lsp, ŝ_k reversed, front-padded
  T* plant = nullptr;        // n × lpp: taps 1.. of s_k for the window ending one sample back (see build)
  T* plant0 = nullptr;       // n: s_k,0 (the tap of the newest y, kept off the window)
  T* mask = nullptr;         // 2 pad units: 1 where the first unit of the fast (0) / slow (1) row is a real tap
  T* held = nullptr;         // n: ū_k(n)
  T* err = nullptr;          // n: e_k used for adaptation
  T* wenergy = nullptr;      // n: ‖w_k‖² + ‖h_k‖² at the end of the last block
  T* scratch = nullptr;      // kSoaSubBlock + 4 pad units: f of one node over a sub-block
  T* yk = nullptr;           // n: y_k of the current sample (phase-ordered path)
  T* hk = nullptr;           // n: the plant's history term of the current sample
  T* ynext = nullptr;        // n: y_k of the next frame, summed by the combine
  T* hnext = nullptr;        // n: the plant's history term of the next frame (with ynext)
  T* ypart = nullptr;        // n × (wchunks + hchunks) pad units: its partial sum per chunk
  std::size_t wchunks = 0, hchunks = 0;  // adapt-combine chunks over w and over h
  bool reverse = false;                  // the next adapt-combine runs its chunks in reverse
  // Combine in CSR form: for node k, entries [nb_row[k], nb_row[k+1]) of (nb_col, nb_c).
  const std::uint32_t* nb_row = nullptr;
  const std::uint32_t* nb_col = nullptr;
  const T* nb_c = nullptr;
  const std::size_t* nb_off = nullptr;  // nb_col · kTapsChunk pad units: φ_l in the chunk scratch
  // Set by the kernel around an input-side watchdog trip: the current frame's
  // raw x and s are then not history yet and stay (they are sanitized next).
  bool keep_current_input = false;
};

template <class T>
using TapsBlockFn = void (*)(TapsCore<T>&, const BlockIo<T>&, BlockSched<T>&) noexcept;

// Portable helpers (taps_core.cpp).
template <class T>
void taps_reset_node(TapsCore<T>& c, std::size_t k) noexcept;
template <class T>
void taps_reset_all(TapsCore<T>& c) noexcept;
template <class T>
T taps_weight_energy(const TapsCore<T>& c, std::size_t k) noexcept;
/// w_k (fast) or h_k (slow) in natural tap order into out.
template <class T>
void taps_weights(const TapsCore<T>& c, std::size_t k, bool slow, T* out) noexcept;
/// The kernel of the Highway target simd_choose(want) picks (taps_kernel.cpp)
/// and its name ("taps-avx512", "taps-neon", ...). The node-major layout has
/// no bit-exact variant.
template <class T>
TapsBlockFn<T> taps_select(EngineConfig::Simd want, const char** name) noexcept;

}  // namespace anc::detail
