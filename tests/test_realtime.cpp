// SPDX-License-Identifier: Apache-2.0
// Issue test 9: Engine::process() allocates nothing. Global operator new and
// malloc/calloc/realloc are replaced by counting versions; the test asserts
// zero calls over 10⁴ blocks after warm-up, for float and double, the three
// modes and both optimized layouts (nodes in lanes, taps in lanes), with
// control messages, a node reset and telemetry flowing; and the networked
// node's block path (NodeEngine::process with its exchange in use, both
// synchronisation modes, blocks that span several combine steps; f32,
// f64 and Q15); and the coupled plant's four controllers; the coupled room
// of `anc plant` (anc::Room) and the matrix identifier of `anc identify`.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <string>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/network.hpp"
#include "anc/engine/node.hpp"
#include "anc/sim/path_identifier.hpp"
#include "anc/sim/room.hpp"
#include "engine_harness.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(std::size_t n) {
  note();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

using namespace anc;

namespace {

/// Runs `blocks` blocks of 64 frames of Gaussian x (x_channels) and d (nodes)
/// through the engine after a warm-up, with a step-size message every 100
/// blocks, a reset of node 3 half-way and the telemetry drained, and returns
/// the allocations counted meanwhile.
template <class T>
long allocations_while_running(Engine<T>& engine, std::size_t x_channels, std::size_t nodes, int blocks, double mu) {
  const std::size_t block = 64;
  Rng rng(1);
  const auto x = test::cast_vector<T>(test::gaussian_signal(rng, x_channels * block));
  const auto d = test::cast_vector<T>(test::gaussian_signal(rng, nodes * block));
  std::vector<T> e(nodes * block), y(nodes * block);
  BlockIo<T> io;
  io.frames = block;
  io.x = {x.data(), block};
  io.d = {d.data(), block};
  io.e = {e.data(), block};
  io.y = {y.data(), block};
  TelemetryRecord r;
  for (int i = 0; i < blocks / 100; ++i) engine.process(io);  // warm-up
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < blocks; ++i) {
    if (i % 100 == 0) (void)engine.control().try_push({ControlMessage::Kind::set_mu_fast, -1, mu});
    if (i == blocks / 2) (void)engine.control().try_push({ControlMessage::Kind::reset, 3, 0.0});
    engine.process(io);
    while (engine.telemetry().try_pop(r)) {
    }
  }
  g_counting = false;
  return g_allocations.load();
}

template <class T>
long allocations_during_process(Mode mode, EngineConfig::Layout layout = EngineConfig::Layout::node_lanes,
                                double output_limit = 1e6) {
  EngineConfig c;
  c.watchdog_output_limit = output_limit;
  c.layout = layout;
  c.mode = mode;
  c.nodes = 10;
  c.normalized = true;
  c.mu_fast = c.mu_slow = 0.1;
  c.combination = combination_matrix(make_ring(10), Combination::metropolis);
  if (mode != Mode::estimation) c.secondary = {{0.8, 0.3, 0.1, -0.05}};
  c.telemetry_capacity = 64;
  c.measure_time = true;
  Engine<T> engine(c);
  const std::string kernel = engine.kernel_name();
  EXPECT_EQ(kernel.rfind(layout == EngineConfig::Layout::tap_lanes ? "taps-" : "soa-", 0), 0u) << kernel;
  return allocations_while_running(engine, c.nodes, c.nodes, 10000, 0.1);
}

}  // namespace

TEST(Realtime, CountingAllocatorSeesAllocations) {
  // The hook works: a vector allocation is counted (so zero below means zero).
  g_allocations = 0;
  g_counting = true;
  auto* v = new std::vector<int>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(Realtime, ProcessNeverAllocatesFloat) {
  EXPECT_EQ(allocations_during_process<float>(Mode::anc_offline), 0);
  EXPECT_EQ(allocations_during_process<float>(Mode::estimation), 0);
  EXPECT_EQ(allocations_during_process<float>(Mode::anc_live), 0);
}

TEST(Realtime, ProcessNeverAllocatesDouble) { EXPECT_EQ(allocations_during_process<double>(Mode::anc_offline), 0); }

TEST(Realtime, TapLanesLayoutNeverAllocates) {
  for (Mode m : {Mode::anc_offline, Mode::estimation, Mode::anc_live}) {
    EXPECT_EQ(allocations_during_process<float>(m, EngineConfig::Layout::tap_lanes), 0);
    EXPECT_EQ(allocations_during_process<double>(m, EngineConfig::Layout::tap_lanes), 0);
  }
}

// An output limit the unit-variance signals exceed: the clamp of e and y
// and the watchdog trips on y run in every block.
TEST(Realtime, OutputLimitNeverAllocates) {
  EXPECT_EQ(allocations_during_process<float>(Mode::anc_offline, EngineConfig::Layout::node_lanes, 0.5), 0);
  EXPECT_EQ(allocations_during_process<float>(Mode::anc_live, EngineConfig::Layout::tap_lanes, 0.5), 0);
  EXPECT_EQ(allocations_during_process<double>(Mode::anc_offline, EngineConfig::Layout::node_lanes, 0.5), 0);
}

/// Online secondary-path modelling (reference path) and the plant's change,
/// in both refilter modes and both methods, with a node reset and a freeze.
template <class T>
long allocations_during_online_process(OnlineMethod method, OnlineModelConfig::Refilter refilter, Mode mode) {
  EngineConfig c;
  c.mode = mode;
  c.nodes = 4;
  c.normalized = true;
  c.mu_fast = c.mu_slow = 0.05;
  c.combination = combination_matrix(make_ring(4), Combination::metropolis);
  c.secondary = {{0.8, 0.3, 0.1, -0.05}};
  if (mode == Mode::anc_offline) {
    c.plant_change.at = 3000;
    c.plant_change.secondary = {{0.0, 0.0, 0.56, 0.21, 0.07}};
  }
  c.online.method = method;
  c.online.refilter = refilter;
  c.online.schedule = OnlineModelConfig::Schedule::residual;
  c.telemetry_capacity = 64;
  Engine<T> engine(c);
  EXPECT_STREQ(engine.kernel_name(), "reference");
  const std::size_t block = 64;
  Rng rng(2);
  const auto x = test::cast_vector<T>(test::gaussian_signal(rng, c.nodes * block));
  const auto d = test::cast_vector<T>(test::gaussian_signal(rng, c.nodes * block));
  std::vector<T> e(c.nodes * block), y(c.nodes * block);
  BlockIo<T> io;
  io.frames = block;
  io.x = {x.data(), block};
  io.d = {d.data(), block};
  io.e = {e.data(), block};
  io.y = {y.data(), block};
  TelemetryRecord r;
  for (int i = 0; i < 20; ++i) engine.process(io);  // warm-up
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 200; ++i) {
    if (i == 50) (void)engine.control().try_push({ControlMessage::Kind::reset, 1, 0.0});
    if (i == 80) (void)engine.control().try_push({ControlMessage::Kind::freeze, -1, 0.0});
    if (i == 90) (void)engine.control().try_push({ControlMessage::Kind::resume, -1, 0.0});
    engine.process(io);
    while (engine.telemetry().try_pop(r)) {
    }
  }
  g_counting = false;
  return g_allocations.load();
}

TEST(Realtime, OnlineModellingNeverAllocates) {
  using R = OnlineModelConfig::Refilter;
  for (const OnlineMethod m : {OnlineMethod::eriksson, OnlineMethod::akhtar})
    for (const R f : {R::recompute, R::transient}) {
      EXPECT_EQ(allocations_during_online_process<float>(m, f, Mode::anc_offline), 0);
      EXPECT_EQ(allocations_during_online_process<double>(m, f, Mode::anc_offline), 0);
      EXPECT_EQ(allocations_during_online_process<float>(m, f, Mode::anc_live), 0);
    }
}

// Ten nodes on a ring, and one node (the identity combination: in place).
TEST(Realtime, Q15ProcessWithOutputLimitNeverAllocates) {
  for (const std::size_t nodes : {std::size_t{10}, std::size_t{1}}) {
    EngineConfig c;
    c.nodes = nodes;
    c.mu_fast = c.mu_slow = 0.1;
    if (nodes > 1) c.combination = combination_matrix(make_ring(nodes), Combination::metropolis);
    c.secondary = {{0.8, 0.3, 0.1, -0.05}};
    c.telemetry_capacity = 64;
    c.watchdog_output_limit = 0.25;  // below full scale: the clamp runs
    EngineQ15 engine(c);
    const std::size_t block = 64;
    Rng rng(3);
    std::vector<std::int16_t> x(c.nodes * block), d(c.nodes * block), e(c.nodes * block), y(c.nodes * block);
    for (auto& v : x) v = static_cast<std::int16_t>(std::clamp(rng.gaussian() * 10000.0, -32768.0, 32767.0));
    for (auto& v : d) v = static_cast<std::int16_t>(std::clamp(rng.gaussian() * 10000.0, -32768.0, 32767.0));
    BlockIoQ15 io;
    io.frames = block;
    io.x = {x.data(), block};
    io.d = {d.data(), block};
    io.e = {e.data(), block};
    io.y = {y.data(), block};
    TelemetryRecord r;
    for (int i = 0; i < 100; ++i) engine.process(io);
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 2000; ++i) {
      engine.process(io);
      while (engine.telemetry().try_pop(r)) {
      }
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << nodes << " nodes";
    EXPECT_GT(engine.limited_samples(0), 0u) << nodes << " nodes";
  }
}

// The coupled plant in Q15 (fxdmlms and none; offline with the N² plant, and
// live with the model only), a node reset and telemetry flowing.
TEST(Realtime, Q15CoupledProcessNeverAllocates) {
  for (const Algorithm a : {Algorithm::fxdmlms, Algorithm::none})
    for (const Mode mode : {Mode::anc_offline, Mode::anc_live}) {
      EngineConfig c;
      c.mode = mode;
      c.nodes = 6;
      c.algorithm = a;
      c.mu_fast = c.mu_slow = 0.1;
      c.combination = combination_matrix(make_ring(6), Combination::metropolis);
      for (std::size_t lk = 0; lk < 36; ++lk) c.secondary_matrix.push_back({lk % 7 == 0 ? 0.8 : 0.1, 0.3, -0.05});
      if (mode == Mode::anc_live) std::swap(c.secondary_matrix, c.secondary_model_matrix);
      c.telemetry_capacity = 64;
      EngineQ15 engine(c);
      const std::size_t block = 64;
      Rng rng(4);
      std::vector<std::int16_t> x(block), d(c.nodes * block), e(c.nodes * block), y(c.nodes * block);
      for (auto& v : x) v = static_cast<std::int16_t>(std::clamp(rng.gaussian() * 8000.0, -32768.0, 32767.0));
      for (auto& v : d) v = static_cast<std::int16_t>(std::clamp(rng.gaussian() * 8000.0, -32768.0, 32767.0));
      BlockIoQ15 io;
      io.frames = block;
      io.x = {x.data(), block};
      io.d = {d.data(), block};
      io.e = {e.data(), block};
      io.y = {y.data(), block};
      TelemetryRecord r;
      for (int i = 0; i < 20; ++i) engine.process(io);
      g_allocations = 0;
      g_counting = true;
      for (int i = 0; i < 500; ++i) {
        if (i == 50) (void)engine.control().try_push({ControlMessage::Kind::reset, 1, 0.0});
        engine.process(io);
        while (engine.telemetry().try_pop(r)) {
        }
      }
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0) << to_string(a) << (mode == Mode::anc_live ? " live" : " offline");
    }
}

namespace {

/// The coupled plant (SPEC §12), N = 6 on a ring, every controller, with a
/// control message, a node reset and telemetry flowing; offline (the plant
/// simulated) and live (the model matrix only).
template <class T>
long allocations_during_coupled_process(Algorithm algorithm, Mode mode) {
  EngineConfig c;
  c.mode = mode;
  c.nodes = 6;
  c.normalized = true;
  c.mu_fast = c.mu_slow = 0.05;
  c.combine_every = 2;
  c.algorithm = algorithm;
  c.combination = combination_matrix(make_ring(6), Combination::metropolis);
  std::vector<std::vector<double>> m;
  for (std::size_t lk = 0; lk < 36; ++lk) m.push_back({0.5, 0.2 * static_cast<double>(lk % 5), -0.1, 0.05});
  if (mode == Mode::anc_offline) {
    c.secondary_matrix = m;
  } else {
    c.secondary_model_matrix = m;
  }
  c.telemetry_capacity = 64;
  Engine<T> engine(c);
  return allocations_while_running(engine, 1, c.nodes, 2000, 0.05);  // one shared reference
}

}  // namespace

TEST(Realtime, CoupledControllersNeverAllocate) {
  for (Algorithm a : {Algorithm::fxdmlms, Algorithm::adfxlms, Algorithm::multichannel, Algorithm::none}) {
    EXPECT_EQ(allocations_during_coupled_process<float>(a, Mode::anc_offline), 0) << to_string(a);
    EXPECT_EQ(allocations_during_coupled_process<double>(a, Mode::anc_offline), 0) << to_string(a);
    EXPECT_EQ(allocations_during_coupled_process<float>(a, Mode::anc_live), 0) << to_string(a);
  }
}

namespace {

/// Node 0 of a ring of 4 over 10⁴ blocks, its neighbours' estimates
/// delivered into its exchange between blocks (as a network thread does)
/// and its own taken out; only process() is counted.
template <class T>
long allocations_during_node_process(SyncMode sync, std::size_t block) {
  NodeConfig nc;
  nc.network.nodes = 4;
  nc.network.combine_every = 2;
  nc.network.combination = combination_matrix(make_ring(4), Combination::metropolis);
  nc.network.secondary = {{0.8, 0.3, 0.1, -0.05}};
  nc.sync = sync;
  nc.max_staleness = 2;
  NodeEngine<T> node(nc);
  Rng rng(2);
  const auto x = test::cast_vector<T>(test::gaussian_signal(rng, block));
  const auto d = test::cast_vector<T>(test::gaussian_signal(rng, block));
  std::vector<T> e(block), y(block);
  BlockIo<T> io;
  io.x = {x.data(), block};
  io.d = {d.data(), block};
  io.e = {e.data(), block};
  io.y = {y.data(), block};
  long counted = 0;
  for (int i = 0; i < 10100; ++i) {
    io.frames = std::min(block, node.frames_to_combine());
    if (i >= 100) g_counting = true;
    if (i == 100) g_allocations = 0;
    node.process(io);
    g_counting = false;
    EstimateMsg m;
    while (node.exchange().next_outgoing(m)) node.exchange().release_outgoing(m.slot);
    for (std::uint32_t l : node.in_neighbours()) {
      std::uint32_t slot = 0;
      if (T* v = node.exchange().acquire_incoming(slot)) {
        for (std::size_t j = 0; j < node.exchange().values(); ++j) v[j] = T(0.01);
        node.exchange().deliver({slot, l, node.published() ? node.published() - 1 : 0});
      }
    }
  }
  counted = g_allocations.load();
  EXPECT_EQ(node.stats().missing, 0u);  // every combine had its neighbours
  return counted;
}

}  // namespace

TEST(Realtime, NodeProcessNeverAllocates) {
  EXPECT_EQ(allocations_during_node_process<float>(SyncMode::lockstep, 64), 0);
  EXPECT_EQ(allocations_during_node_process<double>(SyncMode::lockstep, 64), 0);
  EXPECT_EQ(allocations_during_node_process<float>(SyncMode::latest, 64), 0);
  EXPECT_EQ(allocations_during_node_process<std::int16_t>(SyncMode::lockstep, 64), 0);  // Q15 (EngineQ15)
  EXPECT_EQ(allocations_during_node_process<std::int16_t>(SyncMode::latest, 64), 0);
}

/// The coupled room (N² paths, one source) and the N × N identifier, each
/// over 10⁴ blocks of 64 after warm-up, feeding each other.
TEST(Realtime, CoupledRoomAndMatrixIdentifierNeverAllocate) {
  const std::size_t n = 4, block = 64;
  RoomConfig rc;
  rc.nodes = n;
  rc.primary = {{0.5, 0.2}};
  for (std::size_t lk = 0; lk < n * n; ++lk) rc.secondary_matrix.push_back({0.0, lk % (n + 1) == 0 ? 0.8 : 0.1, 0.05});
  Room room(rc);
  PathIdentifierConfig pc{n, 32, 0.05, 0.3, 0.03, 1, UINT64_MAX};
  pc.matrix = true;
  PathIdentifier id(pc);
  std::vector<std::vector<float>> x(n, std::vector<float>(block)), e = x, y = x;
  std::vector<const float*> yc(n), ec(n);
  std::vector<float*> xp(n), ep(n), yp(n);
  for (std::size_t k = 0; k < n; ++k) {
    xp[k] = x[k].data();
    ep[k] = e[k].data();
    yp[k] = y[k].data();
    yc[k] = y[k].data();
    ec[k] = e[k].data();
  }
  for (int i = 0; i < 10100; ++i) {
    if (i >= 100) g_counting = true;
    if (i == 100) g_allocations = 0;
    RoomBlock b;
    room.process(yc, xp, ep, block, b);
    id.process(ec, yp, block);
    g_counting = false;
  }
  EXPECT_GT(id.active_samples(), 0u);
  EXPECT_EQ(g_allocations.load(), 0);
}
