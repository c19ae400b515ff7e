// SPDX-License-Identifier: Apache-2.0
// Real-time annotation for the audio path.
//
// ANC_REALTIME marks every function that runs on the audio thread
// (Engine::process and everything below it). Such a function never allocates,
// locks, throws or makes a system call. It goes first on the declaration and
// on an out-of-line definition alike: `ANC_REALTIME void f() noexcept;`.
//
// Under Clang it is the `nonblocking` function effect. Clang wants that as a
// function-type attribute: `[[clang::nonblocking]]` in front of a declaration
// appertains to the declaration and is rejected, while the GNU spelling in
// front is moved onto the function type. Clang 19 then checks it on function
// pointer conversions and redeclarations only, not function bodies, so the
// allocation- and lock-counting tests (test_realtime, anc_rtcheck) stay the
// proof. Elsewhere the macro is empty and documents the contract.
#pragma once

#if defined(__clang__) && defined(__has_attribute)
#  if __has_attribute(nonblocking)
#    define ANC_REALTIME __attribute__((nonblocking))
#  endif
#endif
#ifndef ANC_REALTIME
#  define ANC_REALTIME
#endif
