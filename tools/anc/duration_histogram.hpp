// SPDX-License-Identifier: Apache-2.0
// Callback durations of `anc live` in a fixed-size histogram, so that a run
// of any length keeps the same memory: log-spaced bins (ratio kRatio, from
// kLowUs to kHighUs), the count and the exact largest value. All the
// memory is allocated at construction, before the stream starts; add() and
// quantile() allocate nothing. Control thread only.
//
// quantile(q) is the nearest-rank quantile of the values added (the value
// of rank round(q·(n − 1)) in sorted order), read as the geometric middle
// of its bin and clamped to the largest value: within a factor
// sqrt(kRatio) (0.25 %) of the exact one for values in [kLowUs, kHighUs].
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace anc::cli {

class DurationHistogram {
 public:
  static constexpr double kLowUs = 0.1;   // values at or below fall in the first bin
  static constexpr double kHighUs = 1e8;  // values at or above fall in the last bin (100 s)
  static constexpr double kRatio = 1.005;

  DurationHistogram() : bins_(bin_of(kHighUs) + 1, 0) {}

  void add(double us) {
    ++bins_[bin_of(us)];
    ++count_;
    if (count_ == 1 || us > max_) max_ = us;
  }
  std::uint64_t count() const noexcept { return count_; }
  double max() const noexcept { return count_ ? max_ : 0.0; }
  std::size_t bins() const noexcept { return bins_.size(); }

  /// q in [0, 1]; 0 for an empty histogram.
  double quantile(double q) const {
    if (!count_) return 0.0;
    const auto last = static_cast<double>(count_ - 1);
    const auto rank = static_cast<std::uint64_t>(std::min(std::max(q, 0.0) * last + 0.5, last));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      seen += bins_[i];
      if (seen > rank) return std::min(middle(i), max_);
    }
    return max_;
  }

 private:
  static std::size_t bin_of(double us) {
    if (!(us > kLowUs)) return 0;  // also NaN
    if (us >= kHighUs) return static_cast<std::size_t>(std::log(kHighUs / kLowUs) / std::log(kRatio)) + 1;
    return static_cast<std::size_t>(std::log(us / kLowUs) / std::log(kRatio)) + 1;
  }
  /// Bin i > 0 holds [kLowUs·r^(i−1), kLowUs·r^i) (r = kRatio); bin 0 holds [0, kLowUs].
  static double middle(std::size_t i) {
    if (i == 0) return kLowUs;
    return kLowUs * std::pow(kRatio, static_cast<double>(i) - 0.5);
  }

  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

}  // namespace anc::cli
