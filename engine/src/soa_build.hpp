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

template <class T>
class SoaStore {
 public:
  /// dec: ld shared taps; model: nodes × ls (row k = ŝ_k); plant: nodes × lp;
  /// comb: column-major c_lk (nodes × nodes).
  void build(const SoaShape& shape, const std::vector<T>& dec, const std::vector<T>& model,
             const std::vector<T>& plant, const std::vector<double>& comb, double* acc_e, double* acc_d,
             EngineConfig::Simd simd, bool exact);
  SoaCore<T> core;
  SoaBlockFn<T> fn = nullptr;
  const char* isa = "";

 private:
  std::vector<T> storage_;
  std::vector<std::uint32_t> chunk_row_, chunk_l_;
};

extern template class SoaStore<float>;
extern template class SoaStore<double>;

}  // namespace anc::detail
