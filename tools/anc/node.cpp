// SPDX-License-Identifier: Apache-2.0
// `anc node`: one node of a networked run (SPEC §13), offline.
//   anc node --config C.toml --node K IN.wav OUT.wav [--anti-noise Y.wav] [--stats S.json]
//            [--weights W.csv [--weights-every S]]
// Node K (0-based) takes its own channels of the shared recording (x_K and
// d_K, or x_K alone with paths.primary), runs its NodeEngine (f32, f64 or
// Q15, as filter.kernel says) and exchanges its estimates with its
// neighbours over [transport] (ZeroMQ), and writes its residual e_K (mono)
// and, with --anti-noise, y_K. --stats writes the node's powers and
// transport counters as JSON (anc cluster reads it). --weights writes its
// weights [w_K; h_K] (real units) after the last frame and, with
// --weights-every S, after every S-th combine step, as CSV.
// Exit status: 0 success, 1 bad input or a transport error, 4 the node
// stopped at transport.fault_exit_at_step (fault injection: its outputs
// hold what it produced until then).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "anc/dsp/fir.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/engine/node.hpp"
#include "anc/io/config.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/net/transport.hpp"
#include "commands.hpp"
#include "node_common.hpp"

namespace anc::cli {
namespace {

struct NodeOptions {
  std::string config, input, output, anti_noise, stats, weights;
  std::uint32_t node = 0;
  std::uint64_t weights_every = 0;
  std::int64_t start_at_ns = 0;  // transport.pace: the audio clock's frame 0 (steady clock), 0 = after start-up
};

/// Node k's current weights in real units (Q15: times weight_lsb()).
template <class T>
WeightLog::Row weights_row(NodeEngine<T>& node, std::uint64_t frames) {
  WeightLog::Row r;
  r.step = node.published();
  r.frame = frames;
  double lsb = 1.0;
  if constexpr (std::is_same_v<T, std::int16_t>) lsb = node.engine().weight_lsb();
  for (const T v : node.engine().fast_weights(0)) r.values.push_back(static_cast<double>(v) * lsb);
  for (const T v : node.engine().slow_weights(0)) r.values.push_back(static_cast<double>(v) * lsb);
  return r;
}

template <class T>
int run_node_as(const NodeOptions& o, const io::RunConfig& rc, const std::string& text) {
  const std::size_t n = rc.engine.nodes, k = o.node;
  io::SoundReader in(o.input);
  if (in.channels() != rc.input_channels())
    throw std::runtime_error(o.input + ": " + std::to_string(in.channels()) + " channels, the configuration needs " +
                             std::to_string(rc.input_channels()));
  if (rc.sample_rate && static_cast<double>(in.sample_rate()) != *rc.sample_rate)
    throw std::runtime_error(o.input + ": sample rate " + std::to_string(in.sample_rate()) +
                             " differs from audio.sample_rate");
  NodeConfig nc;
  nc.network = rc.engine;
  nc.node = o.node;
  nc.sync = rc.transport.sync == "latest" ? SyncMode::latest : SyncMode::lockstep;
  nc.max_staleness = nc.sync == SyncMode::latest ? rc.transport.max_staleness : 0;
  nc.out_slots = exchange_slots(rc.engine, rc.block_size, rc.transport.delay);
  nc.in_slots_per_neighbour = nc.out_slots;
  NodeEngine<T> node(nc);

  const int fmt = io::output_format(in.format(), io::SampleFormat::same, o.output, 1, in.sample_rate());
  io::SoundWriter out(o.output, 1, in.sample_rate(), fmt);
  std::unique_ptr<io::SoundWriter> yout;
  if (!o.anti_noise.empty()) yout = std::make_unique<io::SoundWriter>(o.anti_noise, 1, in.sample_rate(), fmt);
  in.reserve(rc.block_size);
  out.reserve(rc.block_size);
  if (yout) yout->reserve(rc.block_size);

  // d_K = P_K ∗ x_K with paths.primary, as anc process synthesizes it
  // (Q15: the taps in Q15, checked to fit by the loader, and the Q15 FIR).
  using PrimaryFir = std::conditional_t<std::is_floating_point_v<T>, dsp::Fir<T>, dsp::FirQ15>;
  std::vector<T> ptaps, pstate;
  PrimaryFir primary;
  if (!rc.primary.empty()) {
    const auto& row = rc.primary.size() == 1 ? rc.primary[0] : rc.primary[k];
    if constexpr (std::is_floating_point_v<T>) {
      ptaps.assign(row.begin(), row.end());
    } else {
      for (const double v : row) {
        bool ok = true;
        ptaps.push_back(dsp::to_q15(v, ok));
      }
    }
    pstate.assign(PrimaryFir::state_size(ptaps.size()), T{});
    primary = PrimaryFir(ptaps, pstate);
  }
  WeightLog wlog;
  wlog.m1 = rc.engine.fast_taps;
  wlog.m2 = rc.engine.slow_taps;

  auto transport = net::make_zmq_transport<T>(node, rc.transport, net::config_hash(text), [](const std::string& line) {
    std::fprintf(stderr, "anc: %s\n", line.c_str());
  });
  transport->start();

  const std::size_t block = rc.block_size, channels = in.channels();
  std::vector<T> buf(channels * block), e(block), y(block), d(block);
  NodePowers pw;
  const auto total = static_cast<std::uint64_t>(std::max<std::int64_t>(in.frames(), 0));
  pw.tail_from = total - std::min(total, std::max<std::uint64_t>(1, (total + 5) / 10));  // as anc process
  const bool lockstep = nc.sync == SyncMode::lockstep;
  const bool faulty = rc.transport.fault_node < 0 || rc.transport.fault_node == static_cast<std::int64_t>(k);
  const std::int64_t fault_step = faulty ? rc.transport.fault_exit_at_step : -1;
  std::uint64_t frames = 0;
  std::uint64_t logged = 0;  // combine steps when the weights were last logged
  RoundTimes rounds;
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_round{};
  // transport.pace: frame 0 is due at --start-at (anc cluster gives every
  // node the same instant, so paced nodes keep one schedule), or now.
  const Clock::time_point paced_from =
      o.start_at_ns ? Clock::time_point(std::chrono::nanoseconds(o.start_at_ns)) : Clock::now();
  const auto us = [](Clock::duration span) {
    return static_cast<std::uint32_t>(
        std::min<std::int64_t>(std::chrono::duration_cast<std::chrono::microseconds>(span).count(), UINT32_MAX));
  };
  for (;;) {
    if (lockstep && node.combine_pending()) {
      const auto t0 = Clock::now();
      transport->wait_step(node.published() - 1);
      const auto t1 = Clock::now();
      if (rounds.wait_us.size() < (std::size_t{1} << 22)) {
        rounds.wait_us.push_back(us(t1 - t0));
        if (last_round != Clock::time_point{}) rounds.period_us.push_back(us(t1 - last_round));
      }
      last_round = t1;
    }
    if (o.weights_every && node.combine_pending() && node.published() % o.weights_every == 0 &&
        node.published() != logged) {
      node.apply_combine();  // what process() would do before its first frame
      wlog.rows.push_back(weights_row(node, frames));
      logged = node.published();
    }
    if (fault_step >= 0 && node.published() == static_cast<std::uint64_t>(fault_step)) {
      // Fault injection: stop before publishing this step, as if the node
      // died; what is queued still goes out, without a goodbye.
      transport->finish(true);
      out.commit();
      if (yout) yout->commit();
      write_node_stats(o.stats, k, frames, pw, transport->stats(), node.stats(),
                       static_cast<std::uint64_t>(fault_step));
      write_weights(o.weights, k, wlog);
      std::fprintf(stderr, "anc: node %zu: fault injection: stopped at step %lld (frame %llu)\n", k,
                   static_cast<long long>(fault_step), static_cast<unsigned long long>(frames));
      return 4;
    }
    if (rc.transport.pace > 0.0) {  // the audio clock: frame t is due at t / (rate · pace)
      const auto due = paced_from + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                        static_cast<double>(frames) / (in.sample_rate() * rc.transport.pace)));
      std::this_thread::sleep_until(due);
    }
    const std::size_t want = lockstep ? std::min(block, node.frames_to_combine()) : block;
    const std::size_t got = in.read(buf.data(), block, want);
    if (got == 0) break;
    const T* x = buf.data() + k * block;
    if (rc.primary.empty()) {
      std::copy_n(buf.data() + (n + k) * block, got, d.data());
    } else {
      primary.process({x, got}, {d.data(), got});
    }
    BlockIo<T> io;
    io.frames = got;
    io.x = {x, block};
    io.d = {d.data(), block};
    io.e = {e.data(), block};
    io.y = {y.data(), block};
    node.process(io);
    if (!lockstep) transport->notify();
    pw.add(d.data(), e.data(), got);
    out.write(e.data(), block, got);
    if (yout) yout->write(y.data(), block, got);
    frames += got;
  }
  if (!o.weights.empty()) {  // the weights after the last frame, its combine included
    if (lockstep && node.combine_pending()) transport->wait_step(node.published() - 1);
    node.apply_combine();
    wlog.rows.push_back(weights_row(node, frames));
  }
  transport->finish(false);
  out.commit();
  if (yout) yout->commit();
  write_node_stats(o.stats, k, frames, pw, transport->stats(), node.stats(), -1, lockstep ? &rounds : nullptr);
  write_weights(o.weights, k, wlog);
  return 0;
}

int run_node(const NodeOptions& o) {
  const std::string text = read_config_text(o.config);
  const io::RunConfig rc = io::parse_config(text, o.config);
  check_networked(rc, o.config);
  if (o.node >= rc.engine.nodes)
    throw std::runtime_error("--node " + std::to_string(o.node) + ": the network has nodes 0.." +
                             std::to_string(rc.engine.nodes - 1));
  switch (rc.kernel) {
    case io::Kernel::f64:
      return run_node_as<double>(o, rc, text);
    case io::Kernel::q15:
      return run_node_as<std::int16_t>(o, rc, text);
    default:
      return run_node_as<float>(o, rc, text);
  }
}

}  // namespace

void add_node(CLI::App& app) {
  auto o = std::make_shared<NodeOptions>();
  CLI::App* sub = app.add_subcommand("node", "One node of a networked run (offline): its channels in, e_K out");
  sub->add_option("--config", o->config, "TOML configuration file (shared by every node)")->required();
  sub->add_option("--node", o->node, "This node's index K (0-based)")->required();
  sub->add_option("input", o->input, "The shared recording (x_1..x_N, then d_1..d_N unless paths.primary is set)")
      ->required();
  sub->add_option("output", o->output, "Output sound file: this node's residual e_K (mono)")->required();
  sub->add_option("--anti-noise", o->anti_noise, "Also write this node's controller output y_K");
  sub->add_option("--stats", o->stats, "Write the node's powers and transport counters as JSON");
  sub->add_option("--weights", o->weights, "Write the node's weights [w_K; h_K] at the end as CSV");
  sub->add_option("--weights-every", o->weights_every, "Also write them after every S-th combine step")
      ->needs(sub->get_option("--weights"));
  sub->add_option("--start-at", o->start_at_ns,
                  "transport.pace: the steady-clock time (ns) of frame 0, shared by the nodes of one machine");
  sub->callback([o] {
    const int rc = run_node(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace anc::cli
