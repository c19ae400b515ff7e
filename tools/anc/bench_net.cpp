// SPDX-License-Identifier: Apache-2.0
// `anc bench --transport zeromq`: the cost of networked nodes (SPEC §13) on
// this machine. For each combine_every, an E3-sized network (N nodes,
// geometric radius 0.45, Metropolis, M1 = 16, M2 = 8, Δ = 2, primary 16 and
// secondary 8 taps, f32) on --seconds of 16 kHz noise is run twice from the
// same configuration file: `anc process` (one process, the default
// optimized path) and `anc cluster` (one `anc node` process per node,
// lockstep over ZeroMQ on 127.0.0.1). Prints, per run, the lockstep
// exchange round pooled over every node (the time a node is blocked waiting
// for its neighbours' estimates of a step, and the period from one step to
// the next), p50/p99/max in µs, and both real-time factors (wall time of
// the whole command: start-up, file I/O and the start-up barrier included)
// with their ratio.
#include <sys/wait.h>
#include <unistd.h>

#include <spawn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <sndfile.h>
#include <nlohmann/json.hpp>

#include "anc/io/sound_file.hpp"
#include "bench_net.hpp"

extern char** environ;

namespace anc::cli {
namespace {

namespace fs = std::filesystem;

std::string random_path(std::mt19937_64& rng, int taps, double decay) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> p(static_cast<std::size_t>(taps));
  double energy = 0.0;
  for (int i = 0; i < taps; ++i) {
    p[static_cast<std::size_t>(i)] = g(rng) * std::exp(-decay * i);
    energy += p[static_cast<std::size_t>(i)] * p[static_cast<std::size_t>(i)];
  }
  std::ostringstream s;
  s.precision(17);
  s << "[";
  for (int i = 0; i < taps; ++i) s << (i ? ", " : "") << p[static_cast<std::size_t>(i)] / std::sqrt(energy);
  s << "]";
  return s.str();
}

int run_child(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start " + args[0]);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

/// Pooled histogram [[µs, count], …] → p50, p99, max.
struct Pct {
  double p50 = 0, p99 = 0, max = 0;
  std::uint64_t count = 0;
};
Pct percentiles(const std::map<std::uint64_t, std::uint64_t>& h) {
  Pct p;
  for (const auto& [v, c] : h) p.count += c;
  if (!p.count) return p;
  const auto at = [&](double q) {
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(p.count)));
    std::uint64_t seen = 0;
    for (const auto& [v, c] : h) {
      seen += c;
      if (seen >= std::max<std::uint64_t>(rank, 1)) return static_cast<double>(v);
    }
    return static_cast<double>(h.rbegin()->first);
  };
  p.p50 = at(0.5);
  p.p99 = at(0.99);
  p.max = static_cast<double>(h.rbegin()->first);
  return p;
}

}  // namespace

void run_bench_zeromq(const NetBenchOptions& o) {
  std::error_code ec;
  const std::string exe = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find the anc executable (/proc/self/exe)");
  std::string tmpl = (fs::temp_directory_path() / "anc-bench-net-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a scratch folder");
  const fs::path dir = tmpl;
  struct Cleanup {
    fs::path d;
    ~Cleanup() {
      std::error_code e;
      fs::remove_all(d, e);
    }
  } cleanup{dir};

  const std::size_t n = o.nodes;
  const int rate = 16000;
  const auto frames = static_cast<std::size_t>(o.seconds * rate);
  {  // x_1..x_N, white, per-node variance in [0.5, 1.5] (E3), d from paths.primary
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> var(0.5, 1.5);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<float> x(n * frames);
    for (std::size_t k = 0; k < n; ++k) {
      const double sd = 0.1 * std::sqrt(var(rng));
      for (std::size_t t = 0; t < frames; ++t) x[k * frames + t] = static_cast<float>(sd * g(rng));
    }
    io::SoundWriter w((dir / "in.wav").string(), n, rate, SF_FORMAT_WAV | SF_FORMAT_FLOAT);
    w.reserve(frames);
    w.write(x.data(), frames, frames);
    w.commit();
  }
  const int port = 10000 + 24 * static_cast<int>(::getpid() % 900);
  std::printf(
      "transport: zeromq lockstep over 127.0.0.1, %zu node processes, %.1f s of 16 kHz audio, E3 sizes "
      "(M1 16, M2 8, delta 2), f32, block %zu\n",
      n, o.seconds, o.block);
  std::printf("%-6s %-8s | %-26s | %-26s | %-14s %-14s %s\n", "nodes", "combine", "wait for neighbours us",
              "step period us", "cluster RTF", "process RTF", "ratio");
  std::printf("%-6s %-8s | %8s %8s %8s | %8s %8s %8s |\n", "", "every", "p50", "p99", "max", "p50", "p99", "max");
  for (const std::size_t every : o.combine_every) {
    std::mt19937_64 rng(3);
    std::ostringstream c;
    c << "[audio]\nblock_size = " << o.block << "\n[rates]\ndecimation = 2\n"
      << "[network]\nnodes = " << n << "\ntopology = \"geometric\"\nradius = 0.45\nseed = 1\n"
      << "combination = \"metropolis\"\ncombine_every = " << every << "\n"
      << "[filter]\nkernel = \"f32\"\nfast_taps = 16\nslow_taps = 8\nmu_fast = 0.005\nmu_slow = 0.005\n"
      << "[paths]\nprimary = " << random_path(rng, 16, 0.2) << "\nsecondary = " << random_path(rng, 8, 0.3) << "\n"
      << "[transport]\nkind = \"zeromq\"\nbase_port = " << port << "\ntimeout_ms = 5000\n";
    const std::string cfg = (dir / "c.toml").string(), in = (dir / "in.wav").string();
    {
      std::ofstream f(cfg);
      f << c.str();
    }
    const auto timed = [&](const std::vector<std::string>& args) {
      const auto t0 = std::chrono::steady_clock::now();
      const int st = run_child(args);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (st != 0) throw std::runtime_error("bench: " + args[1] + " failed with status " + std::to_string(st));
      return o.seconds / s;
    };
    const double rtf_process = timed({exe, "process", "--config", cfg, in, (dir / "p.wav").string(), "--quiet"});
    const std::string json = (dir / "s.json").string();
    const double rtf_cluster =
        timed({exe, "cluster", "--config", cfg, in, (dir / "c.wav").string(), "--quiet", "--json", json});
    std::ifstream jf(json);
    const nlohmann::json j = nlohmann::json::parse(jf);
    std::map<std::uint64_t, std::uint64_t> wait, period;
    for (const auto& node : j["transport"]) {
      if (!node.contains("rounds")) continue;
      for (const auto& e : node["rounds"]["wait_us"]) wait[e[0].get<std::uint64_t>()] += e[1].get<std::uint64_t>();
      for (const auto& e : node["rounds"]["period_us"]) period[e[0].get<std::uint64_t>()] += e[1].get<std::uint64_t>();
    }
    const Pct w = percentiles(wait), p = percentiles(period);
    std::printf("%-6zu %-8zu | %8.0f %8.0f %8.0f | %8.0f %8.0f %8.0f | %-14.2f %-14.2f %.3f\n", n, every, w.p50, w.p99,
                w.max, p.p50, p.p99, p.max, rtf_cluster, rtf_process, rtf_cluster / rtf_process);
    std::fflush(stdout);
  }
}

}  // namespace anc::cli
