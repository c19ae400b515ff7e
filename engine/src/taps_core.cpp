// SPDX-License-Identifier: Apache-2.0
// Set-up and the non-hot helpers of the node-major engine path (portable code).
#include "taps_build.hpp"

#include <algorithm>

namespace anc::detail {
namespace {

template <class T>
constexpr std::size_t pad_unit() {
  return 64 / sizeof(T);
}
constexpr std::size_t round_up(std::size_t v, std::size_t unit) { return (v + unit - 1) / unit * unit; }

template <class T>
void clear_node(TapsLine<T>& L, std::size_t k, std::size_t upto) noexcept {
  if (!L.buf) return;
  std::fill_n(L.buf + k * L.stride, std::min(upto, L.stride), T{});
}
template <class T>
void clear_line(TapsLine<T>& L, std::size_t nodes) noexcept {
  if (!L.buf) return;
  std::fill_n(L.buf, nodes * L.stride, T{});
  L.cur = L.hist - 1;
}

}  // namespace

template <class T>
void taps_reset_node(TapsCore<T>& c, std::size_t k) noexcept {
  // History up to and including the newest entry; the raw inputs of the rest
  // of the sub-block (already copied in) are not history yet. The plant
  // (simulated acoustics) is not part of the node: not cleared.
  const std::size_t keep = c.keep_current_input ? 0 : 1;
  if (c.x.buf) clear_node(c.x, k, c.x.cur + keep);
  if (c.s.buf) clear_node(c.s, k, c.s.cur + keep);
  for (TapsLine<T>* L : {&c.u, &c.xf, &c.ub}) clear_node(*L, k, L->cur + 1);
  for (std::size_t p = 0; p < c.factor && c.f; ++p) clear_node(c.f[p], k, c.f[p].cur + 1);
  std::fill_n(c.w + k * c.wstride, c.wstride, T{});
  c.held[k] = T{};
  c.err[k] = T{};
}

template <class T>
void taps_reset_all(TapsCore<T>& c) noexcept {
  for (TapsLine<T>* L : {&c.x, &c.s, &c.u, &c.xf, &c.ub, &c.pl}) clear_line(*L, c.n);
  for (std::size_t p = 0; p < c.factor && c.f; ++p) clear_line(c.f[p], c.n);
  c.fphase = 0;
  std::fill_n(c.w, c.n * c.wstride, T{});
  std::fill_n(c.held, c.n, T{});
  std::fill_n(c.err, c.n, T{});
}

template <class T>
T taps_weight_energy(const TapsCore<T>& c, std::size_t k) noexcept {
  const T* r = c.w + k * c.wstride;
  T a{}, b{};
  for (std::size_t i = 0; i < c.m1p; ++i) a += r[i] * r[i];
  for (std::size_t i = c.m1p; i < c.wstride; ++i) b += r[i] * r[i];
  return a + b;
}

template <class T>
void taps_weights(const TapsCore<T>& c, std::size_t k, bool slow, T* out) noexcept {
  const T* r = c.w + k * c.wstride + (slow ? c.m1p : 0);
  const std::size_t len = slow ? c.m2 : c.m1, padded = slow ? c.m2p : c.m1p;
  for (std::size_t i = 0; i < len; ++i) out[i] = r[padded - 1 - i];
}

/// Sizes every history line, the weights and the scratch, and carves them
/// out of one 64-byte aligned buffer.
template <class T>
void TapsStore<T>::carve(std::vector<TapsWant<T>>& lines) {
  constexpr std::size_t U = pad_unit<T>();
  TapsCore<T>& c = core;
  // Room for kTapsRebaseEvery sub-blocks between rebases; strides with a
  // pad unit of slack (the block FIRs compute whole vectors past the last
  // frame), a whole number of 64-byte units plus one, so that the same tap of
  // consecutive nodes does not share an address modulo 4 KiB.
  std::size_t total = 0;
  for (TapsWant<T>& l : lines) {
    if (!l.used) continue;
    l.line->hist = l.window - 1;
    l.line->fresh = l.fresh;
    l.line->room = l.line->hist + kTapsRebaseEvery * l.fresh;
    l.line->stride = round_up(l.line->room + U, U) + U;
    total += c.n * l.line->stride;
  }
  total += c.n * (c.wstride + kTapsChunk * U);     // w, φ chunk scratch
  total += c.ldp + c.n * (c.lsp + c.lpp) + 2 * U;  // taps, masks
  c.wchunks = (c.m1p + kTapsChunk * U - 1) / (kTapsChunk * U);
  c.hchunks = (c.m2p + kTapsChunk * U - 1) / (kTapsChunk * U);
  const std::size_t nchunks = c.wchunks + c.hchunks;
  total +=
      10 * round_up(c.n, U) + c.n * U * nchunks + kSoaSubBlock + 4 * U;  // per-node scalars, y partial sums, f scratch
  AlignedCarver<T> carver(storage_, total);
  auto take = [&](std::size_t count) { return carver.take(count); };
  for (const TapsWant<T>& l : lines) {
    if (!l.used) continue;
    l.line->buf = take(c.n * l.line->stride);
    l.line->cur = l.line->hist - 1;
  }
  c.f = f_lines_.empty() ? nullptr : f_lines_.data();
  c.w = take(c.n * c.wstride);
  c.phi = take(c.n * kTapsChunk * U);
  c.steps = take(2 * round_up(c.n, U));
  rows_.assign(2 * c.n, nullptr);
  c.rows = rows_.data();
  c.dec = take(c.ldp);
  c.model = take(c.n * c.lsp);
  c.plant = take(c.n * c.lpp);
  c.mask = take(2 * U);
  c.held = take(round_up(c.n, U));
  c.err = take(round_up(c.n, U));
  c.wenergy = take(round_up(c.n, U));
  c.plant0 = take(round_up(c.n, U));
  c.yk = take(round_up(c.n, U));
  c.hk = take(round_up(c.n, U));
  c.ynext = take(round_up(c.n, U));
  c.ypart = take(c.n * U * nchunks);
  c.hnext = take(round_up(c.n, U));
  c.scratch = take(kSoaSubBlock + 4 * U);
}

/// The decimator, model and plant taps in the layout the kernels read, and
/// the padding masks of the adapt.
template <class T>
void TapsStore<T>::load_coefficients(const SoaShape& sh, const std::vector<T>& dec, const std::vector<T>& model,
                                     const std::vector<T>& plant) {
  constexpr std::size_t U = pad_unit<T>();
  TapsCore<T>& c = core;
  const bool slow = c.m2 > 0;
  // Taps reversed and front-padded: element i of a padded row of length Lp
  // multiplies the history entry Lp − 1 − i samples before the newest.
  auto reversed = [](T* out, std::size_t padded, const T* taps, std::size_t len) {
    for (std::size_t j = 0; j < len; ++j) out[padded - 1 - j] = taps[j];
  };
  if (slow) reversed(c.dec, c.ldp, dec.data(), sh.ld);
  for (std::size_t k = 0; k < c.n; ++k) {
    if (c.lsp) reversed(c.model + k * c.lsp, c.lsp, model.data() + k * sh.ls, sh.ls);
    if (c.lpp) {
      // Element i of the window ending one sample back is y(n − lpp + i):
      // tap s_{lpp − i}, for 1 <= lpp − i < lp.
      const T* sk = plant.data() + k * sh.lp;
      c.plant0[k] = sk[0];
      for (std::size_t j = 1; j < sh.lp; ++j) c.plant[k * c.lpp + c.lpp - j] = sk[j];
    }
  }
  for (std::size_t i = 0; i < U; ++i) {
    c.mask[i] = (i >= c.m1p - c.m1) ? T(1) : T{};
    c.mask[U + i] = (slow && i >= c.m2p - c.m2) ? T(1) : T{};
  }
}

/// The combination as CSR neighbour lists (non-zero c_lk only) with each
/// neighbour's offset into the φ chunk scratch.
template <class T>
void TapsStore<T>::build_neighbours(const std::vector<double>& comb) {
  constexpr std::size_t U = pad_unit<T>();
  TapsCore<T>& c = core;
  nb_row_.assign(c.n + 1, 0);
  nb_col_.clear();
  nb_c_.clear();
  for (std::size_t k = 0; k < c.n; ++k) {
    for (std::size_t l = 0; l < c.n; ++l) {
      const double cv = comb[l + k * c.n];
      if (cv == 0.0) continue;
      nb_col_.push_back(static_cast<std::uint32_t>(l));
      nb_c_.push_back(static_cast<T>(cv));
    }
    nb_row_[k + 1] = static_cast<std::uint32_t>(nb_col_.size());
  }
  c.nb_row = nb_row_.data();
  c.nb_col = nb_col_.data();
  c.nb_c = nb_c_.data();
  nb_off_.clear();
  for (std::uint32_t l : nb_col_) nb_off_.push_back(l * kTapsChunk * U);
  c.nb_off = nb_off_.data();
}

template <class T>
void TapsStore<T>::build(const SoaShape& sh, const std::vector<T>& dec, const std::vector<T>& model,
                         const std::vector<T>& plant, const std::vector<double>& comb, double* acc_e, double* acc_d,
                         EngineConfig::Simd simd) {
  constexpr std::size_t U = pad_unit<T>();
  TapsCore<T>& c = core;
  c = TapsCore<T>{};
  c.n = sh.nodes;
  c.m1 = sh.m1;
  c.m2 = sh.m2;
  c.m1p = round_up(sh.m1, U);
  c.m2p = round_up(sh.m2, U);
  c.wstride = c.m1p + c.m2p;
  c.factor = sh.factor;
  const bool slow = c.m2 > 0;
  fill_options(c, sh, acc_e, acc_d);
  c.ldp = slow ? round_up(sh.ld, U) : 0;
  c.lsp = c.filtered ? round_up(sh.ls, U) : 0;
  c.lpp = sh.mode == Mode::anc_offline ? round_up(sh.lp, U) : 0;
  const bool own_s = slow && c.separate_slow;

  // Lines: (history = longest padded window − 1, new entries per sub-block).
  const std::size_t per_slow = (kSoaSubBlock + c.factor - 1) / c.factor;
  std::size_t xwin = std::max(c.m1p, c.lsp);
  if (slow && !own_s) xwin = std::max(xwin, c.ldp);
  f_lines_.assign(slow && c.filtered ? c.factor : 0, TapsLine<T>{});
  std::vector<TapsWant<T>> lines = {
      {&c.x, xwin, kSoaSubBlock, true},
      {&c.s, c.ldp, kSoaSubBlock, own_s},
      {&c.u, c.m2p, per_slow, slow},
      {&c.xf, c.m1p, kSoaSubBlock, c.filtered},
      {&c.ub, c.lsp, kSoaSubBlock, c.filtered && slow},
      {&c.pl, c.lpp + 1, kSoaSubBlock, c.lpp > 0},  // the plant window ends one sample back
  };
  for (TapsLine<T>& L : f_lines_) lines.push_back({&L, c.m2p, per_slow, true});
  carve(lines);
  load_coefficients(sh, dec, model, plant);
  build_neighbours(comb);
  fn = taps_select<T>(simd, &isa);
}

template void taps_reset_node<float>(TapsCore<float>&, std::size_t) noexcept;
template void taps_reset_node<double>(TapsCore<double>&, std::size_t) noexcept;
template void taps_reset_all<float>(TapsCore<float>&) noexcept;
template void taps_reset_all<double>(TapsCore<double>&) noexcept;
template float taps_weight_energy<float>(const TapsCore<float>&, std::size_t) noexcept;
template double taps_weight_energy<double>(const TapsCore<double>&, std::size_t) noexcept;
template void taps_weights<float>(const TapsCore<float>&, std::size_t, bool, float*) noexcept;
template void taps_weights<double>(const TapsCore<double>&, std::size_t, bool, double*) noexcept;
template class TapsStore<float>;
template class TapsStore<double>;

}  // namespace anc::detail
