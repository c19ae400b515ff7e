// SPDX-License-Identifier: Apache-2.0
// Single-core peak FMA throughput of this machine (GFLOP/s, 2 flops per lane
// per FMA), measured with independent FMA chains in the widest vector unit the
// CPU has (AVX-512, else AVX2+FMA, else SSE2 multiply + add).
#pragma once

namespace anc::bench {

struct Peak {
  double gflops = 0.0;
  const char* isa = "";
};
Peak peak_fma_f32(double seconds = 0.2);
Peak peak_fma_f64(double seconds = 0.2);

}  // namespace anc::bench
