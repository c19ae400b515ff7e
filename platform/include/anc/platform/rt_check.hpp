// SPDX-License-Identifier: Apache-2.0
// Hooks that bracket the real-time part of an audio callback.
//
// The audio stream calls rt_enter() at the top of its callback and rt_exit()
// at the bottom. In a normal build they are two loads of a null function
// pointer. A test build links tools/anc/rt_check.cpp, which installs hooks
// that mark the thread as real-time and counts every malloc/free and mutex
// lock made while it is marked (see tests/live). Real-time: no system call.
#pragma once

namespace anc::platform {

struct RtHooks {
  void (*enter)() noexcept = nullptr;
  void (*exit)() noexcept = nullptr;
};

/// Set once, before any stream starts; read by the callbacks.
inline RtHooks rt_hooks;

inline void rt_enter() noexcept {
  if (rt_hooks.enter) rt_hooks.enter();
}
inline void rt_exit() noexcept {
  if (rt_hooks.exit) rt_hooks.exit();
}

}  // namespace anc::platform
