// SPDX-License-Identifier: Apache-2.0
// Internal: owner of the node-major engine state (allocation and set-up; never
// on the audio path). Included only by portable translation units.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "soa_build.hpp"  // SoaShape
#include "taps_core.hpp"

namespace anc::detail {

/// One history line of the core to size: its padded window, the entries a
/// sub-block adds, and whether the configuration uses it.
template <class T>
struct TapsWant {
  TapsLine<T>* line;
  std::size_t window, fresh;
  bool used;
};

template <class T>
class TapsStore {
 public:
  /// The same inputs as SoaStore::build (comb: column-major c_lk).
  void build(const SoaShape& shape, const std::vector<T>& dec, const std::vector<T>& model, const std::vector<T>& plant,
             const std::vector<double>& comb, double* acc_e, double* acc_d, EngineConfig::Simd simd);
  TapsCore<T> core;
  TapsBlockFn<T> fn = nullptr;
  const char* isa = "";

 private:
  std::vector<T> storage_;
  std::vector<TapsLine<T>> f_lines_;
  std::vector<std::uint32_t> nb_row_, nb_col_;
  std::vector<T> nb_c_;
  std::vector<std::size_t> nb_off_;
  std::vector<const T*> rows_;
  void carve(std::vector<TapsWant<T>>& lines);
  void load_coefficients(const SoaShape& sh, const std::vector<T>& dec, const std::vector<T>& model,
                         const std::vector<T>& plant);
  void build_neighbours(const std::vector<double>& comb);
};

extern template class TapsStore<float>;
extern template class TapsStore<double>;

}  // namespace anc::detail
