// Real-time annotation for the audio path.
//
// ANC_REALTIME marks every function that runs on the audio thread
// (Engine::process and everything below it). Such a function never allocates,
// locks, throws or makes a system call. Under clang it maps to the
// `nonblocking` function effect, so clang's -Wfunction-effects and
// RealtimeSanitizer check it; elsewhere it documents the contract, which the
// allocation-counting tests enforce.
#pragma once

#if defined(__clang__) && defined(__has_cpp_attribute)
#  if __has_cpp_attribute(clang::nonblocking)
#    define ANC_REALTIME [[clang::nonblocking]]
#  endif
#endif
#ifndef ANC_REALTIME
#  define ANC_REALTIME
#endif
