// SPDX-License-Identifier: Apache-2.0
// `anc process` as a user runs it: the binary on real WAV files.
//  - frame count preserved for lengths that are not a multiple of the block;
//  - μ = 0: the residual equals d bit for bit (float WAV);
//  - f64: the output equals the core engine called directly (one big block);
//  - d synthesized from paths.primary equals a naive convolution;
//  - integer output clips beyond full scale and counts it;
//  - a forced divergence never writes a sample beyond filter.output_limit
//    (the residual and the anti-noise, read back from the files);
//  - every bad input of SPEC §10: non-zero exit, one stderr line naming the
//    problem, no output (or temporary) file left behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "anc/engine/engine.hpp"
#include "anc/io/config.hpp"
#include "anc_cli.hpp"

namespace {

using namespace anc_test;

std::string config_text(std::size_t nodes, const std::string& extra_filter = "", const std::string& extra = "") {
  std::string t = "[audio]\nblock_size = 64\n[network]\nnodes = " + std::to_string(nodes) +
                  "\n[filter]\nfast_taps = 8\nslow_taps = 4\nmu_fast = 0.01\nmu_slow = 0.01\n" + extra_filter +
                  "[paths]\nsecondary = [0.9, 0.3, -0.1]\n" + extra;
  return t;
}

/// `text` with the first `from` replaced by `to` (which must be present).
std::string subst(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("subst: '" + from + "' not in the config");
  return text.replace(at, from.size(), to);
}

/// Planar x_1..x_N, d_1..d_N: x white, d a short filter of x (plus a little
/// independent noise), amplitudes well inside full scale.
std::vector<double> make_signals(std::size_t nodes, std::size_t frames, std::uint64_t seed, bool float_exact = true) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.2);
  std::vector<double> s(2 * nodes * frames);
  for (std::size_t k = 0; k < nodes; ++k) {
    double* x = s.data() + k * frames;
    double* d = s.data() + (nodes + k) * frames;
    for (std::size_t t = 0; t < frames; ++t) x[t] = g(rng);
    for (std::size_t t = 0; t < frames; ++t) {
      d[t] = 0.7 * x[t] + (t >= 1 ? 0.4 * x[t - 1] : 0.0) + (t >= 3 ? -0.2 * x[t - 3] : 0.0) + 0.01 * g(rng);
    }
  }
  if (float_exact)
    for (double& v : s) v = static_cast<double>(static_cast<float>(v));
  return s;
}

// ------------------------------------------------------------ normal runs

class FrameCount : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FrameCount, OutputHasExactlyTheInputFrames) {
  const std::size_t frames = GetParam();
  ScratchDir dir;
  write_text(dir / "c.toml", config_text(2));
  write_wav(dir / "in.wav", 4, 16000, SF_FORMAT_FLOAT, make_signals(2, frames, 1));
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                               dir / "y.wav", "--quiet", "--json", dir / "s.json"},
                              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio e = read_audio(dir / "out.wav");
  const Audio y = read_audio(dir / "y.wav");
  EXPECT_EQ(e.frames(), frames);
  EXPECT_EQ(y.frames(), frames);
  EXPECT_EQ(e.channels, 2);
  EXPECT_EQ(e.rate, 16000);
  EXPECT_EQ(e.format & SF_FORMAT_SUBMASK, SF_FORMAT_FLOAT);  // default: the input's format
  EXPECT_NE(read_text(dir / "s.json").find("\"frames\": " + std::to_string(frames) + ","), std::string::npos);
  EXPECT_TRUE(r.out.empty()) << "--quiet prints no table";
}

INSTANTIATE_TEST_SUITE_P(Lengths, FrameCount, ::testing::Values(1, 63, 64, 65, 100003));

TEST(Process, MuZeroResidualIsDBitForBit) {
  ScratchDir dir;
  const std::size_t n = 3, frames = 5000;
  write_text(dir / "c.toml", subst(config_text(n), "mu_fast = 0.01\nmu_slow = 0.01", "mu_fast = 0\nmu_slow = 0.0"));
  ASSERT_NE(read_text(dir / "c.toml").find("mu_fast = 0\nmu_slow = 0.0\n"), std::string::npos);
  const auto sig = make_signals(n, frames, 2);
  write_wav(dir / "in.wav", 2 * n, 16000, SF_FORMAT_FLOAT, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio e = read_audio(dir / "out.wav");
  ASSERT_EQ(e.frames(), frames);
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) mismatches += e.at(t, static_cast<int>(k)) != sig[(n + k) * frames + t];
  EXPECT_EQ(mismatches, 0u);
  // The summary reports 0 dB attenuation on every node.
  EXPECT_NE(r.out.find("network"), std::string::npos);
}

TEST(Process, F64OutputEqualsTheEngineCalledDirectly) {
  ScratchDir dir;
  const std::size_t n = 4, frames = 20011;
  // Block size 37 in the file run, one block of all frames in the direct run.
  const std::string text = subst(config_text(n, "kernel = \"f64\"\n"), "block_size = 64", "block_size = 37");
  ASSERT_NE(text.find("block_size = 37"), std::string::npos);
  write_text(dir / "c.toml", text);
  const auto sig = make_signals(n, frames, 3, false);  // full double precision
  write_wav(dir / "in.wav", 2 * n, 16000, SF_FORMAT_DOUBLE, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                               dir / "y.wav", "--quiet"},
                              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio e = read_audio(dir / "out.wav");
  const Audio y = read_audio(dir / "y.wav");
  ASSERT_EQ(e.format & SF_FORMAT_SUBMASK, SF_FORMAT_DOUBLE);
  ASSERT_EQ(e.frames(), frames);

  const anc::io::RunConfig rc = anc::io::parse_config(text, "c.toml");
  anc::Engine<double> engine(rc.engine);
  std::vector<double> de(n * frames), dy(n * frames);
  anc::BlockIo<double> io;
  io.frames = frames;
  io.x = {sig.data(), frames};
  io.d = {sig.data() + n * frames, frames};
  io.e = {de.data(), frames};
  io.y = {dy.data(), frames};
  engine.process(io);

  std::size_t mismatches = 0;
  double max_diff = 0.0, power_e = 0.0, power_d = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      const double fe = e.at(t, static_cast<int>(k)), fy = y.at(t, static_cast<int>(k));
      mismatches += (fe != de[k * frames + t]) + (fy != dy[k * frames + t]);
      max_diff = std::max({max_diff, std::abs(fe - de[k * frames + t]), std::abs(fy - dy[k * frames + t])});
      if (t >= frames / 2) power_e += fe * fe, power_d += sig[(n + k) * frames + t] * sig[(n + k) * frames + t];
    }
  EXPECT_EQ(mismatches, 0u) << "max |diff| = " << max_diff;
  // And the controller did something: a well-conditioned case converges.
  EXPECT_LT(10.0 * std::log10(power_e / power_d), -10.0);
}

TEST(Process, OnlineModellingAndPathChangeReachTheEngine) {
  // [online_model] and [path_change] through the file: anc process (blocks
  // of 37) writes what the engine of the same configuration computes in one
  // block, and the loudspeaker output carries the auxiliary noise.
  ScratchDir dir;
  const std::size_t n = 2, frames = 12007;
  std::string text = subst(config_text(n, "kernel = \"f64\"\n",
                                       "[online_model]\nmethod = \"akhtar\"\nschedule = \"residual\"\nnoise_rms = "
                                       "0.05\nmu_min = 0.002\nmu_max = 0.02\n[path_change]\nat = 0.5\ndelay = "
                                       "0\ngain = 0.8\n"),
                           "block_size = 64", "sample_rate = 16000\nblock_size = 37");
  write_text(dir / "c.toml", text);
  const auto sig = make_signals(n, frames, 4, false);
  write_wav(dir / "in.wav", 2 * n, 16000, SF_FORMAT_DOUBLE, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                               dir / "y.wav", "--quiet"},
                              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio e = read_audio(dir / "out.wav");
  const Audio y = read_audio(dir / "y.wav");
  ASSERT_EQ(e.frames(), frames);
  const anc::io::RunConfig rc = anc::io::parse_config(text, "c.toml");
  ASSERT_EQ(rc.engine.plant_change.at, 8000u);
  anc::Engine<double> engine(rc.engine);
  EXPECT_STREQ(engine.kernel_name(), "reference");
  std::vector<double> de(n * frames), dy(n * frames);
  anc::BlockIo<double> io;
  io.frames = frames;
  io.x = {sig.data(), frames};
  io.d = {sig.data() + n * frames, frames};
  io.e = {de.data(), frames};
  io.y = {dy.data(), frames};
  engine.process(io);
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t)
      mismatches +=
          (e.at(t, static_cast<int>(k)) != de[k * frames + t]) + (y.at(t, static_cast<int>(k)) != dy[k * frames + t]);
  EXPECT_EQ(mismatches, 0u);
  // The controller starts at zero: the first samples of y are the noise alone.
  double y2 = 0.0;
  for (std::size_t t = 0; t < 16; ++t) y2 += y.at(t, 0) * y.at(t, 0);
  EXPECT_GT(y2, 0.0);
}

TEST(Process, PrimaryPathSynthesizesDAsTheConvolution) {
  ScratchDir dir;
  const std::size_t n = 2, frames = 3001;
  const std::vector<double> p = {0.5, -0.25, 0.125, 0.0625};
  write_text(dir / "c.toml",
             "[network]\nnodes = 2\n[filter]\nkernel = \"f64\"\nmu_fast = 0\nmu_slow = 0\n"
             "[paths]\nsecondary = [1.0]\nprimary = [0.5, -0.25, 0.125, 0.0625]\n");
  auto sig = make_signals(n, frames, 4, false);
  sig.resize(n * frames);  // x only
  write_wav(dir / "in.wav", static_cast<int>(n), 8000, SF_FORMAT_DOUBLE, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio e = read_audio(dir / "out.wav");
  ASSERT_EQ(e.frames(), frames);
  double max_err = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      double ref = 0.0;  // naive direct-form convolution
      for (std::size_t j = 0; j < p.size() && j <= t; ++j) ref += p[j] * sig[k * frames + t - j];
      max_err = std::max(max_err, std::abs(e.at(t, static_cast<int>(k)) - ref));
    }
  EXPECT_LT(max_err, 1e-15);
}

TEST(Process, IntegerOutputClipsAndCounts) {
  ScratchDir dir;
  const std::size_t frames = 100;
  // The output limit above full scale, so that the writer's clipping is seen.
  write_text(
      dir / "c.toml",
      "[network]\nnodes = 1\n[filter]\nmu_fast = 0\nmu_slow = 0\noutput_limit = 4\n[paths]\nsecondary = [1.0]\n");
  std::vector<double> sig(2 * frames, 0.0);
  const std::vector<std::size_t> loud = {3, 50, 99};
  for (std::size_t t : loud) sig[frames + t] = t == 50 ? -2.0 : 1.5;  // d beyond full scale
  sig[frames + 10] = 0.5;
  write_wav(dir / "in.wav", 2, 16000, SF_FORMAT_FLOAT, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--format",
                               "pcm16", "--json", dir / "s.json"},
                              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio e = read_audio(dir / "out.wav");
  EXPECT_EQ(e.format & SF_FORMAT_SUBMASK, SF_FORMAT_PCM_16);
  EXPECT_NEAR(e.at(3, 0), 1.0, 1.0 / 32768);
  EXPECT_NEAR(e.at(50, 0), -1.0, 1.0 / 32768);
  EXPECT_NEAR(e.at(10, 0), 0.5, 1.0 / 32768);
  EXPECT_NE(read_text(dir / "s.json").find("\"clipped\": 3,"), std::string::npos) << read_text(dir / "s.json");
  EXPECT_NE(r.err.find("3 sample(s) beyond full scale were clipped"), std::string::npos) << r.err;
}

TEST(Process, WatchdogEventsAreReported) {
  ScratchDir dir;
  write_text(dir / "c.toml", subst(config_text(2), "mu_fast = 0.01\nmu_slow = 0.01", "mu_fast = 50\nmu_slow = 50"));
  write_wav(dir / "in.wav", 4, 16000, SF_FORMAT_FLOAT, make_signals(2, 4000, 5));
  const RunResult r =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--json", dir / "s.json"}, dir);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("watchdog reset node(s)"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(dir / "s.json").find("\"watchdog_resets\": 0,"), std::string::npos);
  const Audio e = read_audio(dir / "out.wav");  // complete output: every sample finite
  for (double v : e.samples) ASSERT_TRUE(std::isfinite(v));
}

// A diverged run (μ = 50) with a loud plant (gain 2.7): the residual and
// the anti-noise files never hold a sample beyond filter.output_limit, at the
// default (1.0, 0 dBFS) and at 0.3; without the limit the same run writes
// samples far beyond it.
TEST(Process, DivergenceNeverWritesBeyondTheOutputLimit) {
  const std::string base = subst(subst(config_text(2), "mu_fast = 0.01\nmu_slow = 0.01", "mu_fast = 50\nmu_slow = 50"),
                                 "secondary = [0.9, 0.3, -0.1]", "secondary = [2.5, 1.0, -0.5]");
  ScratchDir dir;
  auto sig = make_signals(2, 8000, 15);
  for (double& v : sig) v *= 2.0;  // x, d with σ 0.4: d reaches beyond 0.3
  write_wav(dir / "in.wav", 4, 16000, SF_FORMAT_FLOAT, sig);
  const auto peak = [&](const std::string& extra, std::string* json) {
    write_text(dir / "c.toml", subst(base, "[paths]", extra + "[paths]"));
    const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                                 dir / "y.wav", "--json", dir / "s.json"},
                                dir);
    EXPECT_EQ(r.status, 3) << r.err;  // the watchdog fired: it did diverge
    if (json) *json = read_text(dir / "s.json") + r.err;
    double m = 0.0;
    for (const char* f : {"out.wav", "y.wav"})
      for (double v : read_audio(dir / f).samples) m = std::max(m, std::abs(v));
    return m;
  };
  std::string report;
  EXPECT_LE(peak("", &report), 1.0);
  EXPECT_NE(report.find("\"output_limit\": 1.0,"), std::string::npos) << report;
  EXPECT_EQ(report.find("\"limited\": 0,"), std::string::npos) << report;
  EXPECT_NE(report.find("clamped to filter.output_limit = 1"), std::string::npos) << report;
  const double at03 = peak("output_limit = 0.3\n", nullptr);
  EXPECT_LE(at03, 0.3);
  EXPECT_GT(at03, 0.29);  // the clamped samples are the limit itself (in float)
  EXPECT_GT(peak("output_limit = 1e30\n", nullptr), 10.0);
}

TEST(Process, FlacAndAiffInAndOut) {
  ScratchDir dir;
  const std::size_t n = 2, frames = 4097;
  write_text(dir / "c.toml", subst(config_text(n), "mu_fast = 0.01\nmu_slow = 0.01", "mu_fast = 0\nmu_slow = 0"));
  // PCM16 FLAC input: with μ = 0 the residual is d, so a lossless round trip
  // through pcm16 must give the input's d samples back exactly.
  const auto sig = make_signals(n, frames, 12);
  {
    SF_INFO info{};
    info.channels = 4;
    info.samplerate = 16000;
    info.format = SF_FORMAT_FLAC | SF_FORMAT_PCM_16;
    SNDFILE* sf = sf_open((dir / "in.flac").c_str(), SFM_WRITE, &info);
    ASSERT_NE(sf, nullptr);
    std::vector<double> inter(4 * frames);
    for (std::size_t t = 0; t < frames; ++t)
      for (std::size_t c = 0; c < 4; ++c) inter[t * 4 + c] = sig[c * frames + t];
    ASSERT_EQ(sf_writef_double(sf, inter.data(), static_cast<sf_count_t>(frames)), static_cast<sf_count_t>(frames));
    sf_close(sf);
  }
  // libsndfile scales double -> int by 0x7FFF without clipping mode: compare
  // with the samples as decoded from the input file.
  const Audio in = read_audio(dir / "in.flac");
  ASSERT_EQ(in.frames(), frames);
  for (const char* name : {"out.flac", "out.aiff"}) {
    const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.flac", dir / name, "--quiet"}, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const Audio e = read_audio(dir / name);
    EXPECT_EQ(e.format & SF_FORMAT_TYPEMASK, std::string(name) == "out.flac" ? SF_FORMAT_FLAC : SF_FORMAT_AIFF);
    EXPECT_EQ(e.format & SF_FORMAT_SUBMASK, SF_FORMAT_PCM_16);
    ASSERT_EQ(e.frames(), frames);
    std::size_t mismatches = 0;
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t t = 0; t < frames; ++t)
        mismatches += e.at(t, static_cast<int>(k)) != in.at(t, static_cast<int>(n + k));
    EXPECT_EQ(mismatches, 0u) << name;
  }
  // FLAC cannot hold 32-bit float: a clear error, nothing written.
  const RunResult r =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.flac", dir / "f.flac", "--format", "float"}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("f.flac: this container cannot hold"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "f.flac"));
}

// ------------------------------------------------------------ bad input

/// Runs a command that must fail; checks the exit status, that stderr is one
/// line containing `message`, and that the folder afterwards holds exactly
/// the files it held before (no output, no temporary file).
void expect_rejected(const ScratchDir& dir, const std::vector<std::string>& args, const std::string& message) {
  const auto before = dir.entries();
  const RunResult r = run_anc(args, dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr: " << r.err;
  const auto after = dir.entries();
  EXPECT_EQ(std::set<std::string>(before.begin(), before.end()), std::set<std::string>(after.begin(), after.end()));
}

struct BadInput : ::testing::Test {
  ScratchDir dir;
  void SetUp() override {
    write_text(dir / "c.toml", config_text(2));
    write_wav(dir / "in.wav", 4, 16000, SF_FORMAT_FLOAT, make_signals(2, 1000, 6));
  }
  std::vector<std::string> args(const std::string& in = "in.wav", const std::string& cfg = "c.toml") const {
    return {"process",      "--config",    dir / cfg, dir / in,      dir / "out.wav",
            "--anti-noise", dir / "y.wav", "--json",  dir / "s.json"};
  }
};

TEST_F(BadInput, MissingFile) { expect_rejected(dir, args("nothere.wav"), "nothere.wav: no such file"); }

TEST_F(BadInput, MissingConfig) { expect_rejected(dir, args("in.wav", "none.toml"), "none.toml: cannot open"); }

TEST_F(BadInput, NotAudio) {
  write_text(dir / "text.wav", "this is not a sound file\n");
  expect_rejected(dir, args("text.wav"), "text.wav: not a readable sound file");
}

TEST_F(BadInput, WrongChannelCount) {
  write_wav(dir / "three.wav", 3, 16000, SF_FORMAT_FLOAT, std::vector<double>(300, 0.1));
  expect_rejected(dir, args("three.wav"), "three.wav: has 3 channel(s), but network.nodes = 2 needs 4");
}

TEST_F(BadInput, SampleRateMismatch) {
  write_text(dir / "r.toml", subst(config_text(2), "[audio]", "[audio]\nsample_rate = 48000"));
  expect_rejected(dir, args("in.wav", "r.toml"), "in.wav: sample rate 16000 Hz differs from audio.sample_rate = 48000");
}

TEST_F(BadInput, NaNSample) {
  auto sig = make_signals(2, 1000, 7);
  sig[2 * 1000 + 17] = std::numeric_limits<double>::quiet_NaN();  // channel 3 = d_1, frame 17
  write_wav(dir / "nan.wav", 4, 16000, SF_FORMAT_FLOAT, sig);
  expect_rejected(dir, args("nan.wav"), "nan.wav: NaN sample in channel 3 (d_1) at frame 17");
}

TEST_F(BadInput, InfSample) {
  auto sig = make_signals(2, 1000, 8);
  sig[1 * 1000 + 999] = -std::numeric_limits<double>::infinity();  // channel 2 = x_2, last frame
  write_wav(dir / "inf.wav", 4, 16000, SF_FORMAT_FLOAT, sig);
  expect_rejected(dir, args("inf.wav"), "inf.wav: Inf sample in channel 2 (x_2) at frame 999");
}

TEST_F(BadInput, NaNLateInALongFileLeavesNothingBehind) {
  // The writer has already written most of the file when the reader fails.
  const std::size_t frames = 200000;
  auto sig = make_signals(2, frames, 9);
  sig[frames - 5] = std::numeric_limits<double>::quiet_NaN();
  write_wav(dir / "late.wav", 4, 16000, SF_FORMAT_FLOAT, sig);
  expect_rejected(dir, args("late.wav"), "late.wav: NaN sample in channel 1 (x_1) at frame 199995");
}

TEST_F(BadInput, EmptyFile) {
  write_wav(dir / "empty.wav", 4, 16000, SF_FORMAT_FLOAT, {});
  expect_rejected(dir, args("empty.wav"), "empty.wav: empty file (no audio frames)");
}

TEST_F(BadInput, UnknownKey) {
  write_text(dir / "u.toml", config_text(2, "mu_fst = 0.1\n"));
  expect_rejected(dir, args("in.wav", "u.toml"), "u.toml: unknown key filter.mu_fst");
}

TEST_F(BadInput, DisconnectedExplicitGraph) {
  write_text(dir / "g.toml",
             subst(config_text(4), "nodes = 4", "nodes = 4\ntopology = \"explicit\"\nedges = [[0, 1], [2, 3]]"));
  write_wav(dir / "in8.wav", 8, 16000, SF_FORMAT_FLOAT, make_signals(4, 100, 10));
  expect_rejected(dir, args("in8.wav", "g.toml"), "g.toml: network.edges: the explicit graph is disconnected");
}

TEST_F(BadInput, AntiNoiseSameAsOutput) {
  expect_rejected(
      dir, {"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise", dir / "out.wav"},
      "out.wav (anti-noise output): is the same file as");
}

TEST_F(BadInput, OutputFolderMissing) {
  const auto before = dir.entries();
  const RunResult r =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "no/such/dir/out.wav"}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("out.wav (output): folder"), std::string::npos) << r.err;
  EXPECT_EQ(dir.entries().size(), before.size());
}

struct OutOfRange {
  const char* name;
  const char* find;     // text of the base config to replace...
  const char* replace;  // ...with this
  const char* message;
};

class BadValue : public ::testing::TestWithParam<OutOfRange> {};

TEST_P(BadValue, IsRejectedNamingTheKey) {
  ScratchDir dir;
  const auto& p = GetParam();
  write_text(dir / "c.toml", subst(config_text(2), p.find, p.replace));
  write_wav(dir / "in.wav", 4, 16000, SF_FORMAT_FLOAT, make_signals(2, 100, 11));
  expect_rejected(dir, {"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav"},
                  std::string("c.toml: ") + p.message);
}

INSTANTIATE_TEST_SUITE_P(
    SpecSection10, BadValue,
    ::testing::Values(
        OutOfRange{"decimation_0", "[network]", "[rates]\ndecimation = 0\n[network]", "rates.decimation must be >= 1"},
        OutOfRange{"phase_ge_decimation", "[network]", "[rates]\ndecimation = 2\nphase = 2\n[network]",
                   "rates.phase must be < rates.decimation"},
        OutOfRange{"decimator_taps_0", "[network]", "[rates]\ndecimator_taps = 0\n[network]",
                   "rates.decimator_taps must be >= 1"},
        OutOfRange{"mu_fast_negative", "mu_fast = 0.01", "mu_fast = -0.01", "filter.mu_fast must be >= 0"},
        OutOfRange{"mu_slow_negative", "mu_slow = 0.01", "mu_slow = -1", "filter.mu_slow must be >= 0"},
        OutOfRange{"fast_taps_0", "fast_taps = 8", "fast_taps = 0", "filter.fast_taps must be >= 1"},
        OutOfRange{"slow_taps_negative", "slow_taps = 4", "slow_taps = -1", "filter.slow_taps must be >= 0"},
        OutOfRange{"secondary_empty", "secondary = [0.9, 0.3, -0.1]", "secondary = []",
                   "paths.secondary must be a non-empty array"},
        OutOfRange{"block_size_0", "block_size = 64", "block_size = 0", "audio.block_size must be >= 1"},
        OutOfRange{"sample_rate_0", "block_size = 64", "sample_rate = 0", "audio.sample_rate must be > 0"},
        OutOfRange{"nodes_0", "nodes = 2", "nodes = 0", "network.nodes must be >= 1"},
        OutOfRange{"radius_0", "nodes = 2", "nodes = 2\ntopology = \"geometric\"\nradius = -0.5",
                   "network.radius must be > 0"},
        OutOfRange{"combine_every_0", "nodes = 2", "nodes = 2\ncombine_every = 0",
                   "network.combine_every must be >= 1"},
        OutOfRange{"epsilon_0", "mu_fast = 0.01", "mu_fast = 0.01\nepsilon = 0", "filter.epsilon must be > 0"},
        OutOfRange{"leakage_negative", "mu_fast = 0.01", "mu_fast = 0.01\nleakage = -0.1",
                   "filter.leakage must be >= 0"},
        OutOfRange{"post_shift_8", "mu_fast = 0.01", "mu_fast = 0.01\npost_shift = 8",
                   "filter.post_shift must be in 0..7"},
        OutOfRange{"edge_index", "nodes = 2", "nodes = 2\ntopology = \"explicit\"\nedges = [[0, 2]]",
                   "network.edges has an index outside 0..1"},
        OutOfRange{"secondary_rows", "secondary = [0.9, 0.3, -0.1]", "secondary = [[1.0], [1.0], [1.0]]",
                   "paths.secondary must have 1 row or one per node (2), got 3"}),
    [](const ::testing::TestParamInfo<OutOfRange>& i) { return std::string(i.param.name); });

}  // namespace
