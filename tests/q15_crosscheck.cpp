// SPDX-License-Identifier: Apache-2.0
// Cross-platform check of the Q15 path (no gtest, so it cross-builds for
// 32-bit Arm Linux): runs the Q15 kernels and EngineQ15 on fixed inputs made
// by integer-only generators, checks every kernel against the scalar
// reference (q15_reference.hpp), and prints one FNV-1a hash per output.
// tools/cross-check runs the x86-64 build and the armhf build under qemu-user
// and requires identical output. Exit status 1 if a self-check fails.
#include <cstdint>
#include <cstdio>
#include <vector>

#include "anc/dsp/q15_combine.hpp"
#include "anc/dsp/q15_decimator.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/dsp/q15_lms.hpp"
#include "anc/dsp/q15_two_rate_regressor.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"
#include "q15_reference.hpp"

namespace {

using Vec = std::vector<std::int16_t>;

struct Gen {  // xorshift64*: integer only, identical everywhere
  std::uint64_t s;
  std::int16_t next(int bits = 16) {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    const std::uint64_t r = s * 2685821657736338717ull;
    return static_cast<std::int16_t>(static_cast<std::int64_t>(r >> (64 - bits)) - (std::int64_t{1} << (bits - 1)));
  }
  Vec vec(std::size_t n, int bits = 16) {
    Vec v(n);
    for (auto& x : v) x = next(bits);
    return v;
  }
};

int failures = 0;
void report(const char* name, const Vec& v, bool ok) {
  std::printf("%-24s %016llx %s\n", name, static_cast<unsigned long long>(q15ref::hash(v.data(), v.size())),
              ok ? "ok" : "MISMATCH");
  if (!ok) ++failures;
}

}  // namespace

int main() {
  Gen g{0x9e3779b97f4a7c15ull};
  const std::size_t len = 4096;
  const Vec x = g.vec(len), s = g.vec(len);

  {  // FIR, full-range taps and input (saturates)
    const Vec b = g.vec(33);
    Vec st(anc::dsp::FirQ15::state_size(b.size())), y(len);
    anc::dsp::FirQ15 f(b, st);
    f.process(x, y);
    report("fir33", y, y == q15ref::fir(b, x));
  }
  {  // decimator Δ = 3, δ = 2
    const Vec b = g.vec(13, 14);
    Vec st(anc::dsp::DecimatorQ15::state_size(b.size())), u(len);
    anc::dsp::DecimatorQ15 d(b, 3, 2, st);
    u.resize(d.process(x, u));
    report("decimate3_2", u, u == q15ref::decimate(b, 3, 2, x));
  }
  {  // two-rate filtered regressor, concatenated windows
    const anc::dsp::TwoRateShape sh{13, 5, 2, 1, 13, 7};
    const Vec dec = g.vec(13, 13), model = g.vec(7, 14);
    const auto ref = q15ref::two_rate(13, 5, 2, 1, dec, model, x, s);
    Vec storage(anc::dsp::TwoRateRegressorQ15::storage_size(sh)), got, want;
    anc::dsp::TwoRateRegressorQ15 r(sh, dec, model, storage);
    for (std::size_t n = 0; n < len; ++n) {
      r.step(x[n], s[n]);
      got.insert(got.end(), r.filtered_fast(), r.filtered_fast() + 13);
      got.insert(got.end(), r.filtered_slow(), r.filtered_slow() + 5);
      want.insert(want.end(), ref.ffast[n].begin(), ref.ffast[n].end());
      want.insert(want.end(), ref.fslow[n].begin(), ref.fslow[n].end());
    }
    report("two_rate", got, got == want);
  }
  {  // adapt steps, plain and normalized, with leakage and saturation
    Vec got, want;
    for (int t = 0; t < 500; ++t) {
      const int p = t % 8;
      const Vec w = g.vec(13), r = g.vec(13);
      const std::int16_t mu = static_cast<std::int16_t>(g.next(15) + 16384), e = g.next();
      const std::uint32_t gamma = static_cast<std::uint32_t>(g.next() + 32768) << 8;
      const bool nl = t % 2;
      const std::int64_t power = anc::dsp::energy_q15(r.data(), 13);
      const auto st = nl ? anc::dsp::nlms_step_q15(mu, e, power, 1000, anc::dsp::leak_q47(mu, gamma), p)
                         : anc::dsp::lms_step_q15(mu, e, anc::dsp::leak_q47(mu, gamma), p);
      Vec out(13);
      anc::dsp::lms_update_q15(out.data(), w.data(), r.data(), 13, st);
      got.insert(got.end(), out.begin(), out.end());
      const Vec ref = q15ref::lms_update(w, r, mu, e, gamma, q15ref::update_shift(nl, power, 1000, p));
      want.insert(want.end(), ref.begin(), ref.end());
    }
    report("lms_update", got, got == want);
  }
  {  // whole engine: ring of 5, Metropolis, FxDMLMS, exact Q15 parameters
    anc::EngineConfig c;
    c.mode = anc::Mode::anc_offline;
    c.nodes = 5;
    c.fast_taps = 16;
    c.slow_taps = 8;
    c.decimation = 2;
    c.mu_fast = c.mu_slow = 4096.0 / 32768.0;
    c.combination = anc::combination_matrix(anc::make_ring(5), anc::Combination::metropolis);
    for (std::int16_t v : g.vec(17, 13)) c.decimator_coeffs.push_back(v / 32768.0);
    std::vector<double> path;
    for (std::int16_t v : g.vec(8, 15)) path.push_back(v / 32768.0);
    c.secondary = {path};
    anc::EngineQ15 eng(c);
    const std::size_t frames = 2000;
    Vec xs(5 * frames), ds(5 * frames), e(5 * frames);
    for (auto& v : xs) v = g.next(13);
    for (std::size_t i = 0; i < ds.size(); ++i)
      ds[i] = static_cast<std::int16_t>((xs[i] / 2) + (i % frames ? xs[i - 1] / 4 : 0));
    anc::BlockIoQ15 io;
    io.frames = frames;
    io.x = {xs.data(), frames};
    io.d = {ds.data(), frames};
    io.e = {e.data(), frames};
    eng.process(io);
    Vec w;
    for (std::size_t k = 0; k < 5; ++k) {
      w.insert(w.end(), eng.fast_weights(k).begin(), eng.fast_weights(k).end());
      w.insert(w.end(), eng.slow_weights(k).begin(), eng.slow_weights(k).end());
    }
    report("engine_residual", e, true);
    report("engine_weights", w, true);
  }
  return failures == 0 ? 0 : 1;
}
