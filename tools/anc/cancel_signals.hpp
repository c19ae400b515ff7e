// SPDX-License-Identifier: Apache-2.0
// Ctrl-C for the commands that write files (anc process, anc demo): the first
// SIGINT, SIGTERM, SIGHUP or SIGPIPE sets the cancel flag, the work stops at
// its next check (within a second) and unwinding removes the temporary
// files; a second signal removes the registered temporary files at once
// (anc::io::remove_temp_files_from_signal) and exits with 128 + the signal.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <atomic>

#include "anc/io/outputs.hpp"

namespace anc::cli {

inline std::atomic<bool> g_cancel{false};
inline std::atomic<int> g_cancel_signals{0};

extern "C" inline void anc_on_cancel_signal(int sig) {
  g_cancel.store(true);
  if (g_cancel_signals.fetch_add(1) > 0) {
    io::remove_temp_files_from_signal();
    ::_exit(128 + sig);
  }
}

inline void install_cancel_signals() {
  struct sigaction sa{};
  sa.sa_handler = anc_on_cancel_signal;
  sigemptyset(&sa.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) ::sigaction(sig, &sa, nullptr);
}

}  // namespace anc::cli
