// SPDX-License-Identifier: Apache-2.0
// Delay line over caller-provided storage (doubled buffer, no modulo).
//
// A DelayLine of length L keeps the L most recent samples and exposes them as
// one contiguous window, newest first: window()[i] = x(n - i). It uses a
// doubled buffer of 2*L elements that the caller owns (CMSIS style): every
// sample is written twice, so the window never wraps and reading it needs no
// index arithmetic. Non-copyable: copying audio state by accident is a bug.
//
// Real-time: push() and window() are O(1), never allocate or throw.
//
// On x86 (SSE2) a line of int16 samples (Q15) with L >= 8 writes the first 8
// samples of the new window with one 16-byte store (the 7 older ones are
// rewritten with their own values), so that a kernel's 16-byte load of the
// window right after push() is forwarded from that store; a 2-byte store
// cannot forward to a wider load and would stall it until the store retires.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "anc/dsp/realtime.hpp"

#if defined(__SSE2__)
#  include <emmintrin.h>
#endif

namespace anc::dsp {

template <class T>
class DelayLine {
 public:
  /// Storage elements needed for a delay line of `length` samples.
  static constexpr std::size_t storage_size(std::size_t length) noexcept { return 2 * length; }

  DelayLine() noexcept = default;
  /// `storage` must hold storage_size(length) elements and outlive the line;
  /// a smaller one (an Arena that ran out) gives a line of length 0, which
  /// writes nothing.
  DelayLine(std::span<T> storage, std::size_t length) noexcept
      : buf_(storage.data()), len_(storage.size() >= storage_size(length) ? length : 0), pos_(0) {
    reset();
  }
  DelayLine(const DelayLine&) = delete;
  DelayLine& operator=(const DelayLine&) = delete;
  DelayLine(DelayLine&& o) noexcept { *this = static_cast<DelayLine&&>(o); }
  DelayLine& operator=(DelayLine&& o) noexcept {
    buf_ = o.buf_;
    len_ = o.len_;
    pos_ = o.pos_;
    o.buf_ = nullptr;
    o.len_ = 0;
    o.pos_ = 0;
    return *this;
  }

  /// Clears the history to zero (signals are 0 before time 0).
  void reset() noexcept {
    for (std::size_t i = 0; i < 2 * len_; ++i) buf_[i] = T{};
    pos_ = 0;
  }

  ANC_REALTIME void push(T x) noexcept {
    if (len_ == 0) return;
    pos_ = (pos_ == 0 ? len_ : pos_) - 1;
#if defined(__SSE2__)
    if constexpr (std::is_same_v<T, std::int16_t>) {
      if (len_ >= 8) {
        // buf_[pos_ + 1 ..] is the previous window (at pos_ == len_ − 1 its
        // mirror); pos_ + 8 < 2·len_ for len_ >= 8.
        const __m128i older = _mm_loadu_si128(reinterpret_cast<const __m128i*>(buf_ + pos_ + 1));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(buf_ + pos_), _mm_insert_epi16(_mm_slli_si128(older, 2), x, 0));
        buf_[pos_ + len_] = x;
        return;
      }
    }
#endif
    buf_[pos_] = x;
    buf_[pos_ + len_] = x;
  }

  /// Contiguous window of size() samples, newest first.
  const T* window() const noexcept { return buf_ + pos_; }
  T operator[](std::size_t i) const noexcept { return buf_[pos_ + i]; }
  std::size_t size() const noexcept { return len_; }

 private:
  T* buf_ = nullptr;
  std::size_t len_ = 0;
  std::size_t pos_ = 0;
};

}  // namespace anc::dsp
