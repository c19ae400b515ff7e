// SPDX-License-Identifier: Apache-2.0
// `anc process` with filter.kernel = "q15", as a user runs it: the binary on
// real PCM16 WAV files (written and read here with sf_writef_short /
// sf_readf_short, so the test sees the exact int16 samples).
//  - frame count preserved for lengths that are not a multiple of the block;
//  - μ = 0: the residual equals d bit for bit;
//  - the output equals EngineQ15 called directly on the same int16 samples;
//  - d synthesized from paths.primary equals a naive Q15 convolution
//    (64-bit sum, >> 15, saturation);
//  - other formats: a float input is converted once (round(v·2^15),
//    saturated, clips counted); a float output holds int16 / 2^15 exactly;
//  - E3 at −20 dBFS: steady-state attenuation within 1.5 dB of the f64
//    kernel on the same file;
//  - bad Q15 settings are rejected naming the key, nothing left behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "anc/dsp/q15.hpp"
#include "anc/dsp/random.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/io/config.hpp"
#include "anc/sim/scenario.hpp"
#include "anc_cli.hpp"

namespace {

using namespace anc_test;
using I16 = std::vector<std::int16_t>;

/// Planar int16 (channel c at [c·frames, (c+1)·frames)) to a PCM16 WAV, natively.
void write_wav16(const std::string& path, int channels, int rate, const I16& planar) {
  SF_INFO info{};
  info.channels = channels;
  info.samplerate = rate;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* sf = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!sf) throw std::runtime_error(path + ": " + sf_strerror(nullptr));
  const std::size_t frames = planar.size() / static_cast<std::size_t>(channels);
  I16 inter(planar.size());
  for (std::size_t t = 0; t < frames; ++t)
    for (std::size_t c = 0; c < static_cast<std::size_t>(channels); ++c)
      inter[t * static_cast<std::size_t>(channels) + c] = planar[c * frames + t];
  if (sf_writef_short(sf, inter.data(), static_cast<sf_count_t>(frames)) != static_cast<sf_count_t>(frames))
    throw std::runtime_error(path + ": short write");
  sf_close(sf);
}

struct Audio16 {
  int channels = 0, format = 0;
  std::size_t frames = 0;
  I16 planar;
  std::int16_t at(std::size_t t, std::size_t c) const { return planar[c * frames + t]; }
};

/// A PCM16 file's int16 samples, natively (planar).
Audio16 read_wav16(const std::string& path) {
  SF_INFO info{};
  SNDFILE* sf = sf_open(path.c_str(), SFM_READ, &info);
  if (!sf) throw std::runtime_error(path + ": " + sf_strerror(nullptr));
  Audio16 a;
  a.channels = info.channels;
  a.format = info.format;
  a.frames = static_cast<std::size_t>(info.frames);
  I16 inter(a.frames * static_cast<std::size_t>(a.channels));
  const sf_count_t got = sf_readf_short(sf, inter.data(), info.frames);
  sf_close(sf);
  if (got != info.frames) throw std::runtime_error(path + ": short read");
  a.planar.resize(inter.size());
  const auto ch = static_cast<std::size_t>(a.channels);
  for (std::size_t t = 0; t < a.frames; ++t)
    for (std::size_t c = 0; c < ch; ++c) a.planar[c * a.frames + t] = inter[t * ch + c];
  return a;
}

std::string q15_config(std::size_t nodes, const std::string& extra_filter = "", std::size_t block = 64,
                       const std::string& mu = "0.3") {
  return "[audio]\nblock_size = " + std::to_string(block) + "\n[network]\nnodes = " + std::to_string(nodes) +
         "\n[filter]\nkernel = \"q15\"\nfast_taps = 8\nslow_taps = 4\nmu_fast = " + mu + "\nmu_slow = " + mu + "\n" +
         extra_filter + "[paths]\nsecondary = [0.9, 0.3, -0.1]\n";
}

/// Planar int16 x_1..x_N, d_1..d_N: x white at about −14 dBFS, d a short
/// filter of x plus a little independent noise (integer arithmetic only).
I16 make_signals16(std::size_t nodes, std::size_t frames, std::uint64_t seed) {
  anc::Rng rng(seed);
  std::vector<double> g(2 * nodes * frames);
  for (double& v : g) v = rng.gaussian();
  I16 s(2 * nodes * frames);
  for (std::size_t k = 0; k < nodes; ++k) {
    std::int16_t* x = s.data() + k * frames;
    std::int16_t* d = s.data() + (nodes + k) * frames;
    for (std::size_t t = 0; t < frames; ++t) x[t] = anc::dsp::sat16(std::llround(g[k * frames + t] * 6500.0));
    for (std::size_t t = 0; t < frames; ++t) {
      std::int32_t v = 7 * x[t] / 10 + (t >= 1 ? 4 * x[t - 1] / 10 : 0) - (t >= 3 ? 2 * x[t - 3] / 10 : 0);
      v += static_cast<std::int32_t>(std::llround(g[(nodes + k) * frames + t] * 65.0));
      d[t] = anc::dsp::sat16(v);
    }
  }
  return s;
}

/// Extracts "key": number from the summary JSON (top level, first match).
double json_value(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) throw std::runtime_error("no " + key + " in " + json);
  return std::stod(json.substr(at + key.size() + 4));
}

// ------------------------------------------------------------ normal runs

class FrameCountQ15 : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FrameCountQ15, OutputHasExactlyTheInputFrames) {
  const std::size_t frames = GetParam();
  ScratchDir dir;
  write_text(dir / "c.toml", q15_config(2));
  write_wav16(dir / "in.wav", 4, 16000, make_signals16(2, frames, 1));
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                               dir / "y.wav", "--quiet", "--json", dir / "s.json"},
                              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio16 e = read_wav16(dir / "out.wav");
  const Audio16 y = read_wav16(dir / "y.wav");
  EXPECT_EQ(e.frames, frames);
  EXPECT_EQ(y.frames, frames);
  EXPECT_EQ(e.channels, 2);
  EXPECT_EQ(e.format & SF_FORMAT_SUBMASK, SF_FORMAT_PCM_16);  // default: the input's format
  const std::string json = read_text(dir / "s.json");
  EXPECT_NE(json.find("\"kernel\": \"q15\""), std::string::npos);
  EXPECT_EQ(json_value(json, "frames"), static_cast<double>(frames));
}

INSTANTIATE_TEST_SUITE_P(Lengths, FrameCountQ15, ::testing::Values(1, 63, 65, 100003));

TEST(ProcessQ15, MuZeroResidualIsDBitForBit) {
  ScratchDir dir;
  const std::size_t n = 3, frames = 5001;
  write_text(dir / "c.toml", q15_config(n, "", 64, "0"));
  ASSERT_NE(read_text(dir / "c.toml").find("mu_fast = 0\nmu_slow = 0\n"), std::string::npos);
  auto sig = make_signals16(n, frames, 2);
  sig[n * frames + 10] = -32768;  // full scale passes unchanged
  sig[n * frames + 11] = 32767;
  write_wav16(dir / "in.wav", static_cast<int>(2 * n), 16000, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio16 e = read_wav16(dir / "out.wav");
  ASSERT_EQ(e.frames, frames);
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) mismatches += e.at(t, k) != sig[(n + k) * frames + t];
  EXPECT_EQ(mismatches, 0u);
  EXPECT_NE(r.out.find("q15: 0 input sample(s) clipped"), std::string::npos) << r.out;
}

TEST(ProcessQ15, OutputEqualsEngineQ15CalledDirectly) {
  ScratchDir dir;
  const std::size_t n = 4, frames = 20011;
  // Block size 37 in the file run, one block of all frames in the direct run;
  // post_shift 1 so the mapping of the key onto the engine is exercised.
  const std::string text = q15_config(n, "post_shift = 1\nnormalized = false\n", 37);
  write_text(dir / "c.toml", text);
  const I16 sig = make_signals16(n, frames, 3);
  write_wav16(dir / "in.wav", static_cast<int>(2 * n), 16000, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                               dir / "y.wav", "--quiet"},
                              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio16 e = read_wav16(dir / "out.wav");
  const Audio16 y = read_wav16(dir / "y.wav");
  ASSERT_EQ(e.frames, frames);

  anc::io::RunConfig rc = anc::io::parse_config(text, "c.toml");
  ASSERT_EQ(rc.post_shift, 1);
  anc::EngineConfig c = rc.engine;
  c.q15_post_shift = 1;
  anc::EngineQ15 engine(c);
  I16 de(n * frames), dy(n * frames);
  anc::BlockIoQ15 io;
  io.frames = frames;
  io.x = {sig.data(), frames};
  io.d = {sig.data() + n * frames, frames};
  io.e = {de.data(), frames};
  io.y = {dy.data(), frames};
  engine.process(io);

  std::size_t mismatches = 0;
  double pe = 0.0, pd = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      mismatches += (e.at(t, k) != de[k * frames + t]) + (y.at(t, k) != dy[k * frames + t]);
      if (t >= frames / 2) {
        pe += double(e.at(t, k)) * e.at(t, k);
        pd += double(sig[(n + k) * frames + t]) * sig[(n + k) * frames + t];
      }
    }
  EXPECT_EQ(mismatches, 0u);
  // And the controller did something: a well-conditioned case converges.
  EXPECT_LT(10.0 * std::log10(pe / pd), -10.0);
}

TEST(ProcessQ15, PrimaryPathSynthesizesDInQ15) {
  ScratchDir dir;
  const std::size_t n = 2, frames = 3001;
  const std::vector<std::int16_t> p = {16384, -8192, 4096, 2048, -32768};  // 0.5, −0.25, ..., −1
  write_text(dir / "c.toml",
             "[network]\nnodes = 2\n[filter]\nkernel = \"q15\"\nmu_fast = 0\nmu_slow = 0\n"
             "[paths]\nsecondary = [0.5]\nprimary = [0.5, -0.25, 0.125, 0.0625, -1.0]\n");
  I16 sig = make_signals16(n, frames, 4);
  sig.resize(n * frames);  // x only
  // x(104 − j) = sign(p_j)·full scale: |Σ| = 1.94 at t = 104, the output saturates.
  const std::int16_t pattern[5] = {-32768, 32767, 32767, -32768, 32767};  // t = 100..104
  for (std::size_t t = 0; t < 5; ++t) sig[100 + t] = pattern[t];
  write_wav16(dir / "in.wav", static_cast<int>(n), 8000, sig);
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const Audio16 e = read_wav16(dir / "out.wav");
  ASSERT_EQ(e.frames, frames);
  std::size_t mismatches = 0, saturated = 0;
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      std::int64_t acc = 0;  // naive direct form: exact sum, >> 15, saturate
      for (std::size_t j = 0; j < p.size() && j <= t; ++j) acc += std::int64_t{p[j]} * sig[k * frames + t - j];
      const std::int64_t shifted = acc >> 15;
      saturated += shifted > 32767 || shifted < -32768;
      const auto ref = static_cast<std::int16_t>(std::clamp<std::int64_t>(shifted, -32768, 32767));
      mismatches += e.at(t, k) != ref;
    }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GT(saturated, 0u) << "the case meant to exercise saturation does not";
}

TEST(ProcessQ15, OtherFormatsAreConvertedAtTheReaderAndWriter) {
  ScratchDir dir;
  const std::size_t frames = 200;
  write_text(dir / "c.toml",
             "[network]\nnodes = 1\n[filter]\nkernel = \"q15\"\nmu_fast = 0\nmu_slow = 0\n"
             "[paths]\nsecondary = [0.5]\n");
  // Float input: d holds values beyond full scale (clipped and counted) and
  // values between LSBs (rounded to nearest).
  std::vector<double> sig(2 * frames, 0.0);
  for (std::size_t t = 0; t < frames; ++t) sig[frames + t] = (static_cast<double>(t) - 100.0) * 0.00731;
  sig[frames + 3] = 1.5;
  sig[frames + 4] = -2.0;
  sig[frames + 5] = 1.0;             // full scale: saturates to 32767, not counted
  sig[frames + 6] = 3.4 / 32768.0;   // rounds to 3
  sig[frames + 7] = -3.6 / 32768.0;  // rounds to −4
  write_wav(dir / "in.wav", 2, 16000, SF_FORMAT_FLOAT, sig);
  const RunResult r =
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--json", dir / "s.json"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json_value(read_text(dir / "s.json"), "clipped_input"), 2.0);
  EXPECT_NE(r.err.find("2 input sample(s) beyond full scale were clipped converting to int16"), std::string::npos)
      << r.err;
  // Default output format = the input's (float): e = int16 / 2^15 exactly.
  const Audio e = read_audio(dir / "out.wav");
  ASSERT_EQ(e.format & SF_FORMAT_SUBMASK, SF_FORMAT_FLOAT);
  ASSERT_EQ(e.frames(), frames);
  std::size_t mismatches = 0;
  for (std::size_t t = 0; t < frames; ++t) {
    const double v = static_cast<double>(static_cast<float>(sig[frames + t]));
    const double q = std::clamp(std::nearbyint(v * 32768.0), -32768.0, 32767.0);  // independent of std::lround
    mismatches += e.at(t, 0) * 32768.0 != q;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(e.at(6, 0) * 32768.0, 3.0);
  EXPECT_EQ(e.at(7, 0) * 32768.0, -4.0);
  EXPECT_EQ(e.at(3, 0) * 32768.0, 32767.0);
  EXPECT_EQ(e.at(4, 0) * 32768.0, -32768.0);
  // PCM24 output of the same: int16 · 2^8 exactly.
  ASSERT_EQ(
      run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "o24.wav", "--format", "pcm24", "--quiet"},
              dir)
          .status,
      0);
  const Audio e24 = read_audio(dir / "o24.wav");
  ASSERT_EQ(e24.format & SF_FORMAT_SUBMASK, SF_FORMAT_PCM_24);
  for (std::size_t t = 0; t < frames; ++t) ASSERT_EQ(e24.at(t, 0), e.at(t, 0)) << t;
}

/// Network steady-state attenuation (last 10 %) of `anc process` with `kernel`.
double run_attenuation(const ScratchDir& dir, const std::string& base_config, const std::string& kernel) {
  std::string text = base_config;
  text.replace(text.find("kernel = \"q15\""), 14, "kernel = \"" + kernel + "\"");
  write_text(dir / (kernel + ".toml"), text);
  const RunResult r = run_anc({"process", "--config", dir / (kernel + ".toml"), dir / "e3.wav", dir / (kernel + ".wav"),
                               "--quiet", "--json", dir / (kernel + ".json")},
                              dir);
  EXPECT_EQ(r.status, 0) << r.err;
  const std::string json = read_text(dir / (kernel + ".json"));
  EXPECT_EQ(json_value(json, "watchdog_resets"), 0.0) << kernel;
  return json_value(json, "attenuation_tail_db");
}

TEST(ProcessQ15, E3AttenuationWithinOneAndAHalfDbOfF64AtMinus20dBFS) {
  // E3 (seed 7, the demo's) at −20 dBFS: x and d scaled by g = 0.1 and
  // quantized to a PCM16 file; μ scaled by 1/g² so μσ² (speed and
  // misadjustment) is E3's. Both kernels read the same int16 samples.
  ScratchDir dir;
  anc::AncScenarioOptions so;
  so.seed = 7;
  const anc::AncScenario sc = anc::make_anc_scenario(so);
  const std::size_t n = sc.config.nodes, frames = 48000;
  const anc::AncSignals sg = anc::make_anc_signals(sc, frames, so.seed, 0);
  const double g = 0.1;
  I16 pcm(2 * n * frames);
  double p_x = 0.0;
  for (std::size_t i = 0; i < n * frames; ++i) {
    pcm[i] = anc::dsp::sat16(std::llround(sg.x[i] * g * 32768.0));
    pcm[n * frames + i] = anc::dsp::sat16(std::llround(sg.d[i] * g * 32768.0));
    p_x += std::pow(pcm[i] / 32768.0, 2);
  }
  const double level = 10.0 * std::log10(p_x / static_cast<double>(n * frames));
  ASSERT_NEAR(level, -20.0, 1.0) << "the noise is not at -20 dBFS";
  write_wav16(dir / "e3.wav", static_cast<int>(2 * n), 16000, pcm);

  std::ostringstream t;
  t.precision(17);
  t << "[network]\nnodes = " << n << "\ntopology = \"geometric\"\nradius = " << so.radius << "\nseed = " << so.seed
    << "\n[filter]\nkernel = \"q15\"\nfast_taps = " << so.fast_taps << "\nslow_taps = " << so.slow_taps
    << "\nmu_fast = " << so.mu / (g * g) << "\nmu_slow = " << so.mu / (g * g)
    << "\npost_shift = 0\n[paths]\nsecondary = [";
  for (std::size_t i = 0; i < sc.secondary.size(); ++i) t << (i ? ", " : "") << sc.secondary[i];
  t << "]\n";
  const double a_f64 = run_attenuation(dir, t.str(), "f64");
  const double a_q15 = run_attenuation(dir, t.str(), "q15");
  std::printf("E3 seed 7 at -20 dBFS, %zu frames, post_shift 0: steady-state attenuation f64 %.2f dB, q15 %.2f dB\n",
              frames, a_f64, a_q15);
  ASSERT_LT(a_f64, -10.0) << "the f64 reference does not control: the comparison would mean nothing";
  EXPECT_NEAR(a_q15, a_f64, 1.5);
}

// ------------------------------------------------------------ bad settings

/// A failing run: exit 1, one stderr line containing `message`, no file left.
void expect_rejected(const ScratchDir& dir, const std::string& config, const std::string& message) {
  write_text(dir / "c.toml", config);
  write_wav16(dir / "in.wav", 4, 16000, make_signals16(2, 500, 6));
  const auto before = dir.entries();
  const RunResult r = run_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                               dir / "y.wav", "--json", dir / "s.json"},
                              dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr: " << r.err;
  const auto after = dir.entries();
  EXPECT_EQ(std::set<std::string>(before.begin(), before.end()), std::set<std::string>(after.begin(), after.end()));
}

TEST(ProcessQ15Bad, PostShiftOutOfRangeNamesTheKey) {
  ScratchDir dir;
  expect_rejected(dir, q15_config(2, "post_shift = 8\n"), "c.toml: filter.post_shift must be in 0..7");
  expect_rejected(dir, q15_config(2, "post_shift = -1\n"), "c.toml: filter.post_shift must be in 0..7");
}

TEST(ProcessQ15Bad, StepSizeThatDoesNotFitQ15NamesTheKey) {
  ScratchDir dir;
  std::string text = q15_config(2);
  text.replace(text.find("mu_fast = 0.3"), 13, "mu_fast = 1.5");
  expect_rejected(dir, text, "c.toml: filter.mu_fast must be in [0, 1) for kernel q15");
}

TEST(ProcessQ15Bad, TapThatDoesNotFitQ15NamesTheKey) {
  ScratchDir dir;
  std::string text = q15_config(2);
  text.replace(text.find("secondary = [0.9, 0.3, -0.1]"), 28, "secondary = [0.9, 1.3, -0.1]");
  expect_rejected(dir, text, "c.toml: paths.secondary: tap 1 (1.300000) does not fit Q15");
  std::string prim =
      "[network]\nnodes = 2\n[filter]\nkernel = \"q15\"\n[paths]\nsecondary = [0.5]\nprimary = [0.5, 1.0]\n";
  write_text(dir / "p.toml", prim);
  write_wav16(dir / "x.wav", 2, 16000, I16(2 * 100, 0));
  const auto before = dir.entries();
  const RunResult r = run_anc({"process", "--config", dir / "p.toml", dir / "x.wav", dir / "out.wav"}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("p.toml: paths.primary tap 1 (1.000000) does not fit Q15 [-1, 1)"), std::string::npos) << r.err;
  EXPECT_EQ(dir.entries().size(), before.size());
}

}  // namespace

namespace {

// `anc demo --kernel q15`: the built-in default in Q15 reaches the Wiener
// floor of the same filter lengths (within 1 dB) on its PCM16 recording.
TEST(DemoQ15, ReachesTheWienerFloor) {
  ScratchDir dir;
  const RunResult r = run_anc({"demo", "--kernel", "q15", "--seconds", "2", "--out", dir / "demo"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("kernel q15"), std::string::npos) << r.out;
  const Audio16 rec = read_wav16(dir / "demo/recording.wav");
  EXPECT_EQ(rec.format & SF_FORMAT_SUBMASK, SF_FORMAT_PCM_16);
  EXPECT_EQ(rec.frames, 32000u);
  EXPECT_NE(read_text(dir / "demo/config.toml").find("kernel = \"q15\""), std::string::npos);
  const auto at = r.out.find("network attenuation: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const double tail = std::stod(r.out.substr(at + 21));
  const auto fl = r.out.find("Wiener floor ", at);
  ASSERT_NE(fl, std::string::npos);
  const double floor_db = std::stod(r.out.substr(fl + 13));
  EXPECT_LT(floor_db, -10.0);
  EXPECT_NEAR(tail, floor_db, 1.0);
}

}  // namespace
