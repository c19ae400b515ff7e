// SPDX-License-Identifier: Apache-2.0
// Internal: owner of the SoA engine state (allocation and set-up; never on
// the audio path). Included only by portable translation units.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "soa_core.hpp"

namespace anc::detail {

struct SoaShape {
  std::size_t nodes = 0, m1 = 0, m2 = 0, factor = 1, ld = 0, ls = 0, lp = 0;
  Mode mode = Mode::anc_offline;
  bool normalized = false, separate_slow = false, centralized = false, every_sample = true, telemetry = false;
  std::size_t combine_every = 1;
  double eps = 0, leakage = 0, out_limit = 0;
};

/// Hands out consecutive pieces of one buffer whose first piece starts on a
/// 64-byte boundary (the storage gets `count` elements plus the slack).
template <class T>
class AlignedCarver {
 public:
  AlignedCarver(std::vector<T>& storage, std::size_t count) {
    storage.assign(count + 64 / sizeof(T), T{});
    base_ = storage.data();
    while (reinterpret_cast<std::uintptr_t>(base_) % 64 != 0) ++base_;
  }
  T* take(std::size_t count) noexcept {
    T* p = base_;
    base_ += count;
    return p;
  }

 private:
  T* base_ = nullptr;
};

/// The shape's options into a core of either layout.
template <class T>
void fill_options(CoreOptions<T>& c, const SoaShape& sh, double* acc_e, double* acc_d) {
  c.mode = static_cast<int>(sh.mode);
  c.filtered = sh.mode != Mode::estimation;
  c.normalized = sh.normalized;
  c.separate_slow = sh.separate_slow;
  c.every_sample = sh.every_sample;
  c.telemetry = sh.telemetry;
  c.combine_every = sh.combine_every;
  c.eps = static_cast<T>(sh.eps);
  c.leakage = static_cast<T>(sh.leakage);
  c.out_limit = static_cast<T>(sh.out_limit);
  c.acc_e = acc_e;
  c.acc_d = acc_d;
}

/// One history line of the core to size: its window length and whether the
/// configuration uses it.
template <class T>
struct SoaWant {
  SoaLine<T>* line;
  std::size_t len;
  bool used;
};

struct SlotPlan;  // soa_core.cpp

template <class T>
class SoaStore {
 public:
  /// dec: ld shared taps; model: nodes × ls (row k = ŝ_k); plant: nodes × lp;
  /// comb: column-major c_lk (nodes × nodes).
  void build(const SoaShape& shape, const std::vector<T>& dec, const std::vector<T>& model, const std::vector<T>& plant,
             const std::vector<double>& comb, double* acc_e, double* acc_d, EngineConfig::Simd simd, bool exact);
  SoaCore<T> core;
  SoaBlockFn<T> fn = nullptr;
  const char* isa = "";

 private:
  std::vector<T> storage_;
  std::vector<std::uint32_t> chunk_row_, chunk_l_;
  std::vector<unsigned char> slot_idx_, fold_idx_, fold_keep_;
  std::vector<T> slot_coef_, extra_coef_;
  std::vector<std::uint32_t> extra_l_;
  void carve(const SoaWant<T>* lines, std::size_t nlines, bool own_s);
  void load_coefficients(const std::vector<T>& dec, const std::vector<T>& model, const std::vector<T>& plant,
                         const std::vector<double>& comb);
  void build_chunk_lists();
  void plan_slots(std::size_t lanes);
  void write_slot_tables(const SlotPlan& plan, const std::vector<std::vector<std::uint32_t>>& others,
                         std::size_t lanes);
};

extern template class SoaStore<float>;
extern template class SoaStore<double>;

}  // namespace anc::detail
