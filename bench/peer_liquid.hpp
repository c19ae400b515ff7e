// SPDX-License-Identifier: Apache-2.0
// The peer row: the same FxDMLMS network composed the way an engineer would
// without this project, from liquid-dsp (Debian libliquid-dev) objects —
// firdecim_rrrf for the decimator, firfilt_rrrf for the secondary-path model
// filters (x′ and f) and for the simulated plant, dotprod_rrrf for y — and
// plain loops for the histories, the update and the combine. One node after
// the other, sample by sample. Used only to time it against the engine.
#pragma once

#include <cstddef>
#include <memory>

#include "anc/engine/engine.hpp"

namespace anc::bench {

class LiquidNetwork {
 public:
  explicit LiquidNetwork(const EngineConfig& c);
  ~LiquidNetwork();
  LiquidNetwork(const LiquidNetwork&) = delete;
  LiquidNetwork& operator=(const LiquidNetwork&) = delete;
  void process(const BlockIo<float>& io) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> p_;
};

}  // namespace anc::bench
