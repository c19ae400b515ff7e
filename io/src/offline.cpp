// SPDX-License-Identifier: Apache-2.0
#include "anc/io/offline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "anc/dsp/fir.hpp"
#include "anc/dsp/q15_fir.hpp"
#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/io/outputs.hpp"
#include "anc/io/stream_pipeline.hpp"
#include "anc/version.hpp"

namespace anc::io {
namespace {

using Json = nlohmann::ordered_json;  // keys in the order written
constexpr int kSummarySchema = 1;     // "schema" of summary_json; raise it when a field changes meaning

double db(double ratio) { return 10.0 * std::log10(ratio); }

std::vector<std::string> input_names(std::size_t n, bool with_d, bool shared_x) {
  std::vector<std::string> names;
  if (shared_x) names.emplace_back("x");
  for (std::size_t k = 0; k < n && !shared_x; ++k) names.push_back("x_" + std::to_string(k + 1));
  if (with_d)
    for (std::size_t k = 0; k < n; ++k) names.push_back("d_" + std::to_string(k + 1));
  return names;
}

/// Checks the input against the configuration (channels, rate, length).
void check_input(const RunConfig& rc, const SoundReader& in) {
  const std::size_t n = rc.engine.nodes;
  const std::size_t want = rc.input_channels();
  if (in.channels() != want) {
    const std::string xs =
        rc.coupled() ? "x (the shared reference of the coupled plant)" : "x_1..x_" + std::to_string(n);
    const std::string layout =
        rc.primary.empty() ? xs + ", d_1..d_" + std::to_string(n) : xs + "; d is synthesized from paths.primary";
    throw std::runtime_error(in.path() + ": has " + std::to_string(in.channels()) +
                             " channel(s), but network.nodes = " + std::to_string(n) + " needs " +
                             std::to_string(want) + " (" + layout + ")");
  }
  if (rc.sample_rate && std::abs(*rc.sample_rate - in.sample_rate()) > 1e-9) {
    char want_hz[32];
    std::snprintf(want_hz, sizeof want_hz, "%.10g", *rc.sample_rate);  // 16000.4 stays 16000.4
    throw std::runtime_error(in.path() + ": sample rate " + std::to_string(in.sample_rate()) +
                             " Hz differs from audio.sample_rate = " + want_hz + " in " + rc.source);
  }
  if (in.frames() <= 0) throw std::runtime_error(in.path() + ": empty file (no audio frames)");
}

/// Every destination checked before any work: none is an input, the
/// configuration or another output; none is a directory or device (the JSON
/// summary may go to a device or FIFO, written directly).
void check_job_files(const RunConfig& rc, const OfflineJob& job) {
  std::vector<NamedPath> inputs = {{job.input, "input"}, {rc.source, "configuration"}};
  for (const auto& [path, key] : rc.taps_files) inputs.push_back({path, key + " (taps file)"});
  const NamedPath outputs[] = {
      {job.output, "output"}, {job.anti_noise, "anti-noise output"}, {job.json, "JSON summary", true}};
  check_outputs(inputs, outputs);
}

/// Samples in flight in the pipeline's rings, about (the depth is cut for
/// large blocks).
constexpr std::size_t kRingSamples = std::size_t{1} << 24;

/// Frames per Engine::process call: about 2^24 multiply-adds (tens of
/// milliseconds), so a cancel is seen well within a second.
std::size_t chunk_frames(const RunConfig& rc) {
  const std::uint64_t work = std::max<std::uint64_t>(1, work_per_frame(rc));
  return static_cast<std::size_t>(std::clamp<std::uint64_t>((std::uint64_t{1} << 24) / work, 1, rc.block_size));
}

/// paths.primary row of node k in Q15; a tap outside [−1, 1) is an error
/// naming the key (the loader reports it first, at load time).
std::vector<std::int16_t> primary_taps_q15(const RunConfig& rc, std::size_t k) {
  const bool shared = rc.primary.size() == 1;
  const auto& row = shared ? rc.primary[0] : rc.primary[k];
  std::vector<std::int16_t> q(row.size());
  for (std::size_t i = 0; i < row.size(); ++i) {
    bool ok = std::isfinite(row[i]);
    q[i] = dsp::to_q15(row[i], ok);
    if (!ok)
      throw std::runtime_error(rc.source + ": paths.primary" + (shared ? "" : " (node " + std::to_string(k) + ")") +
                               ": tap " + std::to_string(i) + " (" + std::to_string(row[i]) +
                               ") does not fit Q15 [-1, 1) for filter.kernel = \"q15\"; scale the path");
  }
  return q;
}

/// Primary path d = P ∗ x per node, synthesized into the d rows of a block
/// when the configuration has paths.primary (set-up allocates the taps and
/// states). Float kernels: dsp::Fir<S>; Q15: the Q15 FIR (taps checked to
/// fit Q15). The FIRs point into the vectors: not copyable or movable.
template <class S>
struct PrimaryPaths {
  using PrimaryFir = std::conditional_t<std::is_floating_point_v<S>, dsp::Fir<S>, dsp::FirQ15>;

  explicit PrimaryPaths(const RunConfig& rc)
      : n(rc.engine.nodes), refs(rc.coupled() ? 1 : rc.engine.nodes), source(rc.source) {
    if (rc.primary.empty()) return;
    for (std::size_t k = 0; k < n; ++k) {
      const auto& row = rc.primary.size() == 1 ? rc.primary[0] : rc.primary[k];
      if constexpr (std::is_floating_point_v<S>) {
        taps.emplace_back(row.begin(), row.end());
      } else {
        taps.push_back(primary_taps_q15(rc, k));
      }
      state.emplace_back(PrimaryFir::state_size(row.size()), S{});
    }
    for (std::size_t k = 0; k < n; ++k) fir.emplace_back(taps[k], state[k]);
  }
  PrimaryPaths(const PrimaryPaths&) = delete;
  PrimaryPaths& operator=(const PrimaryPaths&) = delete;

  /// d_k = P_k ∗ x_k (coupled plant: P_k ∗ x) into rows refs..refs+n-1 of the block's input, frames
  /// [at, at + frames) (no-op without paths.primary). Float kernels: a d that
  /// overflows the sample type is an error naming the key.
  void synthesize(PipelineBlock<S>& b, std::size_t at, std::size_t frames) {
    for (std::size_t k = 0; k < fir.size(); ++k) {
      S* d = b.in + (refs + k) * b.stride + at;
      fir[k].process({b.in + (refs == 1 ? 0 : k) * b.stride + at, frames}, {d, frames});
      if constexpr (std::is_floating_point_v<S>) {
        for (std::size_t i = 0; i < frames; ++i)
          if (!std::isfinite(d[i]))
            throw std::runtime_error(source + ": paths.primary: the synthesized d_" + std::to_string(k + 1) +
                                     " is not finite (the path's gain overflows the sample type; scale it)");
      }
    }
  }

  std::size_t n, refs;  // refs: reference rows, n or 1 (coupled plant)
  std::string source;
  std::vector<std::vector<S>> taps, state;
  std::vector<PrimaryFir> fir;
};

/// Σd², Σe² of one node's block, whole and from frame `tail_from` on, with
/// full scale = 1. int16: exact integer sums per block, scaled once.
struct BlockPower {
  double d = 0.0, e = 0.0, tail_d = 0.0, tail_e = 0.0;
};
template <class S>
BlockPower block_power(const S* d, const S* e, std::size_t frames, std::size_t tail_from) {
  BlockPower p;
  if constexpr (std::is_floating_point_v<S>) {
    for (std::size_t i = 0; i < frames; ++i) {
      const auto dv = static_cast<double>(d[i]), ev = static_cast<double>(e[i]);
      p.d += dv * dv;
      p.e += ev * ev;
      if (i >= tail_from) {
        p.tail_d += dv * dv;
        p.tail_e += ev * ev;
      }
    }
  } else {
    std::int64_t sd = 0, se = 0, td = 0, te = 0;
    for (std::size_t i = 0; i < frames; ++i) {
      const std::int64_t dv = d[i] * d[i], ev = e[i] * e[i];
      sd += dv;
      se += ev;
      if (i >= tail_from) {
        td += dv;
        te += ev;
      }
    }
    constexpr double q30 = 1.0 / 1073741824.0;
    p.d = static_cast<double>(sd) * q30;
    p.e = static_cast<double>(se) * q30;
    p.tail_d = static_cast<double>(td) * q30;
    p.tail_e = static_cast<double>(te) * q30;
  }
  return p;
}

/// The d and e power sums per node over the file and its last 10 % (the
/// writer thread's statistics).
struct PowerSums {
  PowerSums(std::size_t nodes, std::size_t ref_rows, std::uint64_t total)
      : n(nodes), refs(ref_rows), d(nodes, 0.0), e(nodes, 0.0), tail_d(nodes, 0.0), tail_e(nodes, 0.0) {
    const std::uint64_t tail_len = std::max<std::uint64_t>(1, (total + 5) / 10);
    tail_start = total - std::min(total, tail_len);
  }

  template <class S>
  void add(const PipelineBlock<S>& b) {
    const std::size_t tail_from =
        position >= tail_start ? 0 : static_cast<std::size_t>(std::min<std::uint64_t>(b.frames, tail_start - position));
    for (std::size_t k = 0; k < n; ++k) {
      const BlockPower p = block_power(b.in + (refs + k) * b.stride, b.out + k * b.stride, b.frames, tail_from);
      d[k] += p.d;
      e[k] += p.e;
      tail_d[k] += p.tail_d;
      tail_e[k] += p.tail_e;
    }
    tail_count += b.frames - tail_from;
    position += b.frames;
  }

  std::size_t n, refs;
  std::vector<double> d, e, tail_d, tail_e;
  std::uint64_t tail_start = 0, position = 0, tail_count = 0;
};

/// The summary of a finished run: the job, the sums, the engine's and the
/// writers' counters.
template <class EngineT>
OfflineSummary make_summary(const RunConfig& rc, const OfflineJob& job, const PowerSums& sums, double wall,
                            const SoundReader& reader, const SoundWriter& out_e, const SoundWriter* out_y,
                            const EngineT& engine) {
  const std::size_t n = rc.engine.nodes;
  OfflineSummary s;
  s.input = job.input;
  s.output = job.output;
  s.anti_noise = job.anti_noise;
  s.kernel = to_string(rc.kernel);
  s.output_format = to_string(job.format);
  s.frames = sums.position;
  s.tail_frames = sums.tail_count;
  s.sample_rate = reader.sample_rate();
  s.nodes = n;
  s.block_size = rc.block_size;
  s.output_limit = rc.engine.watchdog_output_limit;
  s.elapsed_s = wall;
  s.realtime_factor = wall > 0.0 ? (static_cast<double>(sums.position) / s.sample_rate) / wall : 0.0;
  const double inv = sums.position ? 1.0 / static_cast<double>(sums.position) : 0.0;
  const double inv_tail = sums.tail_count ? 1.0 / static_cast<double>(sums.tail_count) : 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    NodeSummary ns;
    ns.d_power = sums.d[k] * inv;
    ns.e_power = sums.e[k] * inv;
    ns.d_power_tail = sums.tail_d[k] * inv_tail;
    ns.e_power_tail = sums.tail_e[k] * inv_tail;
    ns.watchdog_resets = engine.watchdog_resets(k);
    ns.clipped_e = out_e.clipped(k);
    ns.clipped_y = out_y ? out_y->clipped(k) : 0;
    ns.nonfinite = out_e.nonfinite(k) + (out_y ? out_y->nonfinite(k) : 0);
    ns.limited = engine.limited_samples(k);
    if constexpr (std::is_same_v<EngineT, EngineQ15>) {
      // Input channels: x_1..x_N then d_1..d_N, or the coupled plant's one x then d_1..d_N.
      const std::size_t refs = rc.coupled() ? 1 : n;
      const std::size_t x_clipped = rc.coupled() ? (k == 0 ? reader.clipped(0) : 0) : reader.clipped(k);
      ns.clipped_in = x_clipped + (rc.primary.empty() ? reader.clipped(refs + k) : 0);
      ns.saturated = engine.saturations(k);
    }
    s.node.push_back(ns);
  }
  return s;
}

/// One kernel's run: S is the I/O sample type, EngineT the engine on it:
/// <float, Engine<float>>, <double, Engine<double>>, <int16_t, EngineQ15>.
/// With int16 nothing on the per-sample path is floating point: the reader
/// yields int16, the Q15 FIR synthesizes d, EngineQ15 runs, the writer takes
/// int16 (the statistics are exact integer sums per block).
template <class S, class EngineT>
OfflineSummary run_kernel(const RunConfig& rc, const OfflineJob& job, std::unique_ptr<EngineT> engine) {
  const std::size_t n = rc.engine.nodes;
  const bool synth_d = !rc.primary.empty();
  const bool want_y = !job.anti_noise.empty();
  const std::size_t refs = rc.coupled() ? 1 : n;  // reference rows of a block: x_1..x_N, or the shared x
  if (rc.room && rc.engine.secondary_matrix.empty())
    throw std::logic_error("offline: the [room] of " + rc.source + " was not resolved into paths");

  check_job_files(rc, job);
  SoundReader reader(job.input);
  check_input(rc, reader);
  reader.set_channel_names(input_names(n, !synth_d, rc.coupled()));
  reader.reserve(rc.block_size);

  const int out_format =
      output_format(reader.format(), job.format, job.output, n, reader.sample_rate(), reader.frames());
  SoundWriter out_e(job.output, n, reader.sample_rate(), out_format);
  out_e.reserve(rc.block_size);
  std::optional<SoundWriter> out_y;
  if (want_y) {
    const int yf = output_format(reader.format(), job.format, job.anti_noise, n, reader.sample_rate(), reader.frames());
    out_y.emplace(job.anti_noise, n, reader.sample_rate(), yf);
    out_y->reserve(rc.block_size);
  }
  PrimaryPaths<S> primary(rc);

  PipelineShape shape;
  shape.in_channels = refs + n;  // d rows are filled by the reader or synthesized
  shape.out_channels = want_y ? 2 * n : n;
  shape.block_frames = rc.block_size;
  // Fewer blocks in flight when they are large (memory stays near kRingSamples).
  const std::size_t per_block = (shape.in_channels + shape.out_channels) * rc.block_size;
  shape.depth = std::clamp<std::size_t>(kRingSamples / per_block, 2, std::max<std::size_t>(2, job.depth));
  StreamPipeline<S> pipe(shape);
  const std::size_t chunk = chunk_frames(rc);

  const auto total = static_cast<std::uint64_t>(reader.frames());
  PowerSums sums(n, refs, total);
  const auto read = [&](PipelineBlock<S>& b) { return reader.read(b.in, b.stride, b.stride); };
  // The engine on sub-blocks of at most `chunk` frames, the cancel flag seen
  // between them (the pipeline itself sees it only between blocks).
  const auto process = [&](PipelineBlock<S>& b) {
    for (std::size_t at = 0; at < b.frames; at += chunk) {
      if (job.cancel && job.cancel->load(std::memory_order_relaxed)) throw PipelineCancelled();
      const std::size_t frames = std::min(chunk, b.frames - at);
      primary.synthesize(b, at, frames);
      BlockIo<S> io;
      io.frames = frames;
      io.x = {b.in + at, b.stride};
      io.d = {b.in + refs * b.stride + at, b.stride};
      io.e = {b.out + at, b.stride};
      if (want_y) io.y = {b.out + n * b.stride + at, b.stride};
      engine->process(io);
    }
  };
  const auto write = [&](const PipelineBlock<S>& b) {
    sums.add(b);
    out_e.write(b.out, b.stride, b.frames);
    if (want_y) out_y->write(b.out + n * b.stride, b.stride, b.frames);
  };

  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const auto monitor = [&](std::uint64_t done) {
    if (!job.progress) return;
    OfflineProgress p;
    p.frames_done = done;
    p.frames_total = total;
    p.sample_rate = reader.sample_rate();
    p.elapsed_s = elapsed();
    job.progress(p);
  };
  pipe.run(read, process, write, monitor, job.cancel);
  const double wall = elapsed();

  // Every output complete under its temporary name (a write error throws
  // here), then all renamed together.
  out_e.finish();
  if (out_y) out_y->finish();
  OfflineSummary s = make_summary(rc, job, sums, wall, reader, out_e, out_y ? &*out_y : nullptr, *engine);
  if (job.floors) s.floors = job.floors();
  std::optional<TempFile> json;
  if (!job.json.empty()) {
    json.emplace(job.json, true);
    json->write_all(summary_json(s));
  }
  TempFile* files[] = {&out_e.file(), out_y ? &out_y->file() : nullptr, json ? &*json : nullptr};
  publish_all(files);
  return s;
}

/// JSON has no Inf/NaN: an undefined value (e.g. 0 dB of silence) is null.
/// Finite values keep 10 significant digits.
Json json_number(double v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return std::strtod(buf, nullptr);
}

std::string fmt_db(double v) {
  char buf[32];
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

/// The floors under the summary table: per node and for the network.
std::string floor_table(const FloorSummary& f) {
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line,
                "Wiener floors (the best controllers of these lengths can reach through the plant), from frames "
                "%llu..%llu (%llu frames, %.2f s to compute):\n",
                static_cast<unsigned long long>(f.first_frame),
                static_cast<unsigned long long>(f.first_frame + f.frames - (f.frames ? 1 : 0)),
                static_cast<unsigned long long>(f.frames), f.seconds);
  o << line;
  std::snprintf(line, sizeof line, "%7s %15s %18s\n", "node", "own [dB]", "common [dB]");
  o << line;
  for (std::size_t k = 0; k < f.own_db.size(); ++k) {
    std::snprintf(line, sizeof line, "%7zu %15s %18s\n", k + 1, fmt_db(f.own_db[k]).c_str(),
                  fmt_db(f.common_db[k]).c_str());
    o << line;
  }
  std::snprintf(line, sizeof line, "%7s %15s %18s\n", "network", fmt_db(f.own_network_db).c_str(),
                fmt_db(f.common_network_db).c_str());
  o << line;
  o << "own: each node's best controller (non-cooperative, network.combination = \"none\"); common: the one "
       "controller shared by all nodes (what diffusion converges to at best)\n";
  return o.str();
}

Json floor_json(const FloorSummary& f) {
  Json j;
  j["first_frame"] = f.first_frame;
  j["frames"] = f.frames;
  j["elapsed_s"] = json_number(f.seconds);
  j["own_db"] = json_number(f.own_network_db);
  j["common_db"] = json_number(f.common_network_db);
  Json nodes = Json::array();
  for (std::size_t k = 0; k < f.own_db.size(); ++k)
    nodes.push_back(
        {{"node", k + 1}, {"own_db", json_number(f.own_db[k])}, {"common_db", json_number(f.common_db[k])}});
  j["node"] = std::move(nodes);
  j["warning"] = f.differ() ? Json(f.warning()) : Json(nullptr);
  return j;
}

}  // namespace

std::string FloorSummary::warning() const {
  if (!differ()) return {};
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "the nodes need different controllers; diffusion can at best reach %.1f dB here, non-cooperative "
                "%.1f dB (try network.combination = \"none\" or filter.algorithm = \"adfxlms\")",
                common_network_db, own_network_db);
  return buf;
}

double NodeSummary::attenuation_db() const { return db(e_power / d_power); }
double NodeSummary::attenuation_tail_db() const { return db(e_power_tail / d_power_tail); }

double OfflineSummary::attenuation_db() const {
  double e = 0.0, d = 0.0;
  for (const auto& k : node) e += k.e_power, d += k.d_power;
  return db(e / d);
}
double OfflineSummary::attenuation_tail_db() const {
  double e = 0.0, d = 0.0;
  for (const auto& k : node) e += k.e_power_tail, d += k.d_power_tail;
  return db(e / d);
}
std::uint64_t OfflineSummary::watchdog_resets() const {
  std::uint64_t r = 0;
  for (const auto& k : node) r += k.watchdog_resets;
  return r;
}
std::uint64_t OfflineSummary::clipped_input() const {
  std::uint64_t c = 0;
  for (const auto& k : node) c += k.clipped_in;
  return c;
}
std::uint64_t OfflineSummary::saturated() const {
  std::uint64_t c = 0;
  for (const auto& k : node) c += k.saturated;
  return c;
}
std::uint64_t OfflineSummary::nonfinite() const {
  std::uint64_t c = 0;
  for (const auto& k : node) c += k.nonfinite;
  return c;
}
std::uint64_t OfflineSummary::limited() const {
  std::uint64_t c = 0;
  for (const auto& k : node) c += k.limited;
  return c;
}
std::uint64_t OfflineSummary::clipped() const {
  std::uint64_t c = 0;
  for (const auto& k : node) c += k.clipped_e + k.clipped_y;
  return c;
}

OfflineSummary process_offline(const RunConfig& rc, const OfflineJob& job) {
  switch (rc.kernel) {
    case Kernel::f32:
      return run_kernel<float>(rc, job, std::make_unique<Engine<float>>(rc.engine));
    case Kernel::f64:
      return run_kernel<double>(rc, job, std::make_unique<Engine<double>>(rc.engine));
    case Kernel::q15: {
      EngineConfig c = rc.engine;
      c.q15_post_shift = rc.post_shift;  // [filter] post_shift
      std::unique_ptr<EngineQ15> engine;
      try {
        engine = std::make_unique<EngineQ15>(c);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(rc.source + ": " + e.what());  // the message names the key
      }
      return run_kernel<std::int16_t>(rc, job, std::move(engine));
    }
  }
  throw std::logic_error("unknown kernel");
}

std::string summary_table(const OfflineSummary& s) {
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line,
                "%s -> %s: %zu nodes, kernel %s, %llu frames at %.0f Hz (%.2f s), %.2f s wall, %.1fx real time\n",
                s.input.c_str(), s.output.c_str(), s.nodes, s.kernel.c_str(), static_cast<unsigned long long>(s.frames),
                s.sample_rate, static_cast<double>(s.frames) / s.sample_rate, s.elapsed_s, s.realtime_factor);
  o << line;
  std::snprintf(line, sizeof line, "%7s %12s %12s %12s %14s %9s %9s\n", "node", "d [dB]", "e [dB]", "atten [dB]",
                "last 10% [dB]", "watchdog", "clipped");
  o << line;
  double sd = 0.0, se = 0.0;
  for (std::size_t k = 0; k < s.node.size(); ++k) {
    const auto& n = s.node[k];
    sd += n.d_power;
    se += n.e_power;
    std::snprintf(line, sizeof line, "%7zu %12s %12s %12s %14s %9u %9llu\n", k + 1, fmt_db(db(n.d_power)).c_str(),
                  fmt_db(db(n.e_power)).c_str(), fmt_db(n.attenuation_db()).c_str(),
                  fmt_db(n.attenuation_tail_db()).c_str(), n.watchdog_resets,
                  static_cast<unsigned long long>(n.clipped_e) + n.clipped_y);
    o << line;
  }
  const double nn = s.node.empty() ? 1.0 : static_cast<double>(s.node.size());
  std::snprintf(line, sizeof line, "%7s %12s %12s %12s %14s %9llu %9llu\n", "network", fmt_db(db(sd / nn)).c_str(),
                fmt_db(db(se / nn)).c_str(), fmt_db(s.attenuation_db()).c_str(),
                fmt_db(s.attenuation_tail_db()).c_str(), static_cast<unsigned long long>(s.watchdog_resets()),
                static_cast<unsigned long long>(s.clipped()));
  o << line;
  if (s.kernel == to_string(Kernel::q15)) {
    std::snprintf(line, sizeof line,
                  "q15: %llu input sample(s) clipped converting to int16, %llu sample(s) with y or e saturated\n",
                  static_cast<unsigned long long>(s.clipped_input()), static_cast<unsigned long long>(s.saturated()));
    o << line;
  }
  if (s.floors) o << floor_table(*s.floors);
  return o.str();
}

std::string summary_json(const OfflineSummary& s) {
  Json j;
  j["schema"] = kSummarySchema;
  j["version"] = kVersion;
  j["input"] = s.input;
  j["output"] = s.output;
  j["anti_noise"] = s.anti_noise.empty() ? Json(nullptr) : Json(s.anti_noise);
  j["kernel"] = s.kernel;
  j["output_format"] = s.output_format;
  j["nodes"] = s.nodes;
  j["block_size"] = s.block_size;
  j["sample_rate"] = json_number(s.sample_rate);
  j["frames"] = s.frames;
  j["tail_frames"] = s.tail_frames;
  j["elapsed_s"] = json_number(s.elapsed_s);
  j["realtime_factor"] = json_number(s.realtime_factor);
  j["attenuation_db"] = json_number(s.attenuation_db());
  j["attenuation_tail_db"] = json_number(s.attenuation_tail_db());
  j["watchdog_resets"] = s.watchdog_resets();
  j["clipped"] = s.clipped();
  j["clipped_input"] = s.clipped_input();
  j["saturated"] = s.saturated();
  j["output_limit"] = json_number(s.output_limit);
  j["limited"] = s.limited();
  Json nodes = Json::array();
  for (std::size_t k = 0; k < s.node.size(); ++k) {
    const auto& n = s.node[k];
    nodes.push_back({{"node", k + 1},
                     {"d_power", json_number(n.d_power)},
                     {"e_power", json_number(n.e_power)},
                     {"attenuation_db", json_number(n.attenuation_db())},
                     {"d_power_tail", json_number(n.d_power_tail)},
                     {"e_power_tail", json_number(n.e_power_tail)},
                     {"attenuation_tail_db", json_number(n.attenuation_tail_db())},
                     {"watchdog_resets", n.watchdog_resets},
                     {"clipped_e", n.clipped_e},
                     {"clipped_y", n.clipped_y},
                     {"clipped_in", n.clipped_in},
                     {"saturated", n.saturated},
                     {"limited", n.limited}});
  }
  j["node"] = std::move(nodes);
  j["floors"] = s.floors ? floor_json(*s.floors) : Json(nullptr);
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";  // a non-UTF-8 path: U+FFFD
}

}  // namespace anc::io
