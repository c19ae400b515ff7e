// SPDX-License-Identifier: Apache-2.0
// `anc bench --transport zeromq` (bench_net.cpp).
#pragma once

#include <cstddef>
#include <vector>

namespace anc::cli {

struct NetBenchOptions {
  std::size_t nodes = 4, block = 64;
  double seconds = 2.0;  // audio per run
  std::vector<std::size_t> combine_every{1, 16};
};

void run_bench_zeromq(const NetBenchOptions& o);

}  // namespace anc::cli
