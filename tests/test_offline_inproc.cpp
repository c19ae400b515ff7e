// SPDX-License-Identifier: Apache-2.0
// anc::io::process_offline called in-process (no CLI), so the whole offline
// pipeline — libsndfile reader thread, Engine::process thread, writer thread —
// also runs under ThreadSanitizer (tools/test builds this in build-tsan).
// The output must equal the engine run directly on the same samples.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/io/config.hpp"
#include "anc/io/offline.hpp"
#include "anc/io/sound_file.hpp"

namespace {

/// Writes `channels` planar channels of `frames` doubles to a float64 WAV.
void write_wav(const std::string& path, const std::vector<double>& planar, std::size_t channels, std::size_t frames) {
  anc::io::SoundWriter w(
      path, channels, 16000,
      anc::io::output_format(0x0007 /* SF_FORMAT_DOUBLE */, anc::io::SampleFormat::same, path, channels, 16000));
  w.write(planar.data(), frames, frames);
  w.commit();
}

/// The largest |e − got| between the engine of rc run directly on (x, d) in
/// one block and the n-channel residual process_offline wrote to `out`.
double max_error_against_the_engine(const anc::io::RunConfig& rc, std::vector<double>& x, std::vector<double>& d,
                                    std::size_t n, std::size_t frames, const std::string& out) {
  std::vector<double> e(n * frames);
  anc::Engine<double> engine(rc.engine);
  anc::BlockIo<double> io;
  io.frames = frames;
  io.x = {x.data(), frames};
  io.d = {d.data(), frames};
  io.e = {e.data(), frames};
  engine.process(io);
  anc::io::SoundReader r(out);
  EXPECT_EQ(r.channels(), n);
  std::vector<double> got(n * frames);
  EXPECT_EQ(r.read(got.data(), frames, frames), frames);
  double max_err = 0.0;
  for (std::size_t i = 0; i < got.size(); ++i) max_err = std::max(max_err, std::abs(got[i] - e[i]));
  return max_err;
}

TEST(OfflineInProcess, StreamsThroughThreeThreadsAndMatchesTheEngine) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("anc-inproc-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::size_t n = 3, frames = 30001;
  const std::string text =
      "[audio]\nblock_size = 50\n[network]\nnodes = 3\n[filter]\nkernel = \"f64\"\nfast_taps = 6\nslow_taps = 3\n"
      "mu_fast = 0.02\nmu_slow = 0.02\n[paths]\nsecondary = [1.0, 0.4]\nprimary = [0.3, 0.8, -0.2]\n";
  const anc::io::RunConfig rc = anc::io::parse_config(text, (dir / "c.toml").string());

  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 0.25);
  std::vector<double> x(n * frames);
  for (double& v : x) v = g(rng);
  const std::string in = (dir / "in.wav").string(), out = (dir / "out.wav").string();
  write_wav(in, x, n, frames);
  anc::io::OfflineJob job;
  job.input = in;
  job.output = out;
  job.depth = 3;  // a short ring: the threads wait on each other often
  const anc::io::OfflineSummary s = anc::io::process_offline(rc, job);
  EXPECT_EQ(s.frames, frames);

  // Reference: d = P ∗ x by a naive convolution, then the engine in one block.
  const std::vector<double> p = {0.3, 0.8, -0.2};
  std::vector<double> d(n * frames, 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t)
      for (std::size_t j = 0; j < p.size() && j <= t; ++j) d[k * frames + t] += p[j] * x[k * frames + t - j];
  // The FIR of the primary path sums in another order than the naive loop.
  EXPECT_LT(max_error_against_the_engine(rc, x, d, n, frames, out), 1e-12);
  fs::remove_all(dir);
}

TEST(OfflineInProcess, CoupledPlantReadsOneSharedReference) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("anc-inproc-c-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::size_t n = 3, frames = 5000;
  // s_lk: 0.8 on the own paths, 0.2·(l + 1) delayed by one on the cross paths.
  std::string m = "[";
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < n; ++k)
      m += std::string(l + k ? ", " : "") +
           (l == k ? "[0.8, 0.1]" : "[0.0, " + std::to_string(0.2 * double(l + 1)) + "]");
  m += "]";
  const std::string text =
      "[audio]\nblock_size = 37\n[network]\nnodes = 3\ntopology = \"full\"\n[filter]\nkernel = \"f64\"\n"
      "algorithm = \"adfxlms\"\nfast_taps = 4\nslow_taps = 2\nmu_fast = 0.02\nmu_slow = 0.02\n[paths]\n"
      "secondary_matrix = " +
      m + "\nprimary = [[0.3, 0.8], [0.5, -0.2], [0.1, 0.6, 0.3]]\n";
  const anc::io::RunConfig rc = anc::io::parse_config(text, (dir / "c.toml").string());
  ASSERT_EQ(rc.input_channels(), 1u);

  std::mt19937_64 rng(12);
  std::normal_distribution<double> g(0.0, 0.25);
  std::vector<double> x(frames);
  for (double& v : x) v = g(rng);
  const std::string in = (dir / "in.wav").string(), out = (dir / "out.wav").string();
  write_wav(in, x, 1, frames);
  anc::io::OfflineJob job;
  job.input = in;
  job.output = out;
  (void)anc::io::process_offline(rc, job);

  std::vector<double> d(n * frames, 0.0);
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t t = 0; t < frames; ++t)
      for (std::size_t j = 0; j < rc.primary[l].size() && j <= t; ++j) d[l * frames + t] += rc.primary[l][j] * x[t - j];
  EXPECT_LT(max_error_against_the_engine(rc, x, d, n, frames, out), 1e-12);
  fs::remove_all(dir);
}

// The coupled plant in Q15 (fxdmlms): a PCM16 file of x and d_1..d_N
// through anc process's pipeline equals EngineQ15 run on the same samples.
TEST(OfflineInProcess, CoupledPlantInQ15MatchesTheEngine) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("anc-inproc-q-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::size_t n = 3, frames = 4000;
  std::string m = "[";
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < n; ++k)
      m += std::string(l + k ? ", " : "") +
           (l == k ? "[0.7, 0.1]" : "[0.0, " + std::to_string(0.15 * double(l + 1)) + "]");
  m += "]";
  const std::string text =
      "[audio]\nblock_size = 37\n[network]\nnodes = 3\n[filter]\nkernel = \"q15\"\nfast_taps = 8\n"
      "slow_taps = 4\nmu_fast = 0.05\nmu_slow = 0.05\nnormalized = true\n[paths]\nsecondary_matrix = " +
      m + "\n";
  const anc::io::RunConfig rc = anc::io::parse_config(text, (dir / "c.toml").string());
  ASSERT_EQ(rc.input_channels(), 1u + n);
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> u(-9000, 9000);
  std::vector<std::int16_t> in16((1 + n) * frames);
  for (auto& v : in16) v = static_cast<std::int16_t>(u(rng));
  const std::string in = (dir / "in.wav").string(), out = (dir / "out.wav").string();
  {
    std::vector<double> planar(in16.size());
    for (std::size_t i = 0; i < in16.size(); ++i) planar[i] = in16[i] / 32768.0;
    anc::io::SoundWriter w(
        in, 1 + n, 16000,
        anc::io::output_format(0x0002 /* SF_FORMAT_PCM_16 */, anc::io::SampleFormat::same, in, 1 + n, 16000));
    w.write(planar.data(), frames, frames);
    w.commit();
  }
  anc::io::OfflineJob job;
  job.input = in;
  job.output = out;
  (void)anc::io::process_offline(rc, job);

  anc::EngineConfig c = rc.engine;
  c.q15_post_shift = rc.post_shift;
  anc::EngineQ15 engine(c);
  std::vector<std::int16_t> e(n * frames);
  anc::BlockIoQ15 io;
  io.frames = frames;
  io.x = {in16.data(), frames};
  io.d = {in16.data() + frames, frames};
  io.e = {e.data(), frames};
  engine.process(io);
  anc::io::SoundReader r(out);
  ASSERT_EQ(r.channels(), n);
  std::vector<double> got(n * frames);
  ASSERT_EQ(r.read(got.data(), frames, frames), frames);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < got.size(); ++i) differ += std::lround(got[i] * 32768.0) != e[i];
  EXPECT_EQ(differ, 0u);
  fs::remove_all(dir);
}

}  // namespace
