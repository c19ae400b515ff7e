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
#pragma once

#include <cstddef>
#include <span>

#include "anc/dsp/realtime.hpp"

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
