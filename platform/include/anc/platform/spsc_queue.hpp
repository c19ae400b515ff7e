// SPDX-License-Identifier: Apache-2.0
// Lock-free single-producer / single-consumer ring of trivially copyable items.
//
// The one queue of the project: control into the audio thread, telemetry out
// of it, and the reader → engine → writer rings of the offline pipeline.
// Capacity is rounded up to a power of two and allocated once, at
// construction; try_push()/try_pop() never allocate, lock or block, and index
// with a mask. Producer and consumer indices live on separate cache lines, and
// each side caches the other's index so the common case touches only its own
// line (the readerwriterqueue / rigtorp layout).
//
// Exactly one thread may push and exactly one thread may pop.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <type_traits>

#include "anc/dsp/realtime.hpp"

namespace anc::platform {

inline constexpr std::size_t kCacheLine = 64;

template <class T>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "SpscQueue holds trivially copyable items");

 public:
  explicit SpscQueue(std::size_t min_capacity)
      : mask_(round_up_pow2(min_capacity < 1 ? 1 : min_capacity) - 1), slots_(std::make_unique<T[]>(mask_ + 1)) {}
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  std::size_t capacity() const noexcept { return mask_ + 1; }

  /// Producer side. Returns false (and drops nothing) when full.
  ANC_REALTIME bool try_push(const T& item) noexcept {
    const std::size_t head = head_.value.load(std::memory_order_relaxed);
    if (head - tail_cache_ > mask_) {
      tail_cache_ = tail_.value.load(std::memory_order_acquire);
      if (head - tail_cache_ > mask_) return false;
    }
    slots_[head & mask_] = item;
    head_.value.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. Returns false when empty.
  ANC_REALTIME bool try_pop(T& item) noexcept {
    const std::size_t tail = tail_.value.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.value.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    item = slots_[tail & mask_];
    tail_.value.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Approximate number of items (exact when both sides are idle).
  std::size_t size() const noexcept {
    return head_.value.load(std::memory_order_acquire) - tail_.value.load(std::memory_order_acquire);
  }

 private:
  static std::size_t round_up_pow2(std::size_t n) noexcept {
    std::size_t p = 1;
    while (p < n) p <<= 1;
    return p;
  }
  struct alignas(kCacheLine) Index {
    std::atomic<std::size_t> value{0};
  };

  const std::size_t mask_;
  std::unique_ptr<T[]> slots_;
  Index head_;                                      // written by the producer
  alignas(kCacheLine) std::size_t tail_cache_ = 0;  // producer's copy of tail_
  Index tail_;                                      // written by the consumer
  alignas(kCacheLine) std::size_t head_cache_ = 0;  // consumer's copy of head_
};

}  // namespace anc::platform
