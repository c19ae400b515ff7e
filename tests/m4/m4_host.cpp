// SPDX-License-Identifier: Apache-2.0
// The host side of tools/m4-cost: the hash lines of m4_case.hpp from this
// build's kernels (x86-64: the SSE2 paths) and from EngineQ15 running the
// same one-node case (anc_offline, N = 1, combine once per block), which is
// also checked against the scalar reference model (q15_reference.hpp). The
// script requires the Cortex-M4 images (generic and DSP-extension) to print
// the same lines. Exit status 1 if a self-check fails.
#include <cstdint>
#include <cstdio>
#include <vector>

#include "anc/engine/engine_q15.hpp"
#include "m4_case.hpp"
#include "q15_reference.hpp"

namespace {

bool all_ok = true;

void hash_line(const char* name, std::uint64_t h, bool ok) {
  std::printf("%s %016llx %s\n", name, static_cast<unsigned long long>(h), ok ? "ok" : "MISMATCH");
  all_ok = all_ok && ok;
}

}  // namespace

int main() {
  using m4case::q15_t;
  m4case::kernel_sweep(hash_line);

  std::vector<q15_t> dec(m4case::kLd);
  m4case::decimator_taps(dec.data());
  anc::EngineConfig c;
  c.mode = anc::Mode::anc_offline;
  c.nodes = 1;
  c.fast_taps = m4case::kM1;
  c.slow_taps = m4case::kM2;
  c.decimation = m4case::kDelta;
  c.mu_fast = c.mu_slow = m4case::kMu / 32768.0;
  c.q15_post_shift = m4case::kPostShift;
  c.combine_every = m4case::kBlock;
  for (const q15_t v : dec) c.decimator_coeffs.push_back(v / 32768.0);
  std::vector<double> path;
  for (const q15_t v : m4case::kSecondary) path.push_back(v / 32768.0);
  c.secondary = {path};
  anc::EngineQ15 engine(c);

  const std::size_t frames = m4case::kBlock * m4case::kBlocks;
  m4case::Source source;
  std::vector<q15_t> x(frames), d(frames), e(frames), y(frames);
  for (std::size_t b = 0; b < m4case::kBlocks; ++b) {
    const std::size_t o = b * m4case::kBlock;
    source.block(x.data() + o, d.data() + o);
    anc::BlockIoQ15 io;
    io.frames = m4case::kBlock;
    io.x = {x.data() + o, m4case::kBlock};
    io.d = {d.data() + o, m4case::kBlock};
    io.e = {e.data() + o, m4case::kBlock};
    io.y = {y.data() + o, m4case::kBlock};
    engine.process(io);
  }
  // The independent reference: q15ref::network, one node, combine every sample
  // (for one node the Q15 combine with c_kk = 1 is the identity).
  q15ref::NetworkSpec sp;
  sp.nodes = 1;
  sp.m1 = m4case::kM1;
  sp.m2 = m4case::kM2;
  sp.factor = m4case::kDelta;
  sp.p = m4case::kPostShift;
  sp.anc = true;
  sp.mu1 = sp.mu2 = m4case::kMu;
  sp.dec = dec;
  sp.path.assign(std::begin(m4case::kSecondary), std::end(m4case::kSecondary));
  sp.c = {{anc::dsp::kQ15One}};
  const bool ref_ok = q15ref::network(sp, x, d, frames) == e;

  m4case::Hash he, hy, hw;
  he.add(e.data(), frames);
  hy.add(y.data(), frames);
  hw.add(engine.fast_weights(0).data(), m4case::kM1);
  hw.add(engine.slow_weights(0).data(), m4case::kM2);
  hash_line("node_e", he.h, ref_ok);
  hash_line("node_y", hy.h, true);
  hash_line("node_weights", hw.h, true);
  return all_ok ? 0 : 1;
}
