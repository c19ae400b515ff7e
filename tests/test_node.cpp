// SPDX-License-Identifier: Apache-2.0
// The networked node (NodeEngine, SPEC §13) against the single-process
// engine's reference path, with the network played in process: after every
// block each node's published estimates are moved, as a transport's
// network thread moves them, into its out-neighbours' exchanges.
//
// - lockstep equals the single-process engine bit for bit (the same
//   combination weights summed in the same order, no FP contraction), for
//   DMLMS and FxDMLMS, combine_every 1 and 3, the slow-rate schedule with a
//   phase, and for blocks that the caller sizes to the combine steps;
// - a neighbour lost at step s (mark_lost) equals network.drop_link
//   [k, l, s] in the single-process engine;
// - latest: a neighbour whose estimates always arrive one step late is,
//   with max_staleness 0, never used (the same as dropping the link from
//   step 0), and with max_staleness 1 is used every step;
// - a block spanning several combine steps is split at them;
// - latest with blocks of 64 frames at combine_every 1 (64 steps a block,
//   published before anything is sent, a neighbour's arriving together):
//   with pools of exchange_slots() no estimate is lost to a full pool and
//   every combine after the first block uses every neighbour's newest one,
//   which the pools of one step per slot would not;
// - Q15 (NodeEngine<int16_t> on EngineQ15): lockstep equals the
//   single-process EngineQ15 bit for bit (DMLMS and FxDMLMS, combine_every
//   1 and 3, slow rate), and a node that hears no neighbour has them all
//   reassigned to c_kk = 2^15 exactly: it equals a one-node EngineQ15;
//   a lost Q15 neighbour equals EngineQ15 with network.drop_link.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"
#include "anc/engine/node.hpp"
#include "engine_harness.hpp"

using namespace anc;

namespace {

struct NetCase {
  Mode mode = Mode::anc_offline;
  std::size_t nodes = 6;
  std::size_t combine_every = 1;
  Update update = Update::every_sample;
  std::size_t phase = 0;
  std::size_t frames = 1200;
};

EngineConfig network_config(const NetCase& s) {
  EngineConfig c;
  c.mode = s.mode;
  c.nodes = s.nodes;
  c.fast_taps = 6;
  c.slow_taps = 3;
  c.decimation = 2;
  c.phase = s.phase;
  c.update = s.update;
  c.combine_every = s.combine_every;
  c.mu_fast = c.mu_slow = 0.02;
  c.combination = combination_matrix(make_geometric(s.nodes, 0.6, 3), Combination::metropolis);
  Rng rng(11, 1);
  if (s.mode != Mode::estimation)
    for (std::size_t k = 0; k < s.nodes; ++k) c.secondary.push_back({1.0, 0.3 * rng.gaussian(), 0.1 * rng.gaussian()});
  c.reference = true;
  return c;
}

template <class T>
struct Signals {
  std::vector<T> x, d;
};

template <class T>
Signals<T> signals(const NetCase& s) {
  Rng rng(5, 2);
  Signals<T> sig;
  sig.x = test::cast_vector<T>(test::gaussian_signal(rng, s.nodes * s.frames));
  sig.d = test::cast_vector<T>(test::gaussian_signal(rng, s.nodes * s.frames, 0.7));
  return sig;
}

/// Delivers what node `from` published into its out-neighbours' exchanges.
template <class T>
void deliver_one(NodeEngine<T>& from, NodeEngine<T>& to, const EstimateMsg& msg) {
  std::uint32_t slot = 0;
  T* dst = to.exchange().acquire_incoming(slot);
  ASSERT_NE(dst, nullptr);
  std::copy_n(from.exchange().outgoing_values(msg.slot), from.exchange().values(), dst);
  to.exchange().deliver({slot, msg.sender, msg.step});
}

/// The in-process network: N nodes, planar signals, blocks sized to end at
/// combine steps (at most `block` frames). `late` (a node index or −1)
/// delivers that node's estimates one round late; `dies`/`death_step`:
/// that node publishes nothing from death_step on and its neighbours mark
/// it lost when it is missing.
template <class T>
struct Cluster {
  std::vector<std::unique_ptr<NodeEngine<T>>> nodes;
  std::vector<T> e;
  int late = -1;
  int dies = -1;
  std::uint64_t death_step = 0;
  std::deque<std::pair<EstimateMsg, std::size_t>> delayed;  // (message, round)

  Cluster(const EngineConfig& net, SyncMode sync, std::size_t staleness) {
    for (std::uint32_t k = 0; k < net.nodes; ++k) {
      NodeConfig nc;
      nc.network = net;
      nc.node = k;
      nc.sync = sync;
      nc.max_staleness = staleness;
      nodes.push_back(std::make_unique<NodeEngine<T>>(nc));
    }
  }

  void route(std::size_t round) {
    // The late node's messages of the previous round first, then this round's.
    while (!delayed.empty() && delayed.front().second < round) {
      const EstimateMsg m = delayed.front().first;
      for (std::uint32_t l : nodes[m.sender]->out_neighbours()) deliver_one(*nodes[m.sender], *nodes[l], m);
      nodes[m.sender]->exchange().release_outgoing(m.slot);
      delayed.pop_front();
    }
    for (auto& node : nodes) {
      EstimateMsg m;
      while (node->exchange().next_outgoing(m)) {
        if (static_cast<int>(m.sender) == dies && m.step >= death_step) {
          node->exchange().release_outgoing(m.slot);
          continue;
        }
        if (static_cast<int>(m.sender) == late) {
          delayed.emplace_back(m, round);
          continue;
        }
        for (std::uint32_t l : node->out_neighbours()) deliver_one(*node, *nodes[l], m);
        node->exchange().release_outgoing(m.slot);
      }
    }
  }

  void run(const Signals<T>& sig, std::size_t frames, std::size_t block) {
    const std::size_t n = nodes.size();
    e.assign(n * frames, T{});
    std::size_t t = 0, round = 0;
    while (t < frames) {
      const std::size_t len = std::min({block, frames - t, nodes[0]->frames_to_combine()});
      for (std::size_t k = 0; k < n; ++k) {
        BlockIo<T> io;
        io.frames = len;
        io.x = {sig.x.data() + k * frames + t, frames};
        io.d = {sig.d.data() + k * frames + t, frames};
        io.e = {e.data() + k * frames + t, frames};
        nodes[k]->process(io);
      }
      route(round++);
      for (auto& node : nodes) {  // the lockstep wait: everything needed is here, or the node is lost
        node->collect();
        if (!node->combine_pending()) continue;
        const std::uint64_t step = node->published() - 1;
        const auto in = node->in_neighbours();
        for (std::size_t i = 0; i < in.size(); ++i)
          if (static_cast<int>(in[i]) == dies && step >= death_step && !node->holds(i, step)) node->mark_lost(i);
      }
      t += len;
    }
  }
};

template <class T>
std::vector<T> single_process(const EngineConfig& c, const Signals<T>& sig, std::size_t frames) {
  Engine<T> engine(c);
  return test::run_blocks(engine, sig.x, sig.d, frames, 37).e;
}

template <class T>
void expect_same(const std::vector<T>& a, const std::vector<T>& b, std::size_t nodes, std::size_t frames,
                 int skip_node = -1) {
  for (std::size_t k = 0; k < nodes; ++k) {
    if (static_cast<int>(k) == skip_node) continue;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < frames; ++i) differ += a[k * frames + i] != b[k * frames + i];
    EXPECT_EQ(differ, 0u) << "node " << k;
  }
}

template <class T>
void lockstep_equals_single_process(const NetCase& s, std::size_t block) {
  const EngineConfig c = network_config(s);
  const Signals<T> sig = signals<T>(s);
  Cluster<T> cluster(c, SyncMode::lockstep, 0);
  cluster.run(sig, s.frames, block);
  expect_same(cluster.e, single_process(c, sig, s.frames), s.nodes, s.frames);
  for (auto& node : cluster.nodes) {
    EXPECT_EQ(node->stats().missing, 0u);
    EXPECT_GT(node->stats().used, 0u);  // the neighbours' estimates were combined
  }
}

/// The Q15 case: secondary paths within [−1, 1), signals at about −14 dBFS.
EngineConfig network_config_q15(const NetCase& s) {
  EngineConfig c = network_config(s);
  for (auto& row : c.secondary)
    for (double& v : row) v *= 0.5;
  c.reference = false;
  return c;
}

Signals<std::int16_t> signals_q15(const NetCase& s) {
  Rng rng(5, 2);
  Signals<std::int16_t> sig;
  auto q = [](const std::vector<double>& v) {
    std::vector<std::int16_t> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      out[i] = static_cast<std::int16_t>(std::lround(std::clamp(v[i], -1.0, 0.99) * 32767.0));
    return out;
  };
  sig.x = q(test::gaussian_signal(rng, s.nodes * s.frames, 0.2));
  sig.d = q(test::gaussian_signal(rng, s.nodes * s.frames, 0.14));
  return sig;
}

/// EngineQ15 over planar Q15 signals in blocks of 37 frames.
std::vector<std::int16_t> single_process_q15(const EngineConfig& c, const Signals<std::int16_t>& sig,
                                             std::size_t frames) {
  EngineQ15 engine(c);
  const std::size_t n = c.nodes;
  std::vector<std::int16_t> e(n * frames);
  for (std::size_t t = 0; t < frames; t += 37) {
    BlockIoQ15 io;
    io.frames = std::min<std::size_t>(37, frames - t);
    io.x = {sig.x.data() + t, frames};
    io.d = {sig.d.data() + t, frames};
    io.e = {e.data() + t, frames};
    engine.process(io);
  }
  return e;
}

void lockstep_equals_single_process_q15(const NetCase& s) {
  const EngineConfig c = network_config_q15(s);
  const Signals<std::int16_t> sig = signals_q15(s);
  Cluster<std::int16_t> cluster(c, SyncMode::lockstep, 0);
  cluster.run(sig, s.frames, 64);
  const std::vector<std::int16_t> ref = single_process_q15(c, sig, s.frames);
  expect_same(cluster.e, ref, s.nodes, s.frames);
  std::size_t nonzero = 0;
  for (const std::int16_t v : ref) nonzero += v != 0;
  EXPECT_GT(nonzero, ref.size() / 2);  // the residual is not trivially zero
  for (auto& node : cluster.nodes) {
    EXPECT_EQ(node->stats().missing, 0u);
    EXPECT_GT(node->stats().used, 0u);
  }
}

}  // namespace

TEST(NodeEngine, LockstepEqualsSingleProcessF64) {
  for (std::size_t every : {1, 3}) {
    NetCase s;
    s.combine_every = every;
    lockstep_equals_single_process<double>(s, 64);
  }
  NetCase est;
  est.mode = Mode::estimation;
  lockstep_equals_single_process<double>(est, 64);
  NetCase slow;
  slow.update = Update::slow_rate;
  slow.phase = 1;
  slow.combine_every = 2;
  lockstep_equals_single_process<double>(slow, 64);
}

TEST(NodeEngine, LockstepEqualsSingleProcessF32) {
  NetCase s;
  s.combine_every = 4;
  lockstep_equals_single_process<float>(s, 64);
  NetCase est;
  est.mode = Mode::estimation;
  lockstep_equals_single_process<float>(est, 64);
}

TEST(NodeEngine, FramesToCombineFollowsTheSchedule) {
  // every_sample, K = 3: a combine every 3 frames; slow_rate Δ = 2, δ = 1,
  // K = 2: adaptations at frames 1, 3, 5, ... and combines at 3, 7, ...
  NetCase s;
  s.combine_every = 3;
  NodeConfig nc;
  nc.network = network_config(s);
  NodeEngine<double> a(nc);
  EXPECT_EQ(a.frames_to_combine(), 3u);
  s.update = Update::slow_rate;
  s.phase = 1;
  s.combine_every = 2;
  nc.network = network_config(s);
  NodeEngine<double> b(nc);
  EXPECT_EQ(b.frames_to_combine(), 4u);  // frames 0..3: adaptations at 1 and 3
  std::vector<double> zeros(4, 0.0), out(4);
  BlockIo<double> io;
  io.frames = 4;
  io.x = {zeros.data(), 4};
  io.d = {zeros.data(), 4};
  io.e = {out.data(), 4};
  b.process(io);
  EXPECT_EQ(b.published(), 1u);
  EXPECT_EQ(b.frames_to_combine(), 4u);  // adaptations at 5 and 7
}

TEST(NodeEngine, LostNeighbourEqualsDroppedLink) {
  NetCase s;
  s.combine_every = 2;
  EngineConfig c = network_config(s);
  const Signals<double> sig = signals<double>(s);
  const std::uint32_t dead = 2;
  const std::uint64_t step = 150;
  Cluster<double> cluster(c, SyncMode::lockstep, 0);
  cluster.dies = dead;
  cluster.death_step = step;
  cluster.run(sig, s.frames, 64);
  std::size_t losses = 0;
  for (std::uint32_t k = 0; k < s.nodes; ++k)
    if (k != dead && c.combination(dead, k) != 0.0) {
      c.drop_links.push_back({k, dead, step});
      EXPECT_EQ(cluster.nodes[k]->stats().lost, 1u);
      ++losses;
    }
  ASSERT_GT(losses, 0u);
  expect_same(cluster.e, single_process(c, sig, s.frames), s.nodes, s.frames, dead);
  // Without the drop the survivors' residuals differ: the loss is visible.
  EngineConfig intact = network_config(s);
  const std::vector<double> full = single_process(intact, sig, s.frames);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < cluster.e.size(); ++i) differ += cluster.e[i] != full[i];
  EXPECT_GT(differ, 0u);
}

TEST(NodeEngine, LatestUsesEstimatesNoOlderThanMaxStaleness) {
  NetCase s;
  EngineConfig c = network_config(s);
  const Signals<double> sig = signals<double>(s);
  const std::uint32_t slowpoke = 1;
  // max_staleness 0: the one-step-late estimates are never used, as if the
  // links from node 1 were dropped at step 0.
  Cluster<double> strict(c, SyncMode::latest, 0);
  strict.late = slowpoke;
  strict.run(sig, s.frames, 64);
  EngineConfig dropped = c;
  for (std::uint32_t k = 0; k < s.nodes; ++k)
    if (k != slowpoke && c.combination(slowpoke, k) != 0.0) {
      dropped.drop_links.push_back({k, slowpoke, 0});
      EXPECT_GT(strict.nodes[k]->stats().missing, 0u);
    }
  ASSERT_FALSE(dropped.drop_links.empty());
  expect_same(strict.e, single_process(dropped, sig, s.frames), s.nodes, s.frames);
  // max_staleness 1: used at every step but the first.
  Cluster<double> lenient(c, SyncMode::latest, 1);
  lenient.late = slowpoke;
  lenient.run(sig, s.frames, 64);
  for (std::uint32_t k = 0; k < s.nodes; ++k)
    if (k != slowpoke && c.combination(slowpoke, k) != 0.0) {
      EXPECT_LE(lenient.nodes[k]->stats().missing, 1u);
    }
  for (double v : lenient.e) ASSERT_TRUE(std::isfinite(v));
}

TEST(NodeEngine, LatestSplitsBlocksAtCombineSteps) {
  // latest with every estimate in time is the single-process engine as well,
  // here with blocks of 64 frames that span 64 combine steps each: the node
  // combines at every step from what it holds. The in-process network
  // delivers only between blocks, so the neighbours are missing inside a
  // block: equal to the single process only at block length 1.
  NetCase s;
  s.frames = 300;
  const EngineConfig c = network_config(s);
  const Signals<double> sig = signals<double>(s);
  Cluster<double> cluster(c, SyncMode::latest, 0);
  cluster.run(sig, s.frames, 1);
  expect_same(cluster.e, single_process(c, sig, s.frames), s.nodes, s.frames);
  // One node alone, blocks of 64 frames, no neighbour ever heard: node 0
  // with every incoming link dropped from step 0.
  NodeConfig nc;
  nc.network = c;
  nc.sync = SyncMode::latest;
  NodeEngine<double> alone(nc);
  std::vector<double> e0(s.frames);
  for (std::size_t t = 0; t < s.frames; t += 64) {
    BlockIo<double> io;
    io.frames = std::min<std::size_t>(64, s.frames - t);
    io.x = {sig.x.data() + t, s.frames};
    io.d = {sig.d.data() + t, s.frames};
    io.e = {e0.data() + t, s.frames};
    alone.process(io);
  }
  EXPECT_EQ(alone.published(), s.frames);  // combine_every 1: a step per frame
  EngineConfig dropped = c;
  for (std::uint32_t l : alone.in_neighbours()) dropped.drop_links.push_back({0, l, 0});
  const std::vector<double> ref = single_process(dropped, sig, s.frames);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < s.frames; ++i) differ += e0[i] != ref[i];
  EXPECT_EQ(differ, 0u);
}

namespace {

/// Latest, blocks of `block` frames processed whole (combine_every 1: a
/// step per frame), every estimate a node published in a block delivered
/// after it, as a network thread that runs between blocks delivers them.
/// Pools: exchange_slots() when `sized`, else 8 slots (per neighbour in).
struct WholeBlocks {
  std::size_t out_full = 0, in_full = 0, dropped = 0, missing = 0, used = 0;
};

WholeBlocks run_whole_blocks(bool sized, std::size_t block, std::size_t staleness) {
  NetCase s;
  s.frames = 20 * block;
  const EngineConfig c = network_config(s);
  const Signals<double> sig = signals<double>(s);
  std::vector<std::unique_ptr<NodeEngine<double>>> nodes;
  for (std::uint32_t k = 0; k < s.nodes; ++k) {
    NodeConfig nc;
    nc.network = c;
    nc.node = k;
    nc.sync = SyncMode::latest;
    nc.max_staleness = staleness;
    if (sized) nc.out_slots = nc.in_slots_per_neighbour = exchange_slots(c, block, 0);
    nodes.push_back(std::make_unique<NodeEngine<double>>(nc));
  }
  WholeBlocks r;
  std::vector<double> e(s.nodes * s.frames);
  for (std::size_t t = 0; t < s.frames; t += block) {
    for (std::size_t k = 0; k < s.nodes; ++k) {
      BlockIo<double> io;
      io.frames = block;
      io.x = {sig.x.data() + k * s.frames + t, s.frames};
      io.d = {sig.d.data() + k * s.frames + t, s.frames};
      io.e = {e.data() + k * s.frames + t, s.frames};
      nodes[k]->process(io);
    }
    for (auto& node : nodes) {
      EstimateMsg m;
      while (node->exchange().next_outgoing(m)) {
        for (std::uint32_t l : node->out_neighbours()) {
          std::uint32_t slot = 0;
          double* dst = nodes[l]->exchange().acquire_incoming(slot);
          if (!dst) {
            ++r.dropped;
            continue;
          }
          std::copy_n(node->exchange().outgoing_values(m.slot), node->exchange().values(), dst);
          nodes[l]->exchange().deliver({slot, m.sender, m.step});
        }
        node->exchange().release_outgoing(m.slot);
      }
    }
  }
  for (auto& node : nodes) {
    r.out_full += node->exchange().out_full.load();
    r.in_full += node->exchange().in_full.load();
    r.missing += node->stats().missing;
    r.used += node->stats().used;
  }
  for (double v : e) EXPECT_TRUE(std::isfinite(v));
  return r;
}

}  // namespace

TEST(NodeEngine, LatestPoolsHoldAWholeBlockOfSteps) {
  const std::size_t block = 64;
  NetCase s;
  const EngineConfig c = network_config(s);
  EXPECT_EQ(combine_steps_per_block(c, block), block + 1);
  EngineConfig slow = c;
  slow.update = Update::slow_rate;
  slow.combine_every = 4;
  EXPECT_EQ(combine_steps_per_block(slow, block), block / 8 + 1);
  std::size_t in_links = 0;  // Σ_k |in-neighbours of k|
  {
    NodeConfig nc;
    nc.network = c;
    for (std::uint32_t k = 0; k < s.nodes; ++k) {
      nc.node = k;
      in_links += NodeEngine<double>(nc).in_neighbours().size();
    }
  }
  ASSERT_GT(in_links, 0u);
  // Sized: nothing lost; a combine of the first block's steps 0..62 has
  // nothing yet (step 63's combine runs at the next block with step 63
  // itself), every later one the neighbour's newest, at most 64 steps old.
  const WholeBlocks sized = run_whole_blocks(true, block, block);
  EXPECT_EQ(sized.out_full, 0u);
  EXPECT_EQ(sized.in_full, 0u);
  EXPECT_EQ(sized.dropped, 0u);
  EXPECT_EQ(sized.missing, (block - 1) * in_links);
  EXPECT_GT(sized.used, 0u);
  // Eight slots: a block publishes its first 8 steps only, and the newest
  // estimate a neighbour holds is 56 steps older than it could be.
  const WholeBlocks small = run_whole_blocks(false, block, block);
  EXPECT_GT(small.out_full, 0u);
  EXPECT_GT(small.missing, 10 * sized.missing);
}

TEST(NodeEngine, LockstepEqualsSingleProcessQ15) {
  for (std::size_t every : {1, 3}) {
    NetCase s;
    s.combine_every = every;
    lockstep_equals_single_process_q15(s);
  }
  NetCase est;
  est.mode = Mode::estimation;
  lockstep_equals_single_process_q15(est);
  NetCase slow;
  slow.update = Update::slow_rate;
  slow.phase = 1;
  slow.combine_every = 2;
  lockstep_equals_single_process_q15(slow);
  // Without the exchange (each node alone) the residuals differ: the test
  // above sees the combine.
  NetCase s;
  const EngineConfig c = network_config_q15(s);
  const Signals<std::int16_t> sig = signals_q15(s);
  EngineConfig alone = c;
  alone.combination = {};
  const std::vector<std::int16_t> a = single_process_q15(alone, sig, s.frames);
  const std::vector<std::int16_t> b = single_process_q15(c, sig, s.frames);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  EXPECT_GT(differ, 0u);
}

TEST(NodeEngine, Q15LostNeighbourEqualsDroppedLink) {
  // EngineQ15 with network.drop_link moves the integer weight c_lk to c_kk
  // at that combine, as the Q15 node does for a lost neighbour: bit for bit.
  NetCase s;
  s.combine_every = 2;
  EngineConfig c = network_config_q15(s);
  const Signals<std::int16_t> sig = signals_q15(s);
  const std::uint32_t dead = 2;
  const std::uint64_t step = 150;
  Cluster<std::int16_t> cluster(c, SyncMode::lockstep, 0);
  cluster.dies = dead;
  cluster.death_step = step;
  cluster.run(sig, s.frames, 64);
  std::size_t losses = 0;
  for (std::uint32_t k = 0; k < s.nodes; ++k)
    if (k != dead && c.combination(dead, k) != 0.0) {
      c.drop_links.push_back({k, dead, step});
      EXPECT_EQ(cluster.nodes[k]->stats().lost, 1u);
      ++losses;
    }
  ASSERT_GT(losses, 0u);
  expect_same(cluster.e, single_process_q15(c, sig, s.frames), s.nodes, s.frames, dead);
  const std::vector<std::int16_t> full = single_process_q15(network_config_q15(s), sig, s.frames);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < cluster.e.size(); ++i) differ += cluster.e[i] != full[i];
  EXPECT_GT(differ, 0u);  // the loss is visible
  // Every link of node 0 dropped at step 0: c_00 = 2^15, a one-node EngineQ15.
  EngineConfig all = network_config_q15(s);
  for (std::uint32_t l = 1; l < s.nodes; ++l)
    if (all.combination(l, 0) != 0.0) all.drop_links.push_back({0, l, 0});
  const std::vector<std::int16_t> dropped = single_process_q15(all, sig, s.frames);
  EngineConfig one = node_engine_config(all, 0);
  Signals<std::int16_t> sig0;
  sig0.x.assign(sig.x.begin(), sig.x.begin() + static_cast<std::ptrdiff_t>(s.frames));
  sig0.d.assign(sig.d.begin(), sig.d.begin() + static_cast<std::ptrdiff_t>(s.frames));
  const std::vector<std::int16_t> alone = single_process_q15(one, sig0, s.frames);
  std::size_t differ0 = 0;
  for (std::size_t i = 0; i < s.frames; ++i) differ0 += dropped[i] != alone[i];
  EXPECT_EQ(differ0, 0u);
}

TEST(NodeEngine, Q15NodeThatHearsNobodyKeepsItsWholeWeight) {
  // Every in-neighbour missing at every step: their Q15 weights move to c_kk
  // (integers, the column stays at exactly 2^15), so c_kk = 2^15 = 1.0 and
  // node 0 equals a one-node EngineQ15 on its own channels.
  NetCase s;
  s.frames = 600;
  const EngineConfig c = network_config_q15(s);
  const Signals<std::int16_t> sig = signals_q15(s);
  NodeConfig nc;
  nc.network = c;
  nc.sync = SyncMode::latest;
  NodeEngine<std::int16_t> node(nc);
  ASSERT_FALSE(node.in_neighbours().empty());
  std::vector<std::int16_t> e0(s.frames);
  for (std::size_t t = 0; t < s.frames; t += 64) {
    BlockIoQ15 io;
    io.frames = std::min<std::size_t>(64, s.frames - t);
    io.x = {sig.x.data() + t, s.frames};
    io.d = {sig.d.data() + t, s.frames};
    io.e = {e0.data() + t, s.frames};
    node.process(io);
  }
  EngineQ15 one(node_engine_config(c, 0));
  std::vector<std::int16_t> ref(s.frames);
  BlockIoQ15 io;
  io.frames = s.frames;
  io.x = {sig.x.data(), s.frames};
  io.d = {sig.d.data(), s.frames};
  io.e = {ref.data(), s.frames};
  one.process(io);
  EXPECT_EQ(e0, ref);
  EXPECT_GT(node.stats().missing, 0u);
}
