// SPDX-License-Identifier: Apache-2.0
// Prints the Highway targets this CPU runs and the kernels the engine picks
// on it (their names end in the Highway target the dispatcher chose) for the
// paper's sizes and for long filters, f32 and f64 (tools/cross-aarch64
// reports them for each emulated CPU). A test: fails if an engine cannot be
// built or names no kernel.
#include <hwy/targets.h>

#include <cstdint>
#include <cstdio>
#include <cstring>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"

namespace {

template <class T>
const char* kernel_for(std::size_t nodes, std::size_t m1, std::size_t m2) {
  anc::EngineConfig c;
  c.nodes = nodes;
  c.fast_taps = m1;
  c.slow_taps = m2;
  c.combination = anc::combination_matrix(anc::make_ring(nodes), anc::Combination::metropolis);
  c.secondary = {{1.0, 0.5}};
  anc::Engine<T> engine(c);
  return engine.kernel_name();
}

}  // namespace

int main() {
  std::printf("highway: this CPU runs");
  for (std::int64_t t = hwy::SupportedTargets(); t != 0; t &= t - 1) std::printf(" %s", hwy::TargetName(t & -t));
  std::printf("\n");
  struct Row {
    const char* what;
    const char* f32;
    const char* f64;
  };
  const Row rows[] = {
      {"N = 10, M1/M2 = 16/8", kernel_for<float>(10, 16, 8), kernel_for<double>(10, 16, 8)},
      {"N = 10, M1/M2 = 256/64", kernel_for<float>(10, 256, 64), kernel_for<double>(10, 256, 64)},
      {"N = 1, M1/M2 = 16/8", kernel_for<float>(1, 16, 8), kernel_for<double>(1, 16, 8)},
  };
  int bad = 0;
  for (const Row& r : rows) {
    std::printf("kernel %-24s f32 %-14s f64 %s\n", r.what, r.f32, r.f64);
    if (!r.f32 || !r.f64 || !*r.f32 || !*r.f64) ++bad;
  }
  return bad;
}
