// SPDX-License-Identifier: Apache-2.0
// Hands out consecutive pieces of one caller-owned buffer (set-up time only).
#pragma once

#include <cstddef>
#include <span>

// ANC_DSP_ASSERT(cond): the debug check of dsp/'s set-up code. A firmware
// build may define it (e.g. to its own fault handler) before including any
// dsp/ header; otherwise it is assert() on a hosted build, a trap on a
// freestanding one, and nothing under NDEBUG.
#ifndef ANC_DSP_ASSERT
#  if defined(NDEBUG)
#    define ANC_DSP_ASSERT(cond) static_cast<void>(0)
#  elif __STDC_HOSTED__
#    include <cassert>
#    define ANC_DSP_ASSERT(cond) assert(cond)
#  else
#    define ANC_DSP_ASSERT(cond) ((cond) ? static_cast<void>(0) : __builtin_trap())
#  endif
#endif

namespace anc::dsp {

template <class T>
class Arena {
 public:
  explicit Arena(std::span<T> storage) noexcept : storage_(storage) {}
  /// The next n elements. When fewer are left (the storage was not sized
  /// with the matching storage_size() functions) it returns an empty span
  /// and exhausted() is true from then on; a debug build stops at
  /// ANC_DSP_ASSERT.
  std::span<T> take(std::size_t n) noexcept {
    const bool fits = n <= storage_.size() - used_;
    ANC_DSP_ASSERT(fits && "Arena::take: storage smaller than storage_size()");
    if (!fits) {
      exhausted_ = true;
      return {};
    }
    std::span<T> piece = storage_.subspan(used_, n);
    used_ += n;
    return piece;
  }
  std::size_t used() const noexcept { return used_; }
  /// True once a take() did not fit.
  bool exhausted() const noexcept { return exhausted_; }

 private:
  std::span<T> storage_;
  std::size_t used_ = 0;
  bool exhausted_ = false;
};

}  // namespace anc::dsp
