// SPDX-License-Identifier: Apache-2.0
// The Cortex-M4 side of tools/m4-cost: a bare-metal image for QEMU's
// mps2-an386 (start-up and output by semihosting from the firmware example,
// docs/examples/firmware/startup.cpp). It prints the hash lines of m4_case.hpp
// (the kernel sweep, then one node of docs/examples/firmware/node.hpp run
// block by block against its simulated plant, as EngineQ15 runs it on the
// host) and, for the cost, SysTick counts around every block call.
//
// SysTick runs on the processor clock: on hardware its counts are cycles;
// under qemu-system-arm -icount shift=0 virtual time advances 1 ns per
// instruction and the 25 MHz SysTick of the board counts once every 40
// instructions. The image times a loop of a known instruction count first
// (`calib`), so the script turns counts into instructions without assuming
// the ratio.
#include <cstddef>
#include <cstdint>

#include "m4_case.hpp"
#include "node.hpp"

void platform_write(const char* s);  // startup.cpp (semihosting)
int firmware_main();

namespace {

using m4case::q15_t;
using Node = fw::Node<m4case::kM1, m4case::kM2, m4case::kDelta, m4case::kLd, m4case::kLs, 0>;

// SysTick, Armv7-M system control space.
volatile std::uint32_t& syst_csr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t& syst_rvr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t& syst_cvr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);

void systick_start() {
  syst_rvr = 0x00FFFFFFu;
  syst_cvr = 0;
  syst_csr = 5u;  // enabled, processor clock, no interrupt
}
/// Counts elapsed since `from` (a down-counter of 24 bits).
std::uint32_t systick_since(std::uint32_t from) { return (from - syst_cvr) & 0x00FFFFFFu; }

char* put_str(char* p, const char* s) {
  while (*s) *p++ = *s++;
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
char* put_hex(char* p, std::uint64_t v) {
  for (int i = 15; i >= 0; --i) *p++ = "0123456789abcdef"[(v >> (4 * i)) & 0xFu];
  return p;
}

void hash_line(const char* name, std::uint64_t h, bool ok) {
  char line[96];
  char* p = put_str(line, name);
  *p++ = ' ';
  p = put_hex(p, h);
  p = put_str(p, ok ? " ok\n" : " MISMATCH\n");
  *p = '\0';
  platform_write(line);
}

void count_line(const char* name, std::uint64_t total, std::uint64_t count) {
  char line[96];
  char* p = put_str(line, "count ");
  p = put_str(p, name);
  *p++ = ' ';
  p = put_dec(p, total);
  *p++ = ' ';
  p = put_dec(p, count);
  p = put_str(p, "\n");
  *p = '\0';
  platform_write(line);
}

q15_t decimator[m4case::kLd];
q15_t plant_state[anc::dsp::FirQ15::state_size(m4case::kLs)], probe_state[anc::dsp::FirQ15::state_size(m4case::kLs)];
const std::int32_t kSelf[1] = {anc::dsp::kQ15One};  // one node: c_kk = 1

const q15_t* no_neighbour(void*, std::size_t) { return nullptr; }
volatile q15_t sink;  // keeps plant_block's result (and its dot products) alive

/// One block call: per sample the node's output, the simulated plant
/// e = d − s ∗ y, the adapt step; one combine at the end of the block.
[[gnu::noinline]] void node_block(Node& node, anc::dsp::FirQ15& plant, const q15_t* x, const q15_t* d, q15_t* e,
                                  q15_t* y) {
  for (std::size_t i = 0; i < m4case::kBlock; ++i) {
    y[i] = node.output(x[i]);
    e[i] = anc::dsp::sub_sat_q15(d[i], plant.step(y[i]));
    node.adapt(e[i]);
  }
  node.combine(no_neighbour, nullptr);
}

/// The simulated plant alone over the same block (its share of node_block).
[[gnu::noinline]] q15_t plant_block(anc::dsp::FirQ15& plant, const q15_t* y) {
  q15_t last = 0;
  for (std::size_t i = 0; i < m4case::kBlock; ++i) last = static_cast<q15_t>(last ^ plant.step(y[i]));
  return last;
}

/// 2 instructions per iteration (subs, bne), 2·n in all.
[[gnu::noinline]] void known_loop(std::uint32_t n) {
  asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
}

}  // namespace

int firmware_main() {
  bool all_ok = true;
  m4case::kernel_sweep([&](const char* name, std::uint64_t h, bool ok) {
    hash_line(name, h, ok);
    all_ok = all_ok && ok;
  });

  m4case::decimator_taps(decimator);
  static Node node(decimator, m4case::kSecondary, 0, kSelf, m4case::kMu, m4case::kPostShift);
  anc::dsp::FirQ15 plant(m4case::kSecondary, plant_state), probe(m4case::kSecondary, probe_state);
  m4case::Source source;
  m4case::Hash he, hy, hw;
  q15_t x[m4case::kBlock], d[m4case::kBlock], e[m4case::kBlock], y[m4case::kBlock];

  systick_start();
  constexpr std::uint32_t kLoop = 100000;
  std::uint32_t t0 = syst_cvr;
  known_loop(kLoop);
  count_line("calib", systick_since(t0), 2 * kLoop);

  std::uint64_t block_counts = 0, plant_counts = 0;
  for (std::size_t b = 0; b < m4case::kBlocks; ++b) {
    source.block(x, d);
    t0 = syst_cvr;
    node_block(node, plant, x, d, e, y);
    block_counts += systick_since(t0);
    t0 = syst_cvr;
    sink = plant_block(probe, y);
    plant_counts += systick_since(t0);
    he.add(e, m4case::kBlock);
    hy.add(y, m4case::kBlock);
  }
  hw.add(node.fast_weights(), m4case::kM1);
  hw.add(node.slow_weights(), m4case::kM2);
  hash_line("node_e", he.h, node.ok());
  hash_line("node_y", hy.h, node.ok());
  hash_line("node_weights", hw.h, node.ok());
  count_line("block", block_counts, m4case::kBlocks * m4case::kBlock);
  count_line("plant", plant_counts, m4case::kBlocks * m4case::kBlock);
  return all_ok && node.ok() ? 0 : 1;
}
