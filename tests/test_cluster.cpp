// SPDX-License-Identifier: Apache-2.0
// Networked nodes end to end (SPEC §13): `anc cluster` (one `anc node`
// process per node over ZeroMQ on 127.0.0.1, lockstep) against `anc process`
// (one process) on the same configuration file and recording.
//
// - E3 (N = 10, geometric radius 0.45, M1 = 16, M2 = 8, Δ = 2, μ = 0.005,
//   primary 16 taps and secondary 8 taps, common to all nodes) with
//   combine_every 16 (20 000 frames) and 1 (4 000 frames: a round trip per
//   frame), f64 within 1e-12 relative RMS and f32 within 1e-6 (the kernel
//   filter.layout = "reference", the single-process path the nodes equal);
// - the same for Q15 (filter.kernel = "q15", EngineQ15), bit-identical;
// - E1 (DMLMS estimation, filter.mode = "estimation": N = 20, geometric
//   radius 0.3, M1 = 5, M2 = 4, Δ = 2, d_k = x_kᵀw° + u_kᵀh° + v_k at SNR
//   U[10, 30] dB) through the cluster equals anc process within 1e-12, and
//   its --weights file gives an MSD against [w°; h°] far below the start
//   (the weights are the converged ones);
// - every node received estimates (the exchange happened: with
//   combination = none the residual differs by far more than the bound);
// - a mismatched configuration between nodes is refused at start-up;
// - a node that dies (transport.fault_exit_at_step) is lost by its
//   neighbours at that step: the survivors equal `anc process` with
//   network.drop_link at the same step (the single-process oracle; f64, and
//   Q15 bit-identical), the
//   dead node's channel holds what it produced and zeros after, and
//   anc cluster exits with status 4 naming it;
// - hostile traffic: a thread floods node 0's endpoint with random bytes,
//   truncated headers, huge sizes, NaN payloads and unknown senders during
//   a lockstep run: no crash, the residual is identical to the clean run,
//   and node 0 counted the rejected messages;
// - CURVE (keys from `anc keygen`): the lockstep cluster equals anc process;
//   during the run a CURVE client with a key that is not listed and a
//   plain client send well-formed estimates as node 0's neighbour: the
//   residual is identical, and node 0 counted the refused handshakes; a
//   secret key that does not match its line of the public keys is refused;
// - sync = "latest" with drop = 0.3 and delay = 4, the nodes paced at real
//   time (transport.pace, so that late means late in time), on the E3
//   scenario of the experiments (anc::make_anc_scenario, seed 7: P, S and
//   the graph of `anc experiment`, σ²_k ~ U[0.5, 1.5]) at μ1 = μ2 = 0.04,
//   where non-cooperative FxLMS loses about 3 dB: latest ends within 1 dB
//   of lockstep and at least 2 dB better than non-cooperative; E1 with
//   blocks of 8 frames (so that a combine's estimates are at most a block
//   and the delay old): its MSD from --weights within 3 dB of lockstep's;
// - kill -9 of one node process mid-run: the cluster completes with status
//   4 naming it, the others' outputs are complete and finite, and its
//   neighbours, which had received its estimates, report it lost; its own
//   channel is all zeros (it never finished its file), as the JSON says.
//
// Ports: a block of 12 per case from 20000 + 96·(pid mod 128), below the
// ephemeral range, so that parallel runs do not collide. Labelled `timing`
// (several processes in step): the sanitizer stage leaves it out.
#include <gtest/gtest.h>
#include <unistd.h>

#include <dirent.h>
#include <signal.h>

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <zmq.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <cstring>
#include <thread>

#include "anc/engine/engine.hpp"
#include "anc/engine/network.hpp"
#include "anc/net/wire.hpp"
#include "anc/sim/scenario.hpp"
#include "anc_cli.hpp"

using namespace anc_test;

namespace {

/// 12 ports per case (10 nodes), 8 cases per process slot, below the
/// ephemeral range (32768 on): distinct for distinct (pid mod 128, case).
int base_port(int case_index) { return 20000 + 96 * static_cast<int>(::getpid() % 128) + 12 * case_index; }

std::string e3_config(const std::string& kernel, int combine_every, int port,
                      const std::string& combination = "metropolis", double mu = 0.005,
                      const std::string& network_extra = "", const std::string& transport_extra = "") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  auto path = [&](int taps, double decay) {
    std::vector<double> p(static_cast<std::size_t>(taps));
    double energy = 0.0;
    for (int i = 0; i < taps; ++i) {
      p[static_cast<std::size_t>(i)] = g(rng) * std::exp(-decay * i);
      energy += p[static_cast<std::size_t>(i)] * p[static_cast<std::size_t>(i)];
    }
    std::ostringstream s;
    s << "[";
    for (int i = 0; i < taps; ++i) s << (i ? ", " : "") << p[static_cast<std::size_t>(i)] / std::sqrt(energy);
    s << "]";
    return s.str();
  };
  std::ostringstream c;
  c.precision(17);
  c << "[audio]\nblock_size = 64\n"
    << "[rates]\ndecimation = 2\n"
    << "[network]\nnodes = 10\ntopology = \"geometric\"\nradius = 0.45\nseed = 1\ncombination = \"" << combination
    << "\"\ncombine_every = " << combine_every << "\n"
    << network_extra << "[filter]\nkernel = \"" << kernel
    << "\"\nlayout = \"reference\"\nfast_taps = 16\nslow_taps = 8\n"
    << (kernel == "q15" ? "" : "output_limit = 100\n")  // E3's noise is not scaled to full scale
    << "mu_fast = " << mu << "\nmu_slow = 0.005\n"
    << "[paths]\nprimary = " << path(16, 0.2) << "\nsecondary = " << path(8, 0.3) << "\n"
    << "[transport]\nkind = \"zeromq\"\nbase_port = " << port << "\ntimeout_ms = 1000\n"
    << transport_extra;
  return c.str();
}

/// x_1..x_10, white with per-node variance in [0.5, 1.5].
std::vector<double> e3_input(std::size_t frames, double scale = 0.5) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> var(0.5, 1.5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(10 * frames);
  for (std::size_t k = 0; k < 10; ++k) {
    const double sd = std::sqrt(var(rng));
    for (std::size_t t = 0; t < frames; ++t) x[k * frames + t] = scale * sd * g(rng);
  }
  return x;
}

/// ‖a − b‖ / ‖b‖ over every sample.
double relative_rms(const Audio& a, const Audio& b) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < b.samples.size(); ++i) {
    const double d = a.samples[i] - b.samples[i];
    num += d * d;
    den += b.samples[i] * b.samples[i];
  }
  return std::sqrt(num / den);
}

struct Outcome {
  Audio single, cluster;
  std::string json;
};

Outcome run_both(const std::string& config, std::size_t frames, double scale = 0.5) {
  ScratchDir dir;
  write_text(dir / "c.toml", config);
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(frames, scale));
  const RunResult p =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "single.wav", "--quiet"}, dir);
  EXPECT_EQ(p.status, 0) << p.err;
  const RunResult c = run_anc(
      {"cluster", "--config", dir / "c.toml", dir / "in.wav", dir / "cluster.wav", "--json", dir / "s.json"}, dir);
  EXPECT_EQ(c.status, 0) << c.err << c.out;
  Outcome o;
  if (p.status != 0 || c.status != 0) return o;
  o.single = read_audio(dir / "single.wav");
  o.cluster = read_audio(dir / "cluster.wav");
  o.json = read_text(dir / "s.json");
  EXPECT_EQ(o.cluster.channels, 10);
  EXPECT_EQ(o.cluster.frames(), frames);
  return o;
}

/// Every node's "received" count in the cluster's JSON is > 0.
void expect_received(const std::string& json) {
  std::size_t pos = 0, nodes = 0;
  while ((pos = json.find("\"received\": ", pos)) != std::string::npos) {
    pos += 12;
    ++nodes;
    EXPECT_GT(std::stoull(json.substr(pos)), 0u) << "a link or node received nothing";
  }
  EXPECT_GE(nodes, 10u);
}

}  // namespace

namespace {

/// anc cluster against anc process on E3; returns the single-process output.
Audio expect_lockstep_equal(const std::string& kernel, int every, std::size_t frames, int case_index, double bound) {
  // Q15 runs within full scale (its output limit): a quieter recording.
  const Outcome o = run_both(e3_config(kernel, every, base_port(case_index)), frames, kernel == "q15" ? 0.1 : 0.5);
  if (o.single.samples.empty()) return {};
  const double r = relative_rms(o.cluster, o.single);
  std::printf("E3 %s combine_every %d: relative RMS %.3g\n", kernel.c_str(), every, r);
  EXPECT_LE(r, bound);
  expect_received(o.json);
  return o.single;
}

}  // namespace

TEST(Cluster, LockstepEqualsOneProcessE3F64CombineEvery16) { expect_lockstep_equal("f64", 16, 20000, 0, 1e-12); }

TEST(Cluster, LockstepEqualsOneProcessE3F64CombineEvery1) { expect_lockstep_equal("f64", 1, 4000, 1, 1e-12); }

TEST(Cluster, LockstepEqualsOneProcessE3F32) {
  const Audio single = expect_lockstep_equal("f32", 16, 20000, 2, 1e-6);
  if (single.samples.empty()) return;
  // The bound means something: the non-cooperative network is far from it.
  ScratchDir dir;
  write_text(dir / "none.toml", e3_config("f32", 16, base_port(3), "none"));
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(20000));
  const RunResult p =
      run_anc({"process", "--config", dir / "none.toml", dir / "in.wav", dir / "none.wav", "--quiet"}, dir);
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_GT(relative_rms(read_audio(dir / "none.wav"), single), 1e-3);
}

TEST(Cluster, LockstepEqualsOneProcessE3Q15BitIdentical) {
  const Audio single = expect_lockstep_equal("q15", 16, 20000, 2, 0.0);
  if (single.samples.empty()) return;
  double e2 = 0.0;
  for (const double v : single.samples) e2 += v * v;
  EXPECT_GT(e2, 0.0);
}

namespace {

/// The E1 recording: x_1..x_20 (white, σ²_k ~ U[0.1, 0.4]), then
/// d_k = z_k + v_k with z_k(n) = Σ_j w°_j x_k(n−j) + Σ_i h°_i u_k(m − i),
/// u_k the default decimator's output of x_k (δ = 0), v_k white at
/// SNR_k ~ U[10, 30] dB; [w°; h°] Gaussian, unit norm.
struct E1Case {
  std::vector<double> planar;  // 40 channels
  std::vector<double> w, h;
};

constexpr std::size_t kE1Nodes = 20, kE1M1 = 5, kE1M2 = 4, kE1Dec = 2;

std::string e1_config(const std::string& kernel, int port, const std::string& transport_extra = "", int block = 64) {
  std::ostringstream c;
  c << "[audio]\nblock_size = " << block << "\n[rates]\ndecimation = 2\n"
    << "[network]\nnodes = 20\ntopology = \"geometric\"\nradius = 0.3\nseed = 1\ncombination = \"metropolis\"\n"
    << "[filter]\nmode = \"estimation\"\nkernel = \"" << kernel
    << "\"\nlayout = \"reference\"\nfast_taps = 5\nslow_taps = 4\nmu_fast = 0.1\nmu_slow = 0.1\n"
    << (kernel == "q15" ? "" : "output_limit = 100\n")
    << "[paths]\n[transport]\nkind = \"zeromq\"\nbase_port = " << port << "\ntimeout_ms = 2000\n"
    << transport_extra;
  return c.str();
}

E1Case e1_case(std::size_t frames) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> var(0.1, 0.4), snr(10.0, 30.0);
  E1Case c;
  std::vector<double> theta(kE1M1 + kE1M2);
  double norm = 0.0;
  for (double& v : theta) {
    v = g(rng);
    norm += v * v;
  }
  for (double& v : theta) v /= std::sqrt(norm);
  c.w.assign(theta.begin(), theta.begin() + kE1M1);
  c.h.assign(theta.begin() + kE1M1, theta.end());
  anc::EngineConfig ec;
  ec.decimation = kE1Dec;
  const std::vector<double> b = anc::decimator_taps_for(ec);
  c.planar.assign(2 * kE1Nodes * frames, 0.0);
  for (std::size_t k = 0; k < kE1Nodes; ++k) {
    const double sd = std::sqrt(var(rng));
    double* x = c.planar.data() + k * frames;
    double* d = c.planar.data() + (kE1Nodes + k) * frames;
    for (std::size_t t = 0; t < frames; ++t) x[t] = sd * g(rng);
    auto at = [&](std::ptrdiff_t i) { return i >= 0 ? x[i] : 0.0; };
    std::vector<double> z(frames);
    double pz = 0.0;
    for (std::size_t t = 0; t < frames; ++t) {
      const auto n = static_cast<std::ptrdiff_t>(t);
      const std::ptrdiff_t m0 = n - n % static_cast<std::ptrdiff_t>(kE1Dec);  // Δm(n), δ = 0
      double v = 0.0;
      for (std::size_t j = 0; j < kE1M1; ++j) v += c.w[j] * at(n - static_cast<std::ptrdiff_t>(j));
      for (std::size_t i = 0; i < kE1M2; ++i) {
        double u = 0.0;
        for (std::size_t l = 0; l < b.size(); ++l) u += b[l] * at(m0 - static_cast<std::ptrdiff_t>(kE1Dec * i + l));
        v += c.h[i] * u;
      }
      z[t] = v;
      pz += v * v;
    }
    const double sv = std::sqrt(pz / static_cast<double>(frames) / std::pow(10.0, snr(rng) / 10.0));
    for (std::size_t t = 0; t < frames; ++t) d[t] = z[t] + sv * g(rng);
  }
  return c;
}

/// (1/N) Σ_k ‖w° − w_k‖² + ‖h° − h_k‖² from the last row of every node in
/// a --weights file.
double msd_of(const std::string& csv, const E1Case& c) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> last(kE1Nodes, -1.0);
  while (std::getline(in, line)) {
    std::vector<double> f;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) f.push_back(std::stod(cell));
    if (f.size() != 3 + kE1M1 + kE1M2) return -1.0;
    double e = 0.0;
    for (std::size_t j = 0; j < kE1M1; ++j) e += (f[3 + j] - c.w[j]) * (f[3 + j] - c.w[j]);
    for (std::size_t i = 0; i < kE1M2; ++i) e += (f[3 + kE1M1 + i] - c.h[i]) * (f[3 + kE1M1 + i] - c.h[i]);
    last[static_cast<std::size_t>(f[0])] = e;
  }
  double sum = 0.0;
  for (const double v : last) {
    if (v < 0.0) return -1.0;  // a node without a row
    sum += v;
  }
  return sum / kE1Nodes;
}

}  // namespace

TEST(Cluster, LockstepEqualsOneProcessE1Estimation) {
  const std::size_t frames = 2000;
  ScratchDir dir;
  const E1Case e1 = e1_case(frames);
  write_text(dir / "c.toml", e1_config("f64", base_port(0)));  // 20 nodes: cases 0 and 1
  write_wav(dir / "in.wav", 2 * kE1Nodes, 16000, SF_FORMAT_DOUBLE, e1.planar);
  const RunResult p =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "single.wav", "--quiet"}, dir);
  ASSERT_EQ(p.status, 0) << p.err;
  const RunResult c = run_anc({"cluster", "--config", dir / "c.toml", dir / "in.wav", dir / "cluster.wav", "--json",
                               dir / "s.json", "--weights", dir / "w.csv", "--quiet"},
                              dir);
  ASSERT_EQ(c.status, 0) << c.err << c.out;
  const Audio single = read_audio(dir / "single.wav"), cluster = read_audio(dir / "cluster.wav");
  ASSERT_EQ(cluster.channels, static_cast<int>(kE1Nodes));
  const double r = relative_rms(cluster, single);
  std::printf("E1 estimation f64: relative RMS %.3g\n", r);
  EXPECT_LE(r, 1e-12);
  expect_received(read_text(dir / "s.json"));
  // The weights file: the MSD at the end is far below the start (1: the
  // weights start at zero and [w°; h°] has unit norm).
  const double msd = msd_of(read_text(dir / "w.csv"), e1);
  std::printf("E1 estimation f64: MSD at the end %.2f dB\n", 10.0 * std::log10(msd));
  ASSERT_GT(msd, 0.0);
  EXPECT_LT(10.0 * std::log10(msd), -15.0);
}

TEST(Cluster, NodesWithDifferentConfigurationsRefuseToStart) {
  ScratchDir dir;
  const int port = base_port(4);
  write_text(dir / "a.toml", e3_config("f64", 16, port));
  write_text(dir / "b.toml", e3_config("f64", 16, port, "metropolis", 0.004));
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(256));
  // Node 0 from a.toml, every other node from b.toml: node 0 sees other hashes.
  std::vector<pid_t> kids;
  for (int k = 1; k < 10; ++k) {
    const std::string out = dir / "e.wav";
    std::vector<std::string> args{ANC_EXE,        "node",
                                  "--config",     dir / "b.toml",
                                  "--node",       std::to_string(k),
                                  dir / "in.wav", out + std::to_string(k)};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, ANC_EXE, nullptr, nullptr, argv.data(), environ), 0);
    kids.push_back(pid);
  }
  const RunResult r = run_anc({"node", "--config", dir / "a.toml", "--node", "0", dir / "in.wav", dir / "e0.wav"}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("different configurations"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "e0.wav"));
  for (pid_t pid : kids) ::kill(pid, SIGKILL);
  for (pid_t pid : kids) ::waitpid(pid, nullptr, 0);
}

namespace {

void expect_death_equals_dropped_links(const std::string& kernel) {
  const int port = base_port(5);
  const std::uint32_t dead = 3;
  const int step = 200, every = 16;
  const std::size_t frames = 8000, death_frame = static_cast<std::size_t>(step * every);
  const double scale = kernel == "q15" ? 0.1 : 0.5;  // Q15: within full scale
  ScratchDir dir;
  write_text(dir / "c.toml", e3_config(kernel, every, port, "metropolis", 0.005, "",
                                       "fault_node = 3\nfault_exit_at_step = " + std::to_string(step) + "\n"));
  // The oracle: every neighbour of node 3 drops it at the same step.
  const anc::Graph g = anc::make_geometric(10, 0.45, 1);
  ASSERT_FALSE(g.adjacency[dead].empty());
  std::ostringstream drops;
  drops << "drop_link = [";
  for (std::uint32_t k : g.adjacency[dead]) drops << "[" << k << ", " << dead << ", " << step << "], ";
  drops << "]\n";
  write_text(dir / "oracle.toml", e3_config(kernel, every, port, "metropolis", 0.005, drops.str()));
  write_text(dir / "intact.toml", e3_config(kernel, every, port));
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(frames, scale));
  const RunResult c = run_anc(
      {"cluster", "--config", dir / "c.toml", dir / "in.wav", dir / "cluster.wav", "--json", dir / "s.json"}, dir);
  ASSERT_EQ(c.status, 4) << c.err;
  EXPECT_NE(c.err.find("node(s) 3 lost"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("lost neighbour 3 at step 200"), std::string::npos) << c.err;
  EXPECT_NE(read_text(dir / "s.json").find("\"nodes_lost\""), std::string::npos);
  for (const char* name : {"oracle", "intact"}) {
    const RunResult p = run_anc({"process", "--config", dir / (std::string(name) + ".toml"), dir / "in.wav",
                                 dir / (std::string(name) + ".wav"), "--quiet"},
                                dir);
    ASSERT_EQ(p.status, 0) << p.err;
  }
  const Audio cl = read_audio(dir / "cluster.wav"), oracle = read_audio(dir / "oracle.wav"),
              intact = read_audio(dir / "intact.wav");
  ASSERT_EQ(cl.frames(), frames);
  double num = 0.0, den = 0.0, moved = 0.0;
  for (std::size_t t = 0; t < frames; ++t)
    for (int k = 0; k < 10; ++k) {
      if (k == static_cast<int>(dead)) {
        if (t >= death_frame) {
          ASSERT_EQ(cl.at(t, k), 0.0) << "frame " << t;
        } else {
          ASSERT_NEAR(cl.at(t, k), oracle.at(t, k), 1e-12 * (1.0 + std::abs(oracle.at(t, k)))) << "frame " << t;
        }
        continue;
      }
      const double d = cl.at(t, k) - oracle.at(t, k), m = intact.at(t, k) - oracle.at(t, k);
      num += d * d;
      moved += m * m;
      den += oracle.at(t, k) * oracle.at(t, k);
    }
  std::printf("%s: node 3 dies at step 200: survivors vs oracle relative RMS %.3g; the loss moves them by %.3g\n",
              kernel.c_str(), std::sqrt(num / den), std::sqrt(moved / den));
  EXPECT_LE(std::sqrt(num / den), 1e-12);
  EXPECT_GT(std::sqrt(moved / den), 1e-6);  // the loss is visible: the oracle is not the intact run
  if (kernel == "q15") {
    EXPECT_EQ(num, 0.0);  // Q15: bit-identical
  }
}

}  // namespace

TEST(Cluster, ANodeDiesAndTheSurvivorsEqualTheDroppedLinks) { expect_death_equals_dropped_links("f64"); }

TEST(Cluster, Q15NodeDiesAndTheSurvivorsEqualTheDroppedLinks) { expect_death_equals_dropped_links("q15"); }

namespace {

/// Floods `endpoint` (a node's PULL socket) until `stop`, at most 200 000
/// messages: every malformed class of the wire format, over and over.
std::size_t flood(const std::string& endpoint, std::uint32_t neighbour, const std::atomic<bool>& stop) {
  void* ctx = zmq_ctx_new();
  void* sock = zmq_socket(ctx, ZMQ_PUSH);
  int linger = 0, hwm = 100;
  zmq_setsockopt(sock, ZMQ_LINGER, &linger, sizeof linger);
  zmq_setsockopt(sock, ZMQ_SNDHWM, &hwm, sizeof hwm);
  zmq_connect(sock, endpoint.c_str());
  std::mt19937_64 rng(99);
  std::vector<double> v(24, 0.25);
  std::size_t sent = 0;
  for (std::size_t i = 0; i < 200000 && !stop.load(); ++i) {
    std::vector<unsigned char> b;
    anc::net::WireHeader h;
    h.sender = neighbour;
    h.step = i;
    h.m1 = 16;
    h.m2 = 8;
    switch (i % 5) {
      case 0:  // random bytes
        b.resize(rng() % 300);
        for (auto& c : b) c = static_cast<unsigned char>(rng());
        break;
      case 1:  // a valid estimate cut inside its header
        anc::net::encode<double>(h, v.data(), b);
        b.resize(20);
        break;
      case 2: {  // a header that claims 2^32 − 1 values, resealed
        anc::net::encode<double>(h, v.data(), b);
        const std::uint32_t big = 0xFFFFFFFFu;
        std::memcpy(b.data() + 28, &big, 4);
        const std::uint32_t c = anc::net::fnv1a(b.data(), b.size() - 4);
        std::memcpy(b.data() + b.size() - 4, &c, 4);
        break;
      }
      case 3: {  // NaN in a well-formed estimate from a real neighbour
        auto bad = v;
        bad[5] = std::nan("");
        anc::net::encode<double>(h, bad.data(), b);
        break;
      }
      default:  // an unknown sender
        h.sender = 4000;
        anc::net::encode<double>(h, v.data(), b);
        break;
    }
    if (zmq_send(sock, b.data(), b.size(), ZMQ_DONTWAIT) >= 0) ++sent;
    if (i % 50 == 49) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  zmq_close(sock);
  zmq_ctx_term(ctx);
  return sent;
}

}  // namespace

TEST(Cluster, HostileTrafficChangesNothing) {
  const int port = base_port(6);
  ScratchDir dir;
  write_text(dir / "c.toml", e3_config("f64", 16, port));
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(8000));
  const anc::Graph g = anc::make_geometric(10, 0.45, 1);
  ASSERT_FALSE(g.adjacency[0].empty());
  std::atomic<bool> stop{false};
  std::size_t flooded = 0;
  std::thread attacker([&] { flooded = flood("tcp://127.0.0.1:" + std::to_string(port), g.adjacency[0][0], stop); });
  const RunResult c = run_anc(
      {"cluster", "--config", dir / "c.toml", dir / "in.wav", dir / "cluster.wav", "--json", dir / "s.json"}, dir);
  stop = true;
  attacker.join();
  ASSERT_EQ(c.status, 0) << c.err;
  const RunResult p =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "single.wav", "--quiet"}, dir);
  ASSERT_EQ(p.status, 0) << p.err;
  const Audio cl = read_audio(dir / "cluster.wav"), single = read_audio(dir / "single.wav");
  EXPECT_EQ(relative_rms(cl, single), 0.0);
  EXPECT_GT(flooded, 0u);
  // Node 0's statistics come first in "transport": its rejected counters.
  const std::string json = read_text(dir / "s.json");
  const std::size_t at = json.find("\"transport\"");
  ASSERT_NE(at, std::string::npos);
  std::uint64_t rejected = 0;
  for (const char* cls : {"\"non_finite\": ", "\"unknown_sender\": ", "\"truncated\": ", "\"oversized\": "}) {
    const std::size_t q = json.find(cls, at);
    ASSERT_NE(q, std::string::npos) << cls;
    const std::uint64_t n = std::stoull(json.substr(q + std::strlen(cls)));
    EXPECT_GT(n, 0u) << cls;
    rejected += n;
  }
  std::printf("hostile traffic: %zu messages sent at node 0, %llu of them counted as rejected there\n", flooded,
              static_cast<unsigned long long>(rejected));
}

namespace {

/// Sends well-formed estimates as node `neighbour` (every step from 0, each
/// value 1000: far from any real weight) to `endpoint` until `stop`: with
/// `server_key` as a CURVE client holding a fresh key pair of its own,
/// without it as a plain client.
std::size_t forge(const std::string& endpoint, const std::string& server_key, std::uint32_t neighbour,
                  const std::atomic<bool>& stop) {
  void* ctx = zmq_ctx_new();
  void* sock = zmq_socket(ctx, ZMQ_PUSH);
  int linger = 0, hwm = 100;
  zmq_setsockopt(sock, ZMQ_LINGER, &linger, sizeof linger);
  zmq_setsockopt(sock, ZMQ_SNDHWM, &hwm, sizeof hwm);
  if (!server_key.empty()) {
    char pub[41], sec[41];
    zmq_curve_keypair(pub, sec);
    zmq_setsockopt(sock, ZMQ_CURVE_SERVERKEY, server_key.c_str(), 40);
    zmq_setsockopt(sock, ZMQ_CURVE_PUBLICKEY, pub, 40);
    zmq_setsockopt(sock, ZMQ_CURVE_SECRETKEY, sec, 40);
  }
  zmq_connect(sock, endpoint.c_str());
  std::vector<double> v(24, 1000.0);
  std::size_t sent = 0;
  for (std::uint64_t step = 0; step < 100000 && !stop.load(); ++step) {
    anc::net::WireHeader h;
    h.sender = neighbour;
    h.step = step % 600;
    h.m1 = 16;
    h.m2 = 8;
    std::vector<unsigned char> b;
    anc::net::encode<double>(h, v.data(), b);
    if (zmq_send(sock, b.data(), b.size(), ZMQ_DONTWAIT) >= 0) ++sent;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  zmq_close(sock);
  zmq_ctx_term(ctx);
  return sent;
}

}  // namespace

TEST(Cluster, CurveAdmitsOnlyListedKeys) {
  if (!zmq_has("curve")) GTEST_SKIP() << "this libzmq has no CURVE";
  const int port = base_port(6);
  ScratchDir dir;
  const RunResult kg = run_anc({"keygen", "--out", dir / "keys", "--nodes", "10"}, dir);
  ASSERT_EQ(kg.status, 0) << kg.err;
  const std::string curve = "curve_secret_key = \"keys/node{node}.secret\"\ncurve_public_keys = \"keys/public.keys\"\n";
  write_text(dir / "c.toml", e3_config("f64", 16, port, "metropolis", 0.005, "", curve));
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(8000));
  const anc::Graph g = anc::make_geometric(10, 0.45, 1);
  ASSERT_FALSE(g.adjacency[0].empty());
  const std::string node0_key = read_text(dir / "keys/public.keys").substr(0, 40);
  const std::string ep = "tcp://127.0.0.1:" + std::to_string(port);
  std::atomic<bool> stop{false};
  std::size_t forged_curve = 0, forged_plain = 0;
  std::thread a([&] { forged_curve = forge(ep, node0_key, g.adjacency[0][0], stop); });
  std::thread b([&] { forged_plain = forge(ep, "", g.adjacency[0][0], stop); });
  const RunResult c = run_anc(
      {"cluster", "--config", dir / "c.toml", dir / "in.wav", dir / "cluster.wav", "--json", dir / "s.json"}, dir);
  stop = true;
  a.join();
  b.join();
  ASSERT_EQ(c.status, 0) << c.err;
  const RunResult p =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "single.wav", "--quiet"}, dir);
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_EQ(relative_rms(read_audio(dir / "cluster.wav"), read_audio(dir / "single.wav")), 0.0);
  const nlohmann::json j = nlohmann::json::parse(read_text(dir / "s.json"));
  const std::uint64_t denied = j.at("transport").at(0).at("auth_denied").get<std::uint64_t>();
  std::printf(
      "CURVE: %zu forged estimates queued by an unlisted key, %zu by a plain client; node 0 refused %llu "
      "handshakes\n",
      forged_curve, forged_plain, static_cast<unsigned long long>(denied));
  EXPECT_GT(denied, 0u);
  expect_received(read_text(dir / "s.json"));
  // A secret key that is not node 0's: node 0 refuses to start.
  fs::copy_file(dir / "keys/node1.secret", dir / "keys/node0.secret", fs::copy_options::overwrite_existing);
  const RunResult bad =
      run_anc({"node", "--config", dir / "c.toml", "--node", "0", dir / "in.wav", dir / "e0.wav"}, dir);
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("does not belong to the public key of node 0"), std::string::npos) << bad.err;
}

namespace {

/// The whole network's tail attenuation (dB, the last 10 %) of a summary.
double tail_db(const std::string& json_path) {
  const nlohmann::json j = nlohmann::json::parse(read_text(json_path));
  return j.at("attenuation_tail_db").get<double>();
}

std::uint64_t sum_over_nodes(const std::string& json_path, const char* key) {
  const nlohmann::json j = nlohmann::json::parse(read_text(json_path));
  std::uint64_t s = 0;
  for (const auto& n : j.at("transport")) s += n.value(key, std::uint64_t{0});
  return s;
}

}  // namespace

namespace {

/// The E3 scenario of `anc experiment` (make_anc_scenario, seed 7): the
/// recording x_1..x_10, d_1..d_10 of its trial 0 and the configuration of
/// its controller (geometric radius 0.45 with the scenario's seed, the
/// scenario's S, M1 = 16, M2 = 8, Δ = 2) at μ1 = μ2 = mu, f64, blocks of 64.
struct E3Scenario {
  std::vector<double> planar;  // 20 channels
  std::string config(const std::string& combination, int every, double mu, int port,
                     const std::string& transport_extra = "") const {
    std::ostringstream c;
    c.precision(17);
    c << "[audio]\nblock_size = 64\n[rates]\ndecimation = 2\n[network]\nnodes = 10\ntopology = \"geometric\"\n"
      << "radius = 0.45\nseed = " << seed << "\ncombination = \"" << combination << "\"\ncombine_every = " << every
      << "\n[filter]\nkernel = \"f64\"\nlayout = \"reference\"\nfast_taps = 16\nslow_taps = 8\noutput_limit = 100\n"
      << "mu_fast = " << mu << "\nmu_slow = " << mu << "\n[paths]\nsecondary = [";
    for (std::size_t i = 0; i < secondary.size(); ++i) c << (i ? ", " : "") << secondary[i];
    c << "]\n[transport]\nkind = \"zeromq\"\nbase_port = " << port << "\ntimeout_ms = 2000\n" << transport_extra;
    return c.str();
  }
  std::vector<double> secondary;
  std::uint64_t seed = 7;
};

E3Scenario e3_scenario(std::size_t frames) {
  anc::AncScenarioOptions o;
  o.seed = 7;
  const anc::AncScenario sc = anc::make_anc_scenario(o);
  const anc::AncSignals sig = anc::make_anc_signals(sc, frames, o.seed, 0);
  E3Scenario e;
  e.secondary = sc.secondary;
  e.planar = sig.x;
  e.planar.insert(e.planar.end(), sig.d.begin(), sig.d.end());
  return e;
}

}  // namespace

TEST(Cluster, LatestWithLossyLateLinksConvergesNearLockstep) {
  // E3 at μ = 0.04 (where cooperation matters): lockstep, then latest with
  // 30 % of the estimates dropped and the rest sent 4 combine steps late,
  // the nodes paced at real time (so "late" is late in time), and the
  // non-cooperative network (combination = none, one process).
  const std::size_t frames = 20000;
  const int every = 16;
  ScratchDir dir;
  const E3Scenario e3 = e3_scenario(frames);
  write_wav(dir / "in.wav", 20, 16000, SF_FORMAT_DOUBLE, e3.planar);
  write_text(dir / "lock.toml", e3.config("metropolis", every, 0.04, base_port(7)));
  write_text(dir / "late.toml", e3.config("metropolis", every, 0.04, base_port(7),
                                          "sync = \"latest\"\nmax_staleness = 8\ndrop = 0.3\ndelay = 4\npace = 1\n"));
  write_text(dir / "none.toml", e3.config("none", every, 0.04, base_port(7)));
  const RunResult l = run_anc({"cluster", "--config", dir / "lock.toml", dir / "in.wav", dir / "lock.wav", "--json",
                               dir / "lock.json", "--quiet"},
                              dir);
  ASSERT_EQ(l.status, 0) << l.err;
  const RunResult t = run_anc({"cluster", "--config", dir / "late.toml", dir / "in.wav", dir / "late.wav", "--json",
                               dir / "late.json", "--quiet"},
                              dir);
  ASSERT_EQ(t.status, 0) << t.err;
  const RunResult n = run_anc({"process", "--config", dir / "none.toml", dir / "in.wav", dir / "none.wav", "--json",
                               dir / "none.json", "--quiet"},
                              dir);
  ASSERT_EQ(n.status, 0) << n.err;
  for (double v : read_audio(dir / "late.wav").samples) ASSERT_TRUE(std::isfinite(v));
  const double lock = tail_db(dir / "lock.json"), late = tail_db(dir / "late.json"), none = tail_db(dir / "none.json");
  const std::uint64_t used = sum_over_nodes(dir / "late.json", "estimates_used");
  const std::uint64_t missing = sum_over_nodes(dir / "late.json", "estimates_missing");
  std::printf(
      "E3 mu 0.04, tail attenuation: lockstep %.2f dB, latest (drop 0.3, delay 4, paced) %.2f dB, "
      "non-cooperative %.2f dB; latest used %llu estimates, %llu missing\n",
      lock, late, none, static_cast<unsigned long long>(used), static_cast<unsigned long long>(missing));
  EXPECT_GT(sum_over_nodes(dir / "late.json", "fault_dropped"), 0u);
  EXPECT_GT(used, 0u);
  EXPECT_EQ(sum_over_nodes(dir / "late.json", "outbox_full"), 0u);  // a block's 4 steps always fit
  EXPECT_LE(std::abs(late - lock), 1.0);
  EXPECT_GE(none - late, 2.0);  // attenuation in dB is negative: lower is better
}

TEST(Cluster, LatestWithLossyLateLinksE1NearLockstep) {
  // E1 through latest (drop 0.3, delay 4), paced at 1/16 of real time (a
  // combine step per millisecond), against lockstep. Blocks of 8 frames: a
  // node publishes and combines a block's steps together, so a neighbour's
  // estimate is up to a block plus the delay old at a combine, and an old
  // estimate slows the network's convergence (docs/networking.md).
  const std::size_t frames = 2000;
  ScratchDir dir;
  const E1Case e1 = e1_case(frames);
  write_wav(dir / "in.wav", 2 * kE1Nodes, 16000, SF_FORMAT_DOUBLE, e1.planar);
  write_text(dir / "lock.toml", e1_config("f64", base_port(0), "", 8));
  write_text(dir / "late.toml",
             e1_config("f64", base_port(0),
                       "sync = \"latest\"\nmax_staleness = 8\ndrop = 0.3\ndelay = 4\npace = 0.0625\n", 8));
  double msd[2] = {0, 0};
  const char* names[2] = {"lock", "late"};
  for (int i = 0; i < 2; ++i) {
    const std::string base = dir / names[i];
    const RunResult r = run_anc({"cluster", "--config", base + ".toml", dir / "in.wav", base + ".wav", "--weights",
                                 base + ".csv", "--json", base + ".json", "--quiet"},
                                dir);
    ASSERT_EQ(r.status, 0) << r.err;
    msd[i] = msd_of(read_text(base + ".csv"), e1);
    ASSERT_GT(msd[i], 0.0);
  }
  const double lock = 10.0 * std::log10(msd[0]), late = 10.0 * std::log10(msd[1]);
  std::printf("E1 MSD: lockstep %.2f dB, latest (drop 0.3, delay 4, paced, blocks of 8) %.2f dB\n", lock, late);
  EXPECT_GT(sum_over_nodes(dir / "late.json", "fault_dropped"), 0u);
  EXPECT_GT(sum_over_nodes(dir / "late.json", "estimates_used"), 0u);
  EXPECT_EQ(sum_over_nodes(dir / "late.json", "outbox_full"), 0u);
  EXPECT_LE(late - lock, 3.0);
}

namespace {

/// The pid of the `anc node` process whose command line holds every one of
/// `words` (as separate arguments), or 0.
pid_t find_process(const std::vector<std::string>& words) {
  DIR* d = ::opendir("/proc");
  if (!d) return 0;
  pid_t found = 0;
  while (dirent* e = ::readdir(d)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
    if (pid <= 0) continue;
    std::string cmd = read_text("/proc/" + std::string(e->d_name) + "/cmdline");
    std::vector<std::string> args;
    for (std::size_t a = 0, b; a < cmd.size(); a = b + 1) {
      b = cmd.find('\0', a);
      if (b == std::string::npos) b = cmd.size();
      args.push_back(cmd.substr(a, b - a));
    }
    bool all = true;
    for (const auto& w : words) all = all && std::find(args.begin(), args.end(), w) != args.end();
    if (all) {
      found = pid;
      break;
    }
  }
  ::closedir(d);
  return found;
}

}  // namespace

TEST(Cluster, AKilledNodeIsLostAndTheOthersComplete) {
  ScratchDir dir;
  write_text(dir / "c.toml", e3_config("f64", 8, base_port(3)));  // case 3 binds nothing elsewhere
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(20000));
  const std::string out = dir / "cluster.wav", json = dir / "s.json", cfg = dir / "c.toml";
  std::vector<std::string> args{ANC_EXE, "cluster", "--config", cfg, dir / "in.wav", out, "--json", json, "--quiet"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t cluster = 0;
  ASSERT_EQ(posix_spawn(&cluster, ANC_EXE, nullptr, nullptr, argv.data(), environ), 0);
  pid_t victim = 0;
  for (int i = 0; i < 200 && !victim; ++i) {  // up to 10 s for node 3 to start
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    victim = find_process({"node", "--node", "3", cfg});
  }
  ASSERT_NE(victim, 0) << "node 3 never started";
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // let it exchange first
  ::kill(victim, SIGKILL);
  int status = 0;
  ::waitpid(cluster, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 4);
  const Audio cl = read_audio(out);
  ASSERT_EQ(cl.frames(), 20000u);
  for (double v : cl.samples) ASSERT_TRUE(std::isfinite(v));
  const anc::Graph g = anc::make_geometric(10, 0.45, 1);
  for (int k = 0; k < 10; ++k) {
    if (k == 3) continue;
    double power = 0.0;
    for (std::size_t t = 15000; t < 20000; ++t) power += cl.at(t, k) * cl.at(t, k);
    EXPECT_GT(power, 0.0) << "node " << k << " has no output at the end";
  }
  const std::string j = read_text(json);
  EXPECT_NE(j.find("\"nodes_lost\""), std::string::npos);
  EXPECT_NE(j.find("\"output\": \"all zeros\""), std::string::npos) << j;  // said, and so:
  for (std::size_t t = 0; t < 20000; ++t) ASSERT_EQ(cl.at(t, 3), 0.0);
  // Its neighbours received from it before the kill, and lost it.
  std::size_t links = 0;
  for (std::size_t q = j.find("\"neighbour\": 3,"); q != std::string::npos; q = j.find("\"neighbour\": 3,", q + 1)) {
    const std::size_t open = j.rfind('{', q), close = j.find('}', q);
    const std::string obj = j.substr(open, close - open);
    const std::size_t r = obj.find("\"received\": ");
    if (r == std::string::npos) continue;  // a lost_neighbours entry
    ++links;
    EXPECT_GT(std::stoull(obj.substr(r + 12)), 0u) << obj;
    EXPECT_NE(obj.find("\"lost\": true"), std::string::npos) << obj;
  }
  EXPECT_EQ(links, g.adjacency[3].size());
}
