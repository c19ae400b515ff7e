// SPDX-License-Identifier: Apache-2.0
// The firmware example: two Q15 FxDMLMS nodes (node.hpp) on one board, each
// with its simulated acoustic plant, exchanging their estimates through the
// application's callback. The same source builds for the host (stdout) and
// for Cortex-M4 (semihosting; startup.cpp, mps2_an386.ld); `run` compares
// the two outputs bit for bit. The output line holds hashes of every error
// sample and of the final weights, and the energies of node 0's primary
// noise d and residual e over the last 1000 samples.
#include <cstddef>
#include <cstdint>

#include "anc/dsp/design.hpp"
#include "anc/dsp/q15.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "node.hpp"

void platform_write(const char* s);  // startup.cpp (semihosting) or host.cpp (stdout)
int firmware_main();

namespace {

using anc::dsp::q15_t;
// The paper's E3 sizes (SPEC §7): M1 = 16, M2 = 8, Δ = 2, Ld = 16Δ + 1, Ls = 8.
constexpr std::size_t kM1 = 16, kM2 = 8, kDelta = 2, kLd = anc::dsp::default_decimator_taps(kDelta), kLs = 8;
constexpr std::size_t kNodes = 2, kFrames = 8000, kWindow = 1000;
using EmbeddedNode = fw::Node<kM1, kM2, kDelta, kLd, kLs, kNodes - 1>;

// Primary and secondary paths (Q15). ŝ = s: the model is exact.
constexpr q15_t kPrimary[kLs] = {0, 2000, 9000, 6000, -3000, 1500, 800, -400};
constexpr q15_t kSecondary[kLs] = {12000, 6000, -2500, 1200, 600, -300, 150, 0};
// Each node's column of the combination matrix: 1/2 itself, 1/2 the other.
constexpr std::int32_t kColumn[kNodes] = {16384, 16384};
constexpr q15_t kMu = 9830;  // μ = 0.3
constexpr int kPostShift = 2;

// Decimator taps, designed at start-up (floating point, once) and rounded to Q15.
q15_t decimator[kLd];
EmbeddedNode nodes[kNodes] = {{decimator, kSecondary, kNodes - 1, kColumn, kMu, kPostShift},
                              {decimator, kSecondary, kNodes - 1, kColumn, kMu, kPostShift}};
// The simulated room: per node a primary path (reference -> error mic) and a
// secondary path (loudspeaker -> error mic), each a Q15 FIR over static state.
q15_t primary_state[kNodes][anc::dsp::FirQ15::state_size(kLs)];
q15_t secondary_state[kNodes][anc::dsp::FirQ15::state_size(kLs)];
anc::dsp::FirQ15 primary[kNodes] = {{kPrimary, primary_state[0]}, {kPrimary, primary_state[1]}};
anc::dsp::FirQ15 secondary[kNodes] = {{kSecondary, secondary_state[0]}, {kSecondary, secondary_state[1]}};

// The diffusion exchange of this board: node k's only neighbour is the other
// node, whose φ is in memory. A networked board would send nodes[k].phi()
// and return the received φ here.
const q15_t* fetch_neighbour(void* ctx, std::size_t) { return nodes[1 - *static_cast<std::size_t*>(ctx)].phi(); }

// A fixed-seed noise source per node (LCG), about −12 dBFS.
std::uint32_t lcg[kNodes] = {1u, 2u};
q15_t noise(std::size_t k) {
  lcg[k] = lcg[k] * 1664525u + 1013904223u;
  return static_cast<q15_t>(static_cast<std::int32_t>(lcg[k] >> 16) / 4 - 8192);
}

std::uint32_t fnv1a(std::uint32_t h, q15_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  for (int b = 0; b < 2; ++b) h = (h ^ ((u >> (8 * b)) & 0xFFu)) * 16777619u;
  return h;
}

char* put_hex(char* p, std::uint32_t v) {
  for (int i = 7; i >= 0; --i) *p++ = "0123456789abcdef"[(v >> (4 * i)) & 0xFu];
  return p;
}
char* put_dec(char* p, std::uint64_t v) {
  char tmp[24];
  int n = 0;
  do tmp[n++] = static_cast<char>('0' + v % 10);
  while ((v /= 10) != 0);
  while (n) *p++ = tmp[--n];
  return p;
}
char* put_str(char* p, const char* s) {
  while (*s) *p++ = *s++;
  return p;
}

}  // namespace

int firmware_main() {
  double taps[kLd];
  anc::dsp::design_antialias(std::span<double>(taps), kDelta);
  for (std::size_t i = 0; i < kLd; ++i) {
    bool ok = true;
    decimator[i] = anc::dsp::to_q15(taps[i], ok);
  }
  std::uint32_t e_hash = 2166136261u, w_hash = 2166136261u;
  std::uint64_t d2 = 0, e2 = 0;  // node 0, the last kWindow samples
  std::size_t id[kNodes] = {0, 1};
  for (std::size_t n = 0; n < kFrames; ++n) {
    for (std::size_t k = 0; k < kNodes; ++k) {
      const q15_t x = noise(k);
      const q15_t y = nodes[k].output(x);
      const q15_t d = primary[k].step(x);
      const q15_t e = anc::dsp::sub_sat_q15(d, secondary[k].step(y));  // the error microphone
      nodes[k].adapt(e);
      e_hash = fnv1a(e_hash, e);
      if (k == 0 && n >= kFrames - kWindow) {
        d2 += static_cast<std::uint64_t>(std::int64_t{d} * d);
        e2 += static_cast<std::uint64_t>(std::int64_t{e} * e);
      }
    }
    for (std::size_t k = 0; k < kNodes; ++k) nodes[k].combine(fetch_neighbour, &id[k]);
  }
  for (std::size_t k = 0; k < kNodes; ++k) {
    for (std::size_t i = 0; i < kM1; ++i) w_hash = fnv1a(w_hash, nodes[k].fast_weights()[i]);
    for (std::size_t i = 0; i < kM2; ++i) w_hash = fnv1a(w_hash, nodes[k].slow_weights()[i]);
  }
  char line[160];
  char* p = put_str(line, "firmware: e-hash ");
  p = put_hex(p, e_hash);
  p = put_str(p, " w-hash ");
  p = put_hex(p, w_hash);
  p = put_str(p, " d2 ");
  p = put_dec(p, d2);
  p = put_str(p, " e2 ");
  p = put_dec(p, e2);
  p = put_str(p, nodes[0].ok() && nodes[1].ok() ? " ok\n" : " STORAGE\n");
  *p = '\0';
  platform_write(line);
  return 0;
}
