// SPDX-License-Identifier: Apache-2.0
// Hands out consecutive pieces of one caller-owned buffer (set-up time only).
#pragma once

#include <cstddef>
#include <span>

namespace anc::dsp {

template <class T>
class Arena {
 public:
  explicit Arena(std::span<T> storage) noexcept : storage_(storage) {}
  /// The next n elements; the caller sized the storage with the matching
  /// storage_size() functions, so running out is a programming error.
  std::span<T> take(std::size_t n) noexcept {
    std::span<T> piece = storage_.subspan(used_, n);
    used_ += n;
    return piece;
  }
  std::size_t used() const noexcept { return used_; }

 private:
  std::span<T> storage_;
  std::size_t used_ = 0;
};

}  // namespace anc::dsp
