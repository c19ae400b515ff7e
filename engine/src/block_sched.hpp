// SPDX-License-Identifier: Apache-2.0
// Internal: what the engine shell hands to a backend (and its kernels) for
// one block: the schedules to advance, the step sizes, the adaptation state
// and the watchdog's trip callback. Plain data, no standard-library types:
// the ISA-specific kernel translation units include it too.
#pragma once

#include <cstddef>

namespace anc::detail {

template <class T>
struct BlockSched {
  std::size_t* until_slow = nullptr;     // fast samples to the next n = Δm + δ
  std::size_t* until_combine = nullptr;  // adaptations to the next combine
  T mu1{}, mu2{};
  bool frozen = false, bypass = false;
  void (*trip)(void* ctx, std::size_t node) = nullptr;  // counts, reports, resets the node
  void* ctx = nullptr;
};

}  // namespace anc::detail
