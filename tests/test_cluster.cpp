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
// - every node received estimates (the exchange happened: with
//   combination = none the residual differs by far more than the bound);
// - a mismatched configuration between nodes is refused at start-up.
//
// Ports: a block of 16 per case from 20000 + 160·(pid mod 2000), so that
// parallel runs do not collide. Labelled `multiprocess`: the sanitizer
// stage leaves it out.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "anc_cli.hpp"

using namespace anc_test;

namespace {

int base_port(int case_index) { return 20000 + 160 * static_cast<int>(::getpid() % 200) + 16 * case_index; }

std::string e3_config(const std::string& kernel, int combine_every, int port, const std::string& combination = "metropolis",
                      double mu = 0.005) {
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
    << "[filter]\nkernel = \"" << kernel << "\"\nlayout = \"reference\"\nfast_taps = 16\nslow_taps = 8\n"
    << "mu_fast = " << mu << "\nmu_slow = 0.005\n"
    << "[paths]\nprimary = " << path(16, 0.2) << "\nsecondary = " << path(8, 0.3) << "\n"
    << "[transport]\nkind = \"zeromq\"\nbase_port = " << port << "\ntimeout_ms = 5000\n";
  return c.str();
}

/// x_1..x_10, white with per-node variance in [0.5, 1.5].
std::vector<double> e3_input(std::size_t frames) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> var(0.5, 1.5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(10 * frames);
  for (std::size_t k = 0; k < 10; ++k) {
    const double sd = std::sqrt(var(rng));
    for (std::size_t t = 0; t < frames; ++t) x[k * frames + t] = 0.5 * sd * g(rng);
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

Outcome run_both(const std::string& config, std::size_t frames) {
  ScratchDir dir;
  write_text(dir / "c.toml", config);
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(frames));
  const RunResult p = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "single.wav", "--quiet"}, dir);
  EXPECT_EQ(p.status, 0) << p.err;
  const RunResult c =
      run_anc({"cluster", "--config", dir / "c.toml", dir / "in.wav", dir / "cluster.wav", "--json", dir / "s.json"}, dir);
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

TEST(Cluster, LockstepEqualsOneProcessE3F64CombineEvery16) {
  const Outcome o = run_both(e3_config("f64", 16, base_port(0)), 20000);
  if (o.single.samples.empty()) return;
  const double r = relative_rms(o.cluster, o.single);
  std::printf("E3 f64 combine_every 16: relative RMS %.3g\n", r);
  EXPECT_LE(r, 1e-12);
  expect_received(o.json);
}

TEST(Cluster, LockstepEqualsOneProcessE3F64CombineEvery1) {
  const Outcome o = run_both(e3_config("f64", 1, base_port(1)), 4000);
  if (o.single.samples.empty()) return;
  const double r = relative_rms(o.cluster, o.single);
  std::printf("E3 f64 combine_every 1: relative RMS %.3g\n", r);
  EXPECT_LE(r, 1e-12);
  expect_received(o.json);
}

TEST(Cluster, LockstepEqualsOneProcessE3F32) {
  const Outcome o = run_both(e3_config("f32", 16, base_port(2)), 20000);
  if (o.single.samples.empty()) return;
  const double r = relative_rms(o.cluster, o.single);
  std::printf("E3 f32 combine_every 16: relative RMS %.3g\n", r);
  EXPECT_LE(r, 1e-6);
  // The bound means something: the non-cooperative network is far from it.
  ScratchDir dir;
  write_text(dir / "none.toml", e3_config("f32", 16, base_port(3), "none"));
  write_wav(dir / "in.wav", 10, 16000, SF_FORMAT_DOUBLE, e3_input(20000));
  const RunResult p = run_anc({"process", "--config", dir / "none.toml", dir / "in.wav", dir / "none.wav", "--quiet"}, dir);
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_GT(relative_rms(read_audio(dir / "none.wav"), o.single), 1e-3);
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
    std::vector<std::string> args{ANC_EXE, "node", "--config", dir / "b.toml", "--node", std::to_string(k),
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
