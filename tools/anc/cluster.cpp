// SPDX-License-Identifier: Apache-2.0
// `anc cluster`: every node of the network as its own `anc node` process on
// this machine, exchanging over [transport] (SPEC §13).
//   anc cluster --config C.toml IN.wav OUT.wav [--anti-noise Y.wav] [--json S.json] [--quiet]
//               [--weights W.csv [--weights-every S]]
// Starts one child per node (outputs in a scratch folder beside OUT), waits
// for them, and assembles the same N-channel outputs and summary (text and
// JSON) as `anc process`, plus per-node transport statistics; --weights
// gathers every node's weights (anc node --weights) into one CSV. A node
// stopped by fault injection leaves its channel with what it produced and
// zeros after; a node killed by a signal never finished its output file, so
// its channel is all zeros (said on stderr and in the JSON).
// Exit status: 0 success, 1 bad input or a node failed, 4 completed with
// nodes lost (named on stderr and in the JSON), 130 interrupted (every child
// is stopped; nothing is written).
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"
#include "anc/io/sound_file.hpp"
#include "commands.hpp"
#include "node_common.hpp"

extern char** environ;

namespace anc::cli {
namespace {

namespace fs = std::filesystem;

struct ClusterOptions {
  std::string config, input, output, anti_noise, json, weights;
  std::uint64_t weights_every = 0;
  bool quiet = false;
};

/// Every node's weights file into one CSV, rows ordered by (step, node).
void gather_weights(const std::vector<std::string>& parts, const std::string& out) {
  struct Line {
    std::uint64_t step;
    std::size_t node, index;
    std::string text;
  };
  std::vector<Line> lines;
  std::string header;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    std::ifstream f(parts[k]);
    if (!f) continue;  // the node died before writing it
    std::string line;
    if (!std::getline(f, line)) continue;
    header = line;
    while (std::getline(f, line)) {
      const std::size_t a = line.find(',');
      lines.push_back({std::stoull(line.substr(a + 1)), k, lines.size(), line});
    }
  }
  std::sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) {
    if (a.step != b.step) return a.step < b.step;
    return a.node != b.node ? a.node < b.node : a.index < b.index;
  });
  const std::string tmp = out + ".tmp";
  {
    std::ofstream f(tmp);
    f << header << "\n";
    for (const Line& l : lines) f << l.text << "\n";
    if (!f) throw std::runtime_error(out + ": cannot write");
  }
  if (std::rename(tmp.c_str(), out.c_str()) != 0) throw std::runtime_error(out + ": cannot rename into place");
}

std::atomic<bool> g_stop{false};
extern "C" void anc_cluster_on_signal(int) { g_stop.store(true); }

/// The scratch folder beside the output, removed with its contents.
struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& output) {
    const fs::path parent = fs::absolute(output).parent_path();
    std::string tmpl = (parent / ".anc-cluster-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error(output + ": cannot create a scratch folder beside it");
    dir = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string operator/(const std::string& name) const { return (dir / name).string(); }
};

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start " + args[0]);
  return pid;
}

struct Child {
  pid_t pid = 0;
  int status = 0;
  bool done = false;
};

/// Waits for every child; on Ctrl-C stops them all. Returns false when
/// interrupted.
bool wait_all(std::vector<Child>& kids) {
  std::size_t left = kids.size();
  bool stopped = false;
  while (left) {
    if (g_stop.load() && !stopped) {
      for (auto& c : kids)
        if (!c.done) ::kill(c.pid, SIGTERM);
      stopped = true;
    }
    for (auto& c : kids) {
      if (c.done) continue;
      int st = 0;
      if (::waitpid(c.pid, &st, WNOHANG) == c.pid) {
        c.status = st;
        c.done = true;
        --left;
      }
    }
    if (left) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return !stopped;
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the anc executable (/proc/self/exe)");
  return p.string();
}

/// Copies each node's mono file into channel k of an N-channel file; a
/// shorter (or missing) file is padded with zeros.
void assemble(const std::vector<std::string>& parts, const std::string& out, std::uint64_t frames, int rate, int fmt) {
  const std::size_t n = parts.size(), chunk = 4096;
  std::vector<std::unique_ptr<io::SoundReader>> in(n);
  for (std::size_t k = 0; k < n; ++k)
    if (fs::exists(parts[k])) in[k] = std::make_unique<io::SoundReader>(parts[k]);
  io::SoundWriter w(out, n, rate, fmt);
  w.reserve(chunk);
  std::vector<double> buf(n * chunk);
  for (auto& r : in)
    if (r) r->reserve(chunk);
  for (std::uint64_t t = 0; t < frames; t += chunk) {
    const auto len = static_cast<std::size_t>(std::min<std::uint64_t>(chunk, frames - t));
    std::fill(buf.begin(), buf.end(), 0.0);
    for (std::size_t k = 0; k < n; ++k)
      if (in[k]) (void)in[k]->read(buf.data() + k * chunk, chunk, len);
    w.write(buf.data(), chunk, len);
  }
  w.commit();
}

int run_cluster(const ClusterOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string text = read_config_text(o.config);
  const io::RunConfig rc = io::parse_config(text, o.config);
  check_networked(rc, o.config);
  const std::size_t n = rc.engine.nodes;
  std::uint64_t frames = 0;
  int rate = 0, in_format = 0;
  {
    io::SoundReader in(o.input);
    if (in.channels() != rc.input_channels())
      throw std::runtime_error(o.input + ": " + std::to_string(in.channels()) + " channels, the configuration needs " +
                               std::to_string(rc.input_channels()));
    frames = static_cast<std::uint64_t>(std::max<std::int64_t>(in.frames(), 0));
    rate = in.sample_rate();
    in_format = in.format();
  }
  const int fmt = io::output_format(in_format, io::SampleFormat::same, o.output, n, rate);
  Scratch scratch(o.output);
  const std::string exe = self_exe();

  struct sigaction sa{};
  sa.sa_handler = anc_cluster_on_signal;
  ::sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);

  // Paced nodes (transport.pace) share one audio clock: frame 0 at a common
  // instant, after every node has had time to start.
  const std::int64_t start_at =
      rc.transport.pace > 0.0
          ? std::chrono::duration_cast<std::chrono::nanoseconds>(
                (std::chrono::steady_clock::now() + std::chrono::milliseconds(1000 + 100 * static_cast<int>(n)))
                    .time_since_epoch())
                .count()
          : 0;
  std::vector<Child> kids(n);
  std::vector<std::string> e_parts, y_parts, stats, w_parts;
  for (std::size_t k = 0; k < n; ++k) {
    e_parts.push_back(scratch / ("e_" + std::to_string(k) + ".wav"));
    y_parts.push_back(scratch / ("y_" + std::to_string(k) + ".wav"));
    stats.push_back(scratch / ("node_" + std::to_string(k) + ".json"));
    w_parts.push_back(scratch / ("w_" + std::to_string(k) + ".csv"));
    std::vector<std::string> args{exe,     "node",     "--config", o.config, "--node", std::to_string(k),
                                  o.input, e_parts[k], "--stats",  stats[k]};
    if (!o.anti_noise.empty()) {
      args.emplace_back("--anti-noise");
      args.push_back(y_parts[k]);
    }
    if (start_at) {
      args.emplace_back("--start-at");
      args.push_back(std::to_string(start_at));
    }
    if (!o.weights.empty()) {
      args.emplace_back("--weights");
      args.push_back(w_parts[k]);
      if (o.weights_every) {
        args.emplace_back("--weights-every");
        args.push_back(std::to_string(o.weights_every));
      }
    }
    kids[k].pid = spawn(args);
  }
  if (!o.quiet) std::fprintf(stderr, "anc: cluster: %zu node processes started\n", n);
  if (!wait_all(kids)) {
    std::fprintf(stderr, "anc: interrupted; every node stopped, no output written\n");
    return 130;
  }

  // Each node's outcome: finished, died (fault injection or a signal), failed.
  std::vector<nlohmann::json> node_stats(n);
  std::vector<std::size_t> dead;
  std::string failed;
  for (std::size_t k = 0; k < n; ++k) {
    const int st = kids[k].status;
    if (fs::exists(stats[k])) {
      std::ifstream f(stats[k]);
      node_stats[k] = nlohmann::json::parse(f, nullptr, false);
    }
    if (WIFEXITED(st) && WEXITSTATUS(st) == 0) continue;
    if ((WIFEXITED(st) && WEXITSTATUS(st) == 4) || WIFSIGNALED(st)) {
      dead.push_back(k);
      if (WIFSIGNALED(st))
        std::fprintf(stderr, "anc: cluster: node %zu was killed by signal %d; its output channel is all zeros\n", k,
                     WTERMSIG(st));
      continue;
    }
    failed += (failed.empty() ? "" : ", ") + std::to_string(k);
  }
  if (!failed.empty()) throw std::runtime_error("cluster: node(s) " + failed + " failed (see their messages above)");

  assemble(e_parts, o.output, frames, rate, fmt);
  if (!o.anti_noise.empty()) assemble(y_parts, o.anti_noise, frames, rate, fmt);
  if (!o.weights.empty()) gather_weights(w_parts, o.weights);

  io::OfflineSummary s;
  s.input = o.input;
  s.output = o.output;
  s.anti_noise = o.anti_noise;
  s.kernel = io::to_string(rc.kernel);
  s.frames = frames;
  s.sample_rate = rate;
  s.nodes = n;
  s.block_size = rc.block_size;
  s.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.realtime_factor = s.elapsed_s > 0.0 ? static_cast<double>(frames) / rate / s.elapsed_s : 0.0;
  s.node.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const nlohmann::json& j = node_stats[k];
    if (!j.is_object()) continue;
    const double f = std::max(1.0, j.value("frames", 0.0));
    const double tf = std::max(1.0, j.value("tail_frames", 0.0));
    s.node[k].d_power = j.value("sum_d2", 0.0) / f;
    s.node[k].e_power = j.value("sum_e2", 0.0) / f;
    s.node[k].d_power_tail = j.value("sum_d2_tail", 0.0) / tf;
    s.node[k].e_power_tail = j.value("sum_e2_tail", 0.0) / tf;
    s.tail_frames = std::max<std::uint64_t>(s.tail_frames, j.value("tail_frames", std::uint64_t{0}));
  }
  if (!o.quiet) {
    std::fputs(io::summary_table(s).c_str(), stdout);
    std::printf("%-6s %10s %10s %10s %10s %8s %s\n", "node", "sent", "received", "send_full", "rejected", "late",
                "lost neighbours");
    for (std::size_t k = 0; k < n; ++k) {
      const nlohmann::json& j = node_stats[k];
      if (!j.is_object()) {
        std::printf("%-6zu (no statistics: the process died)\n", k);
        continue;
      }
      std::uint64_t rejected = 0;
      for (const auto& [key, v] : j["rejected"].items()) rejected += v.get<std::uint64_t>();
      std::string lost;
      for (const auto& l : j["lost_neighbours"])
        lost += (lost.empty() ? "" : ", ") + std::to_string(l["neighbour"].get<int>()) + "@" +
                std::to_string(l["step"].get<std::uint64_t>());
      std::printf("%-6zu %10llu %10llu %10llu %10llu %8llu %s\n", k,
                  static_cast<unsigned long long>(j.value("sent", std::uint64_t{0})),
                  static_cast<unsigned long long>(j.value("received", std::uint64_t{0})),
                  static_cast<unsigned long long>(j.value("send_full", std::uint64_t{0})),
                  static_cast<unsigned long long>(rejected),
                  static_cast<unsigned long long>(j.value("late", std::uint64_t{0})),
                  lost.empty() ? "-" : lost.c_str());
    }
  }
  if (!o.json.empty()) {
    nlohmann::json j = nlohmann::json::parse(io::summary_json(s));
    nlohmann::json tr = nlohmann::json::array();
    for (std::size_t k = 0; k < n; ++k)
      tr.push_back(node_stats[k].is_object() ? node_stats[k] : nlohmann::json{{"node", k}});
    j["transport"] = tr;
    nlohmann::json lost = nlohmann::json::array();
    for (std::size_t k : dead) {
      const nlohmann::json& st = node_stats[k];
      const int status = kids[k].status;
      lost.push_back({{"node", k},
                      {"frame", st.is_object() ? st.value("frames", std::uint64_t{0}) : 0},
                      {"step", st.is_object() ? st.value("died_at_step", std::int64_t{-1}) : -1},
                      {"signal", WIFSIGNALED(status) ? WTERMSIG(status) : 0},
                      {"output", st.is_object() ? "produced until the frame, zeros after" : "all zeros"}});
    }
    j["nodes_lost"] = lost;
    const std::string tmp = scratch / "summary.json";
    {
      std::ofstream f(tmp);
      f << j.dump(2) << "\n";
      if (!f) throw std::runtime_error(o.json + ": cannot write");
    }
    if (std::rename(tmp.c_str(), o.json.c_str()) != 0) fs::copy_file(tmp, o.json, fs::copy_options::overwrite_existing);
  }
  if (!dead.empty()) {
    std::string names;
    for (std::size_t k : dead) names += (names.empty() ? "" : ", ") + std::to_string(k);
    std::fprintf(stderr, "anc: cluster: completed, node(s) %s lost\n", names.c_str());
    return 4;
  }
  return 0;
}

}  // namespace

void add_cluster(CLI::App& app) {
  auto o = std::make_shared<ClusterOptions>();
  CLI::App* sub =
      app.add_subcommand("cluster", "Every node as its own process over [transport]; the same outputs as anc process");
  sub->add_option("--config", o->config, "TOML configuration file")->required();
  sub->add_option("input", o->input, "Input sound file (x_1..x_N, then d_1..d_N unless paths.primary is set)")
      ->required();
  sub->add_option("output", o->output, "Output sound file: the residual e_1..e_N")->required();
  sub->add_option("--anti-noise", o->anti_noise, "Also write the controller output y_1..y_N to this file");
  sub->add_option("--json", o->json, "Write the summary and the transport statistics as JSON to this file");
  sub->add_flag("--quiet", o->quiet, "No summary tables");
  sub->add_option("--weights", o->weights, "Write every node's weights [w_k; h_k] at the end as CSV");
  sub->add_option("--weights-every", o->weights_every, "Also write them after every S-th combine step")
      ->needs(sub->get_option("--weights"));
  sub->callback([o] {
    const int rc = run_cluster(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace anc::cli
