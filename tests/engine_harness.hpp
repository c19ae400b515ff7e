// SPDX-License-Identifier: Apache-2.0
// Helpers shared by the engine tests: run an engine over whole planar signals
// in blocks, and draw reproducible test signals.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine.hpp"

namespace anc::test {

template <class T>
struct RunResult {
  std::vector<T> e, y;  // planar, node k at [k·frames, (k+1)·frames)
};

/// Runs `engine` over planar x, d (and slow sources) split into blocks of
/// `block` frames (the last one shorter).
template <class T>
RunResult<T> run_blocks(Engine<T>& engine, const std::vector<T>& x, const std::vector<T>& d, std::size_t frames,
                        std::size_t block, const std::vector<T>* slow = nullptr) {
  const std::size_t n = engine.config().nodes;
  RunResult<T> r;
  r.e.assign(n * frames, T{});
  r.y.assign(n * frames, T{});
  for (std::size_t t = 0; t < frames; t += block) {
    BlockIo<T> io;
    io.frames = std::min(block, frames - t);
    io.x = {x.data() + t, frames};
    io.d = {d.data() + t, frames};
    if (slow) io.slow = {slow->data() + t, frames};
    io.e = {r.e.data() + t, frames};
    io.y = {r.y.data() + t, frames};
    engine.process(io);
  }
  return r;
}

inline std::vector<double> gaussian_signal(Rng& rng, std::size_t count, double sd = 1.0) {
  std::vector<double> v(count);
  for (double& s : v) s = sd * rng.gaussian();
  return v;
}

template <class T>
std::vector<T> cast_vector(const std::vector<double>& v) {
  return std::vector<T>(v.begin(), v.end());
}

}  // namespace anc::test
