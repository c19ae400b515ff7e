// SPDX-License-Identifier: Apache-2.0
// Set-up and the non-hot helpers of the SoA engine path (portable code).
#include <algorithm>
#include <cstring>
#include <iterator>
#include <span>

#include "simd_dispatch.hpp"
#include "soa_build.hpp"

namespace anc::detail {
namespace {

template <class T>
constexpr std::size_t lanes_per_vector() {
  return 64 / sizeof(T);
}

template <class T>
void clear_lane(SoaLine<T>& L, std::size_t lanes, std::size_t k) noexcept {
  if (!L.buf) return;
  for (std::size_t j = 0; j < 2 * L.cap; ++j) L.buf[j * lanes + k] = T{};
}
template <class T>
void clear_line(SoaLine<T>& L, std::size_t lanes) noexcept {
  if (!L.buf) return;
  std::fill_n(L.buf, 2 * L.cap * lanes, T{});
  L.pos = 0;
}

}  // namespace

template <class T>
void soa_reset_lane(SoaCore<T>& c, std::size_t k) noexcept {
  // The plant (simulated acoustics) is not part of the node: not cleared.
  for (SoaLine<T>* L : {&c.x, &c.s, &c.u, &c.xf, &c.ub, &c.f}) clear_lane(*L, c.lanes, k);
  for (std::size_t i = 0; i < c.m1; ++i) c.w[i * c.lanes + k] = T{};
  for (std::size_t i = 0; i < c.m2; ++i) c.h[i * c.lanes + k] = T{};
  c.err[k] = T{};
  c.held[k] = T{};
}

template <class T>
void soa_reset_all(SoaCore<T>& c) noexcept {
  for (SoaLine<T>* L : {&c.x, &c.s, &c.u, &c.xf, &c.ub, &c.f, &c.pl}) clear_line(*L, c.lanes);
  std::fill_n(c.w, c.m1 * c.lanes, T{});
  std::fill_n(c.h, c.m2 * c.lanes, T{});
  std::fill_n(c.err, c.lanes, T{});
  std::fill_n(c.held, c.lanes, T{});
}

template <class T>
T soa_weight_energy(const SoaCore<T>& c, std::size_t k) noexcept {
  T a{}, b{};
  for (std::size_t i = 0; i < c.m1; ++i) a += c.w[i * c.lanes + k] * c.w[i * c.lanes + k];
  for (std::size_t i = 0; i < c.m2; ++i) b += c.h[i * c.lanes + k] * c.h[i * c.lanes + k];
  return a + b;
}

template <class T>
void soa_weights(const SoaCore<T>& c, std::size_t k, bool slow, T* out) noexcept {
  const T* rows = slow ? c.h : c.w;
  const std::size_t len = slow ? c.m2 : c.m1;
  for (std::size_t i = 0; i < len; ++i) out[i] = rows[i * c.lanes + k];
}

template <class T>
void soa_weight_energies(const SoaCore<T>& c, T* out) noexcept {
  // Row by row over all lanes (vectorizes), each lane summed in the same order
  // as soa_weight_energy.
  const std::size_t P = c.lanes;
  T* a = c.tmp;
  T* b = c.tmp + P;
  for (std::size_t k = 0; k < P; ++k) a[k] = b[k] = T{};
  for (std::size_t i = 0; i < c.m1; ++i)
    for (std::size_t k = 0; k < P; ++k) a[k] += c.w[i * P + k] * c.w[i * P + k];
  for (std::size_t i = 0; i < c.m2; ++i)
    for (std::size_t k = 0; k < P; ++k) b[k] += c.h[i * P + k] * c.h[i * P + k];
  for (std::size_t k = 0; k < c.n; ++k) out[k] = a[k] + b[k];
}

EngineConfig::Simd resolve_simd(EngineConfig::Simd want) noexcept {
  using Simd = EngineConfig::Simd;
  const std::int64_t target = simd_choose(want);
#if HWY_ARCH_X86
  if (target == HWY_AVX3 || target == HWY_AVX3_DL) return Simd::avx512;
  if (target == HWY_AVX2) return Simd::avx2;
#endif
  (void)target;
  return Simd::generic;
}

/// Sizes every line and scratch row of the core and carves them out of one
/// 64-byte aligned buffer (rows are whole vectors of P lanes).
template <class T>
void SoaStore<T>::carve(const SoaWant<T>* lines, std::size_t nlines, bool own_s) {
  constexpr std::size_t W = lanes_per_vector<T>();
  SoaCore<T>& c = core;
  const std::size_t P = c.lanes;
  std::size_t rows = 0;
  for (const SoaWant<T>& l : std::span(lines, nlines))
    if (l.used) rows += 2 * (l.len + 1);
  // The five sub-block scratch arrays are staggered by 3 rows so that row f
  // of one and of another never share an address modulo 4 KiB (4K aliasing
  // stalls the loads of din/xin behind the stores to eout/yout).
  const std::size_t io_rows = (kSoaSubBlock + 3) * 5;
  rows += c.m1 + c.m2 + c.ls + c.lp + c.n + 1 + 1 + std::max<std::size_t>(8, c.m1 + c.m2) + 2 + 1 + io_rows;
  // Filters ahead of the frames (soa_prepare-inl.h): blocks of 8
  // outputs, the decimator's Δ frames apart, read up to 7·Δ rows past the
  // newest frame.
  c.lin_pad = 8 * std::max<std::size_t>(1, c.factor);
  const std::size_t xlin_rows = c.lin_pad + kSoaSubBlock + std::max(c.ld, c.ls);
  const std::size_t ulin_rows = c.lin_pad + kSoaSubBlock + c.ls;
  rows += xlin_rows * (own_s ? 2 : 1) + ulin_rows + 3 * kSoaSubBlock;
  const std::size_t scalars = c.ld;
  // 64-byte alignment of every row (rows are whole vectors).
  AlignedCarver<T> carver(storage_, rows * P + scalars + W);
  auto take = [&](std::size_t count) { return carver.take(count); };
  for (const SoaWant<T>& l : std::span(lines, nlines)) {
    l.line->len = l.len;
    l.line->cap = l.len + 1;
    l.line->pos = 0;
    l.line->buf = l.used ? take(2 * l.line->cap * P) : nullptr;
  }
  c.w = take(c.m1 * P);
  c.h = take(c.m2 * P);
  c.model = take(c.ls * P);
  c.plant = take(c.lp * P);
  c.comb = take(c.n * P);
  c.err = take(P);
  c.held = take(P);
  c.tmp = take(std::max<std::size_t>(8, c.m1 + c.m2) * P);
  c.steps = take(2 * P);
  c.wenergy = take(P);
  c.xin = take((kSoaSubBlock + 3) * P);
  c.din = take((kSoaSubBlock + 3) * P);
  c.sin = take((kSoaSubBlock + 3) * P);
  c.eout = take((kSoaSubBlock + 3) * P);
  c.yout = take((kSoaSubBlock + 3) * P);
  c.xlin = take(xlin_rows * P);
  c.slin = own_s ? take(xlin_rows * P) : nullptr;
  c.ulin = take(ulin_rows * P);
  c.xfpre = take(kSoaSubBlock * P);
  c.upre = take(kSoaSubBlock * P);
  c.fpre = take(kSoaSubBlock * P);
  c.dec = take(scalars);
}

/// The decimator, model, plant and combination coefficients in lane order.
template <class T>
void SoaStore<T>::load_coefficients(const std::vector<T>& dec, const std::vector<T>& model, const std::vector<T>& plant,
                                    const std::vector<double>& comb) {
  SoaCore<T>& c = core;
  const std::size_t P = c.lanes;
  for (std::size_t j = 0; j < c.ld; ++j) c.dec[j] = dec[j];
  for (std::size_t k = 0; k < c.n; ++k) {
    for (std::size_t j = 0; j < c.ls; ++j) c.model[j * P + k] = model[k * c.ls + j];
    for (std::size_t j = 0; j < c.lp; ++j) c.plant[j * P + k] = plant[k * c.lp + j];
    for (std::size_t l = 0; l < c.n; ++l) c.comb[l * P + k] = static_cast<T>(comb[l + k * c.n]);
  }
}

/// Block-sparse combine lists: neighbours with a non-zero weight in each
/// chunk of W lanes.
template <class T>
void SoaStore<T>::build_chunk_lists() {
  constexpr std::size_t W = lanes_per_vector<T>();
  SoaCore<T>& c = core;
  const std::size_t P = c.lanes;
  const std::size_t chunks = P / W;
  chunk_row_.assign(chunks + 1, 0);
  chunk_l_.clear();
  for (std::size_t q = 0; q < chunks; ++q) {
    for (std::size_t l = 0; l < c.n; ++l) {
      bool any = false;
      for (std::size_t k = q * W; k < std::min(c.n, (q + 1) * W); ++k) any |= c.comb[l * P + k] != T{};
      if (any) chunk_l_.push_back(static_cast<std::uint32_t>(l));
    }
    chunk_row_[q + 1] = static_cast<std::uint32_t>(chunk_l_.size());
  }
  c.chunk_row = chunk_row_.data();
  c.chunk_l = chunk_l_.data();
}

template <class T>
void SoaStore<T>::build(const SoaShape& sh, const std::vector<T>& dec, const std::vector<T>& model,
                        const std::vector<T>& plant, const std::vector<double>& comb, double* acc_e, double* acc_d,
                        EngineConfig::Simd simd, bool exact) {
  constexpr std::size_t W = lanes_per_vector<T>();
  SoaCore<T>& c = core;
  c = SoaCore<T>{};
  c.n = sh.nodes;
  c.lanes = (sh.nodes + W - 1) / W * W;
  const std::size_t P = c.lanes;
  c.m1 = sh.m1;
  c.m2 = sh.m2;
  c.factor = sh.factor;
  c.ld = sh.m2 > 0 ? sh.ld : 0;
  c.ls = sh.ls;
  c.lp = sh.mode == Mode::anc_offline ? sh.lp : 0;
  fill_options(c, sh, acc_e, acc_d);
  c.centralized = sh.centralized;
  const bool slow = c.m2 > 0;
  const bool own_s = slow && c.separate_slow;

  // Line lengths (window), then one spare slot each.
  std::size_t xlen = std::max(c.m1, c.ls);
  if (slow && !own_s) xlen = std::max(xlen, c.ld);
  const SoaWant<T> lines[] = {
      {&c.x, xlen, true},
      {&c.s, c.ld, own_s},
      {&c.u, c.m2, true},
      {&c.xf, c.m1, c.filtered},
      {&c.ub, c.ls, c.filtered && slow},
      {&c.f, slow ? (c.m2 - 1) * c.factor + 1 : 0, c.filtered && slow},
      {&c.pl, c.lp, c.lp > 0},
  };
  carve(lines, std::size(lines), own_s);
  load_coefficients(dec, model, plant, comb);
  build_chunk_lists();
  if (P == W && !exact) plan_slots(P);
  fn = soa_select<T>(simd, exact, &isa);
}

inline constexpr std::size_t kNoLane = ~std::size_t{0};

/// One candidate slot combine (see plan_slots).
struct SlotPlan {
  std::size_t slots = 0;
  std::vector<std::size_t> helper;   // per node: its helper lane, or kNoLane
  std::vector<std::size_t> covered;  // per node: others covered by slots and helper
  std::vector<std::uint32_t> extra;  // distinct l beyond the covered ones
  std::size_t nhelp = 0;
  double cost = 0.0;
};

namespace {

/// The plan with `slots` slots, with or without helper lanes, for nodes
/// whose other neighbours (ascending) are `others`, in `lanes` lanes.
SlotPlan make_slot_plan(const std::vector<std::vector<std::uint32_t>>& others, std::size_t n, std::size_t lanes,
                        std::size_t slots, bool helpers) {
  SlotPlan p;
  p.slots = slots;
  p.helper.assign(n, kNoLane);
  p.covered.assign(n, slots - 1);
  if (helpers && slots > 1) {
    std::vector<std::size_t> order;
    for (std::size_t k = 0; k < n; ++k)
      if (others[k].size() > slots - 1) order.push_back(k);
    // Longest lists first, ties by node: the order of a stable sort without
    // std::stable_sort (libstdc++ 12's uses the deprecated
    // get_temporary_buffer, which Clang warns about).
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return others[a].size() != others[b].size() ? others[a].size() > others[b].size() : a < b;
    });
    std::size_t lane = n;
    for (std::size_t k : order) {
      if (lane >= lanes) break;
      p.helper[k] = lane++;
      p.covered[k] = 2 * (slots - 1);
      ++p.nhelp;
    }
  }
  std::vector<bool> need(n, false);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = p.covered[k]; j < others[k].size(); ++j) need[others[k][j]] = true;
  for (std::size_t l = 0; l < n; ++l)
    if (need[l]) p.extra.push_back(static_cast<std::uint32_t>(l));
  const double sv = static_cast<double>(slots), ev = static_cast<double>(p.extra.size());
  const double hv = p.nhelp > 0 ? 1.0 : 0.0;
  p.cost = std::max((sv + ev) / 2.0, (2.0 * sv + ev - 1.0 + hv) / 3.0);
  return p;
}

/// Lane index `lane` as the permute index element `at` of a T-sized vector.
template <class T>
void put_lane_index(std::vector<unsigned char>& v, std::size_t at, std::size_t lane) {
  if constexpr (sizeof(T) == 4) {
    const auto x = static_cast<std::int32_t>(lane);
    std::memcpy(&v[at * 4], &x, 4);
  } else {
    const auto x = static_cast<std::int64_t>(lane);
    std::memcpy(&v[at * 8], &x, 8);
  }
}

}  // namespace

/// The slot combine for one vector of lanes, if it is cheaper than the mixed
/// one. Per output row, with S slots, E extra broadcasts and H = 1 if any
/// helper lane is used (else 0): S + E FMAs, S − 1 + H permutes and H adds;
/// FMAs and permutes share three pipes, the FMAs two of them (measured on
/// Zen 5), so a row costs max((S+E)/2, (2S+E−1+H)/3) cycles; the mixed
/// combine costs L/2 for the L neighbours in the chunk list (L FMAs, L/2
/// permutes). A node with more than S − 1 other neighbours takes a free
/// padding lane as its helper (the most overflowing nodes first) for the
/// next S − 1 of them; what neither covers goes to the extras. S (with or
/// without helpers) is chosen to minimize the cost. The order of the sum per
/// lane: itself, its other neighbours ascending (slots), the extras
/// ascending, then the helper lane's sum; the fast variant's tolerance covers
/// the reordering.
template <class T>
void SoaStore<T>::plan_slots(std::size_t lanes) {
  SoaCore<T>& c = core;
  std::vector<std::vector<std::uint32_t>> others(lanes);  // neighbours l != k, ascending
  std::size_t most = 0;
  for (std::size_t k = 0; k < c.n; ++k) {
    for (std::size_t l = 0; l < c.n; ++l)
      if (l != k && c.comb[l * lanes + k] != T{}) others[k].push_back(static_cast<std::uint32_t>(l));
    most = std::max(most, others[k].size());
  }
  SlotPlan best;
  best.cost = static_cast<double>(chunk_row_[1] - chunk_row_[0]) / 2.0;  // the mixed combine
  for (std::size_t s = 1; s <= most + 1; ++s)
    for (bool helpers : {false, true}) {
      SlotPlan p = make_slot_plan(others, c.n, lanes, s, helpers);
      if (p.cost < best.cost - 1e-9) best = std::move(p);
    }
  c.nslots = 0;
  c.nhelp = 0;
  if (best.slots == 0) return;
  write_slot_tables(best, others, lanes);
}

/// The permute indices and coefficients of the chosen plan, into the core.
template <class T>
void SoaStore<T>::write_slot_tables(const SlotPlan& best, const std::vector<std::vector<std::uint32_t>>& others,
                                    std::size_t lanes) {
  SoaCore<T>& c = core;
  const std::size_t S = best.slots;
  extra_l_ = best.extra;
  slot_idx_.assign(S * 64, 0);
  slot_coef_.assign(S * lanes, T{});
  extra_coef_.assign(extra_l_.size() * lanes, T{});
  std::vector<std::size_t> node_of(lanes, kNoLane);  // helper lane → its node
  for (std::size_t k = 0; k < c.n; ++k)
    if (best.helper[k] != kNoLane) node_of[best.helper[k]] = k;
  for (std::size_t s = 0; s < S; ++s) {
    for (std::size_t k = 0; k < lanes; ++k) {
      std::size_t src = k;
      T cf{};
      if (k < c.n) {
        if (s == 0) {
          cf = c.comb[k * lanes + k];
        } else if (s - 1 < others[k].size()) {
          src = others[k][s - 1];
          cf = c.comb[src * lanes + k];
        }
      } else if (node_of[k] != kNoLane && s > 0) {  // helper lane: the node's next S − 1 others
        const std::size_t node = node_of[k], j = S - 1 + (s - 1);
        if (j < others[node].size()) {
          src = others[node][j];
          cf = c.comb[src * lanes + node];
        }
      }
      put_lane_index<T>(slot_idx_, s * 64 / sizeof(T) + k, src);
      slot_coef_[s * lanes + k] = cf;
    }
  }
  for (std::size_t e = 0; e < extra_l_.size(); ++e) {
    const std::uint32_t l = extra_l_[e];
    for (std::size_t k = 0; k < c.n; ++k) {
      const auto& o = others[k];
      for (std::size_t j = best.covered[k]; j < o.size(); ++j)
        if (o[j] == l) extra_coef_[e * lanes + k] = c.comb[l * lanes + k];
    }
  }
  if (best.nhelp > 0) {
    fold_idx_.assign(64, 0);
    fold_keep_.assign(64, 0xFF);
    for (std::size_t k = 0; k < lanes; ++k) {
      put_lane_index<T>(fold_idx_, k,
                        (k < c.n && best.helper[k] != kNoLane) ? best.helper[k] : lanes);  // ≥ lanes: zero
      if (node_of[k] != kNoLane) std::memset(&fold_keep_[k * sizeof(T)], 0, sizeof(T));
    }
    c.fold_idx = fold_idx_.data();
    c.fold_keep = fold_keep_.data();
  }
  c.nslots = static_cast<std::uint32_t>(S);
  c.nextra = static_cast<std::uint32_t>(extra_l_.size());
  c.nhelp = static_cast<std::uint32_t>(best.nhelp);
  c.slot_idx = slot_idx_.data();
  c.slot_coef = slot_coef_.data();
  c.extra_l = extra_l_.data();
  c.extra_coef = extra_coef_.data();
}

template void soa_reset_lane<float>(SoaCore<float>&, std::size_t) noexcept;
template void soa_reset_lane<double>(SoaCore<double>&, std::size_t) noexcept;
template void soa_reset_all<float>(SoaCore<float>&) noexcept;
template void soa_reset_all<double>(SoaCore<double>&) noexcept;
template float soa_weight_energy<float>(const SoaCore<float>&, std::size_t) noexcept;
template double soa_weight_energy<double>(const SoaCore<double>&, std::size_t) noexcept;
template void soa_weights<float>(const SoaCore<float>&, std::size_t, bool, float*) noexcept;
template void soa_weights<double>(const SoaCore<double>&, std::size_t, bool, double*) noexcept;
template void soa_weight_energies<float>(const SoaCore<float>&, float*) noexcept;
template void soa_weight_energies<double>(const SoaCore<double>&, double*) noexcept;
template class SoaStore<float>;
template class SoaStore<double>;

}  // namespace anc::detail
