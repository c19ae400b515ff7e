// SPDX-License-Identifier: Apache-2.0
// Hardening: the anc binary as a hostile but realistic user runs
// it. Each test is one class of failure found: a user's file destroyed, a
// partial result left behind or a failed write reported as success, NaN
// written, a WAV beyond 4 GiB, crashes on CLI numbers, unbounded inputs,
// Ctrl-C and other signals, and the smaller items.
#include <gtest/gtest.h>

#include <signal.h>
#include <sndfile.h>
#include <sys/stat.h>
#include <sys/time.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "anc/io/config.hpp"
#include "anc/io/outputs.hpp"
#include "anc/io/sound_file.hpp"
#include "anc/io/taps_file.hpp"
#include "anc/sim/scenario.hpp"
#include "anc_cli.hpp"

namespace {

using namespace anc_test;

std::string config_text(const std::string& extra_filter = "",
                        const std::string& paths = "secondary = [0.9, 0.3, -0.1]\n",
                        const std::string& audio = "block_size = 64\n") {
  return "[audio]\n" + audio +
         "[network]\nnodes = 2\n[filter]\nfast_taps = 8\nslow_taps = 4\nmu_fast = 0.01\n"
         "mu_slow = 0.01\n" +
         extra_filter + "[paths]\n" + paths;
}

/// A 2-node input (x_1, x_2, d_1, d_2) of `frames` frames, float WAV.
void write_input(const std::string& path, std::size_t frames = 4000, int subtype = SF_FORMAT_FLOAT) {
  std::vector<double> s(4 * frames);
  for (std::size_t i = 0; i < s.size(); ++i)
    s[i] = 0.3 * std::sin(0.37 * static_cast<double>(i)) * ((i * 7919) % 13 < 6 ? 1 : -1);
  write_wav(path, 4, 16000, subtype, s);
}

std::string bytes_of(const std::string& path) { return read_text(path); }

/// Names in the folder that look like a temporary output.
std::vector<std::string> temp_files(const ScratchDir& dir) {
  std::vector<std::string> t;
  for (const auto& e : dir.entries())
    if (e.find(".tmp") != std::string::npos) t.push_back(e);
  return t;
}

struct Files {
  ScratchDir dir;
  std::string cfg = dir / "c.toml", in = dir / "in.wav", out = dir / "out.wav", y = dir / "y.wav",
              json = dir / "s.json";
  explicit Files(const std::string& config = config_text(), std::size_t frames = 4000) {
    write_text(cfg, config);
    write_input(in, frames);
  }
  RunResult process(std::vector<std::string> extra = {}) {
    std::vector<std::string> a{"process", "--config", cfg, in, out, "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return run_anc(a, dir);
  }
};

// ------------------------------------------------ 1. never destroy a user's file

TEST(SameFile, OutputThatIsTheInputIsRefusedAndTheInputKept) {
  Files f;
  const std::string before = bytes_of(f.in);
  // The same file by another spelling, a hard link and a symlink.
  fs::create_directory(f.dir / "sub");
  fs::create_hard_link(f.in, f.dir / "hard.wav");
  fs::create_symlink(f.in, f.dir / "soft.wav");
  for (const std::string& same : {f.in, f.dir / "sub/../in.wav", f.dir / "hard.wav", f.dir / "soft.wav"}) {
    const RunResult r = run_anc({"process", "--config", f.cfg, f.in, same, "--quiet"}, f.dir);
    EXPECT_EQ(r.status, 1) << same;
    EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
    EXPECT_EQ(bytes_of(f.in), before) << same;
  }
  EXPECT_TRUE(temp_files(f.dir).empty());
}

TEST(SameFile, AntiNoiseJsonAndConfigCollisionsAreRefused) {
  Files f;
  const std::string in_before = bytes_of(f.in), cfg_before = bytes_of(f.cfg);
  const std::vector<std::vector<std::string>> cases = {{"--anti-noise", f.in},  {"--json", f.in},
                                                       {"--json", f.out},       {"--anti-noise", f.out},
                                                       {"--anti-noise", f.cfg}, {"--json", f.cfg}};
  for (const auto& c : cases) {
    const RunResult r = f.process(c);
    EXPECT_EQ(r.status, 1) << c[0] << " " << c[1];
    EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(f.out)) << c[0] << " " << c[1];
  }
  // The residual written over the configuration.
  const RunResult r = run_anc({"process", "--config", f.cfg, f.in, f.cfg, "--quiet"}, f.dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(bytes_of(f.in), in_before);
  EXPECT_EQ(bytes_of(f.cfg), cfg_before);
}

TEST(SameFile, TapsFilesOfTheConfigurationAreInputs) {
  Files f;
  write_text(f.dir / "s.txt", "0.9 0.3 -0.1\n");
  write_text(f.dir / "p.txt", "1.0 0.5\n");
  write_text(f.cfg, config_text("", "secondary_file = \"s.txt\"\nsecondary_model_file = \"s.txt\"\n"));
  fs::create_symlink(f.dir / "s.txt", f.dir / "s_link.txt");
  const std::string taps_before = bytes_of(f.dir / "s.txt");
  // As the residual, the anti-noise or the JSON, by name or through a link.
  const std::vector<std::vector<std::string>> cases = {
      {"process", "--config", f.cfg, f.in, f.dir / "s.txt"},
      {"process", "--config", f.cfg, f.in, f.dir / "s_link.txt"},
      {"process", "--config", f.cfg, f.in, f.out, "--anti-noise", f.dir / "s.txt"},
      {"process", "--config", f.cfg, f.in, f.out, "--json", f.dir / "s_link.txt"}};
  for (const auto& c : cases) {
    const RunResult r = run_anc(c, f.dir);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("paths.secondary"), std::string::npos) << r.err;
    EXPECT_EQ(bytes_of(f.dir / "s.txt"), taps_before);
    EXPECT_FALSE(fs::exists(f.out));
  }
  // A primary-path file too (input x only).
  write_text(f.cfg, config_text("", "secondary = [0.9]\nprimary_file = \"p.txt\"\n"));
  std::vector<double> x(2 * 1000, 0.1);
  write_wav(f.in, 2, 16000, SF_FORMAT_FLOAT, x);
  const RunResult r = run_anc({"process", "--config", f.cfg, f.in, f.dir / "p.txt", "--quiet"}, f.dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("paths.primary_file"), std::string::npos) << r.err;
  EXPECT_EQ(bytes_of(f.dir / "p.txt"), "1.0 0.5\n");
  // anc identify --out: never the configuration or a taps file it reads
  // (refused before any audio device is opened).
  write_text(f.cfg, config_text("", "secondary_file = \"s.txt\"\n"));
  for (const std::string& out : {f.cfg, f.dir / "s_link.txt"}) {
    const RunResult ri = run_anc({"identify", "--config", f.cfg, "--out", out}, f.dir);
    EXPECT_EQ(ri.status, 1) << ri.err;
    EXPECT_NE(ri.err.find("same file"), std::string::npos) << ri.err;
  }
  EXPECT_EQ(bytes_of(f.dir / "s.txt"), taps_before);
  EXPECT_TRUE(temp_files(f.dir).empty());
}

TEST(SameFile, DevicesAndFifosAreNeverReplaced) {
  Files f;
  const std::string fifo = f.dir / "fifo.wav";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  for (const std::string& dest : {std::string("/dev/null"), fifo}) {
    const RunResult r = run_anc({"process", "--config", f.cfg, f.in, dest, "--quiet"}, f.dir);
    EXPECT_EQ(r.status, 1) << dest;
    EXPECT_NE(r.err.find("refusing"), std::string::npos) << r.err;
  }
  struct stat st{};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  // The JSON summary may go to a device: written directly, /dev/null stays.
  const RunResult r = f.process({"--json", "/dev/null"});
  EXPECT_EQ(r.status, 0) << r.err;
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_TRUE(fs::exists(f.out));
}

// ------------------------------------------------ 2. all outputs or none; a failed write is never exit 0

TEST(AllOrNothing, BadJsonOrAntiNoiseDestinationLeavesNoResidual) {
  Files f;
  fs::create_directory(f.dir / "adir");
  const std::vector<std::vector<std::string>> cases = {
      {"--json", f.dir / "missing/s.json"}, {"--anti-noise", f.dir / "adir"}, {"--json", f.dir / "adir"}};
  for (const auto& c : cases) {
    const RunResult r = f.process(c);
    EXPECT_EQ(r.status, 1) << c[1];
    EXPECT_NE(r.err.find(c[1]), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(f.out)) << c[1];
    EXPECT_FALSE(fs::exists(f.y));
  }
  EXPECT_TRUE(temp_files(f.dir).empty());
}

TEST(AllOrNothing, FullDeviceForTheJsonIsAFailureAndNothingIsPublished) {
  Files f;
  const RunResult r = f.process({"--anti-noise", f.y, "--json", "/dev/full"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("/dev/full"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(f.out));
  EXPECT_FALSE(fs::exists(f.y));
  EXPECT_TRUE(temp_files(f.dir).empty());
}

/// A write error on a regular file (the file-size limit as a stand-in for a
/// full disk: EFBIG instead of ENOSPC, the same failed write()).
TEST(AllOrNothing, WriteErrorOnAnOutputFileIsExitOneAndNothingLeft) {
  Files f("", 0);
  write_text(f.cfg, config_text());
  write_input(f.in, 200000);  // 3.2 MB in, 1.6 MB of float residual out
  struct rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  void (*old_handler)(int) = ::signal(SIGXFSZ, SIG_IGN);  // inherited: write() fails with EFBIG
  struct rlimit small = old;
  small.rlim_cur = 512 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const RunResult r = f.process({"--json", f.json});
  ::setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("out.wav"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(f.out));
  EXPECT_FALSE(fs::exists(f.json));
  EXPECT_TRUE(temp_files(f.dir).empty());
}

/// publish_all when a rename fails after another succeeded: the one renamed
/// is put back (an existing destination gets its old bytes, a new one is
/// removed), the error names the file, and no temporary or backup is left.
TEST(AllOrNothing, RenameFailingAfterAnotherPutsTheFirstBack) {
  for (const bool first_existed : {true, false}) {
    ScratchDir dir;
    fs::create_directory(dir / "a");
    fs::create_directory(dir / "b");
    const std::string first = dir / "a/first.wav", second = dir / "b/second.json";
    if (first_existed) write_text(first, "old bytes");
    {
      anc::io::TempFile f1(first), f2(second);
      f1.write_all("new first");
      f2.write_all("new second");
      fs::create_directory(second);  // now a directory: renaming onto it fails (EISDIR)
      write_text(second + "/keep", "x");
      anc::io::TempFile* const set[] = {&f1, &f2};
      try {
        anc::io::publish_all(set);
        ADD_FAILURE() << "publish_all succeeded";
      } catch (const anc::io::OutputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("second.json"), std::string::npos) << m;
        EXPECT_NE(m.find("no output was published"), std::string::npos) << m;
      }
    }  // the unpublished one's temporary file goes with it
    if (first_existed) {
      EXPECT_EQ(bytes_of(first), "old bytes");
    } else {
      EXPECT_FALSE(fs::exists(first));
    }
    EXPECT_EQ(bytes_of(second + "/keep"), "x");
    for (const auto* d : {"a", "b"})
      for (const auto& e : fs::directory_iterator(dir / d))
        EXPECT_EQ(e.path().filename().string().rfind(".anc-", 0), std::string::npos) << e.path();
  }
  // And when every rename succeeds, the backups of the old files are gone.
  ScratchDir dir;
  const std::string a = dir / "a.wav", b = dir / "b.wav";
  write_text(a, "old a");
  anc::io::TempFile f1(a), f2(b);
  f1.write_all("new a");
  f2.write_all("new b");
  anc::io::TempFile* const set[] = {&f1, &f2};
  anc::io::publish_all(set);
  EXPECT_EQ(bytes_of(a), "new a");
  EXPECT_EQ(bytes_of(b), "new b");
  EXPECT_TRUE(temp_files(dir).empty());
  for (const auto& e : dir.entries()) EXPECT_EQ(e.rfind(".anc-", 0), std::string::npos) << e;
}

// ------------------------------------------------ 3. no NaN out

TEST(NoNanOut, F32TapBeyondFloatRangeIsRejectedNamingTheKey) {
  const std::pair<std::string, std::string> cases[] = {{"secondary = [1e39]\n", "paths.secondary"},
                                                       {"secondary = [0.9]\nprimary = [1e39, 0.5]\n", "paths.primary"}};
  for (const auto& [paths, key] : cases) {
    Files f(config_text("", paths));
    const RunResult r = f.process();
    EXPECT_EQ(r.status, 1) << paths;
    EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("32-bit float"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(f.out));
  }
  // f64 holds 1e39: accepted (the watchdog keeps the output finite).
  Files f(config_text("kernel = \"f64\"\n", "secondary = [1e39]\n"));
  const RunResult r = f.process();
  EXPECT_TRUE(r.status == 0 || r.status == 3) << r.err;
  const Audio a = read_audio(f.out);
  for (double v : a.samples) ASSERT_TRUE(std::isfinite(v));
}

TEST(NoNanOut, WriterTurnsNonFiniteSamplesIntoZerosAndCountsThem) {
  ScratchDir dir;
  for (const int sub : {SF_FORMAT_FLOAT, SF_FORMAT_PCM_16}) {
    const std::string path = dir / (sub == SF_FORMAT_FLOAT ? "f.wav" : "i.wav");
    std::vector<float> planar = {0.5f,   std::numeric_limits<float>::quiet_NaN(),
                                 -0.25f, std::numeric_limits<float>::infinity(),
                                 0.125f, -std::numeric_limits<float>::infinity()};
    anc::io::SoundWriter w(path, 2, 16000, SF_FORMAT_WAV | sub);
    w.write(planar.data(), 3, 3);  // channel 0: 0.5, NaN, -0.25; channel 1: Inf, 0.125, -Inf
    EXPECT_EQ(w.nonfinite(0), 1u);
    EXPECT_EQ(w.nonfinite(1), 2u);
    w.commit();
    const Audio a = read_audio(path);
    ASSERT_EQ(a.frames(), 3u);
    EXPECT_NEAR(a.at(0, 0), 0.5, 1e-4);
    EXPECT_EQ(a.at(1, 0), 0.0);
    EXPECT_NEAR(a.at(2, 0), -0.25, 1e-4);
    EXPECT_EQ(a.at(0, 1), 0.0);
    EXPECT_NEAR(a.at(1, 1), 0.125, 1e-4);
    EXPECT_EQ(a.at(2, 1), 0.0);
  }
}

// ------------------------------------------------ 4. RF64 beyond 4 GiB

TEST(Rf64, WavThatCanExceed4GiBBecomesRf64) {
  using anc::io::output_format;
  using anc::io::SampleFormat;
  const int in = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
  // 10 channels of float: 4 GiB is 107,374,182 frames.
  EXPECT_EQ(output_format(in, SampleFormat::same, "o.wav", 10, 16000, 1000000) & SF_FORMAT_TYPEMASK, SF_FORMAT_WAVEX);
  EXPECT_EQ(output_format(in, SampleFormat::same, "o.wav", 10, 16000, 107000000) & SF_FORMAT_TYPEMASK, SF_FORMAT_WAVEX);
  EXPECT_EQ(output_format(in, SampleFormat::same, "o.wav", 10, 16000, 107400000) & SF_FORMAT_TYPEMASK, SF_FORMAT_RF64);
  EXPECT_EQ(output_format(in, SampleFormat::same, "o.wav", 1, 16000, 1100000000) & SF_FORMAT_TYPEMASK, SF_FORMAT_RF64);
  // PCM16 is half the size: the same frames still fit.
  EXPECT_EQ(output_format(in, SampleFormat::pcm16, "o.wav", 10, 16000, 107400000) & SF_FORMAT_TYPEMASK,
            SF_FORMAT_WAVEX);
  EXPECT_THROW(output_format(in, SampleFormat::same, "o.aiff", 2, 16000, 600000000), anc::io::SoundFileError);
  EXPECT_EQ(output_format(in, SampleFormat::same, "o.w64", 2, 16000, 600000000) & SF_FORMAT_TYPEMASK, SF_FORMAT_W64);
}

TEST(Rf64, Rf64WriterOfASmallFileGivesAPlainWav) {
  ScratchDir dir;
  const std::string path = dir / "small.wav";
  std::vector<float> planar(2 * 100, 0.25f);
  anc::io::SoundWriter w(path, 2, 16000, SF_FORMAT_RF64 | SF_FORMAT_FLOAT);
  w.write(planar.data(), 100, 100);
  w.commit();
  const Audio a = read_audio(path);
  const int major = a.format & SF_FORMAT_TYPEMASK;  // libsndfile downgrades to WAVE_FORMAT_EXTENSIBLE
  EXPECT_TRUE(major == SF_FORMAT_WAV || major == SF_FORMAT_WAVEX) << std::hex << major;
  ASSERT_EQ(a.frames(), 100u);
  EXPECT_EQ(a.at(99, 1), 0.25);
}

// ------------------------------------------------ 5. CLI numbers

TEST(CliNumbers, NonFiniteAndHugeNumbersAreUsageErrors) {
  ScratchDir dir;
  const std::vector<std::vector<std::string>> cases = {
      {"demo", "--seconds", "nan", "--out", dir / "d"},
      {"demo", "--seconds", "inf", "--out", dir / "d"},
      {"demo", "--seconds", "1e12", "--out", dir / "d"},
      {"demo", "--seconds", "-1", "--out", dir / "d"},
      {"bench", "--seconds", "nan"},
      {"bench", "--seconds", "1e400"},
      {"experiment", "e1-topology", "--out", dir / "e", "--threads", "100000"}};
  for (const auto& c : cases) {
    const RunResult r = run_anc(c, dir);
    EXPECT_EQ(r.status, 2) << c[0] << " " << c[2] << ": " << r.err;
    EXPECT_LT(r.err.size(), 300u) << r.err;  // no 309-digit DBL_MAX
    EXPECT_EQ(r.err.find("std::"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "d"));
}

TEST(CliNumbers, ExperimentChecksOutBeforeSimulating) {
  ScratchDir dir;
  write_text(dir / "file", "x");
  const RunResult r = run_anc({"experiment", "e1-topology", "--out", dir / "file/sub", "--no-plot"}, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("trial"), std::string::npos);
}

// ------------------------------------------------ 6. unbounded inputs

TEST(Bounds, HugeSizeKeysNameTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[filter]\nfast_taps = 100000000", "filter.fast_taps"},
      {"[rates]\ndecimation = 1000000000", "rates.decimation"},
      {"[rates]\ndecimator_taps = 100000000", "rates.decimator_taps"},
      {"[network]\nnodes = 2\ncombine_every = 100000000000", "network.combine_every"},
      {"[audio]\nblock_size = 1048576\n[network]\nnodes = 64", "audio.block_size"},
      {"[network]\nnodes = 4096\n[filter]\nfast_taps = 60000", "network.nodes"}};
  for (const auto& [text, key] : cases) {
    std::string cfg = text + "\n[paths]\nsecondary = [0.5]\n";
    if (cfg.find("[network]") == std::string::npos) cfg = "[network]\nnodes = 2\n" + cfg;
    try {
      (void)anc::io::parse_config(cfg, "c.toml");
      ADD_FAILURE() << key << " accepted";
    } catch (const anc::io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(Bounds, TextFilesAreReadWithACap) {
  ScratchDir dir;
  const std::string sparse = dir / "sparse.txt";
  {
    std::ofstream(sparse).put('1');
    fs::resize_file(sparse, std::uintmax_t{2} << 30);  // 2 GB, sparse
  }
  for (const std::string& bad : {std::string("/dev/zero"), sparse}) {
    EXPECT_THROW(anc::io::load_config(bad), anc::io::ConfigError) << bad;
    try {
      (void)anc::io::read_taps_file(bad);
      ADD_FAILURE() << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("larger than"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  // A directory is named as one.
  try {
    (void)anc::io::load_config(dir.path().string());
    ADD_FAILURE();
  } catch (const anc::io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
  try {
    (void)anc::io::read_taps_file(dir.path().string());
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------ 7. signals

/// Waits until a temporary output exists in `dir` (the run is under way).
bool wait_for_temp(const ScratchDir& dir, pid_t pid) {
  for (int i = 0; i < 3000; ++i) {
    if (!temp_files(dir).empty()) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// Large blocks and long filters: one block is tens of seconds of work, so
/// a cancel seen only between blocks would take that long.
std::string slow_config() {
  return "[audio]\nblock_size = 65536\n[network]\nnodes = 8\ntopology = \"full\"\n[filter]\nfast_taps = 4096\n"
         "slow_taps = 2048\nmu_fast = 0.0001\nmu_slow = 0.0001\n[paths]\nsecondary = [0.9, 0.3, -0.1]\n";
}

TEST(Signals, EverySignalRemovesTheTemporaryFiles) {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) {
    ScratchDir dir;
    write_text(dir / "c.toml", slow_config());
    std::vector<double> s(16 * 200000, 0.1);
    write_wav(dir / "in.wav", 16, 16000, SF_FORMAT_FLOAT, s);
    const pid_t pid = spawn_anc({"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--anti-noise",
                                 dir / "y.wav", "--json", dir / "s.json", "--quiet"},
                                dir / ".out", dir / ".err");
    ASSERT_TRUE(wait_for_temp(dir, pid)) << read_text(dir / ".err");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(pid, sig);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(WIFEXITED(status)) << "signal " << sig << " killed it";
    EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 130) << read_text(dir / ".err");
    // One block of this configuration is minutes of work: 20 s is a bound
    // that only a cancel seen inside the block meets (typically < 0.2 s).
    EXPECT_LT(secs, 20.0) << "signal " << sig;
    EXPECT_TRUE(temp_files(dir).empty()) << "signal " << sig;
    EXPECT_FALSE(fs::exists(dir / "out.wav"));
    EXPECT_FALSE(fs::exists(dir / "s.json"));
  }
}

// ------------------------------------------------ 8. anc demo streamed

/// Peak memory of 2 s and of 30 s of demo: held in memory, the 28 s more
/// would add 6 MB a second (about 180 MB); streamed, the difference is small.
TEST(DemoStream, MemoryIsFlatInTheLength) {
  ScratchDir dir;
  const RunResult short_run = run_anc({"demo", "--seconds", "2", "--out", dir / "a"}, dir);
  ASSERT_EQ(short_run.status, 0) << short_run.err;
  const RunResult long_run = run_anc({"demo", "--seconds", "30", "--out", dir / "b"}, dir);
  ASSERT_EQ(long_run.status, 0) << long_run.err;
  EXPECT_LT(long_run.max_rss_kb - short_run.max_rss_kb, 40 * 1024)
      << short_run.max_rss_kb << " kB for 2 s, " << long_run.max_rss_kb << " kB for 30 s";
  EXPECT_EQ(read_audio(dir / "b/residual.wav").frames(), 30u * 16000u);
}

/// The streamed recording is sample for sample the in-memory scenario
/// (make_anc_signals), to float precision.
TEST(DemoStream, RecordingEqualsTheInMemoryScenario) {
  ScratchDir dir;
  const RunResult r = run_anc({"demo", "--seconds", "0.5", "--out", dir / "d"}, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  anc::AncScenarioOptions so;
  so.seed = 7;  // the demo's default --seed
  const anc::AncScenario sc = anc::make_anc_scenario(so);
  const std::size_t frames = 8000, n = sc.config.nodes;
  const anc::AncSignals sig = anc::make_anc_signals(sc, frames, 7, 0);
  const Audio a = read_audio(dir / "d/recording.wav");
  ASSERT_EQ(a.frames(), frames);
  ASSERT_EQ(a.channels, static_cast<int>(2 * n));
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t t = 0; t < frames; ++t) {
      ASSERT_EQ(a.at(t, static_cast<int>(k)), static_cast<double>(static_cast<float>(sig.x[k * frames + t])));
      ASSERT_EQ(a.at(t, static_cast<int>(n + k)), static_cast<double>(static_cast<float>(sig.d[k * frames + t])));
    }
}

// ------------------------------------------------ 9. smaller items

TEST(Smaller, LongestLegalOutputNameIsWritten) {
  Files f;
  const std::string name(255 - 4, 'r');
  const std::string out = f.dir / (name + ".wav");
  const RunResult r = run_anc({"process", "--config", f.cfg, f.in, out, "--quiet"}, f.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(out));
}

TEST(Smaller, FractionalSampleRateMessageIsNotContradictory) {
  Files f(config_text("", "secondary = [0.9, 0.3, -0.1]\n", "sample_rate = 16000.4\nblock_size = 64\n"));
  const RunResult r = f.process();
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("16000.4"), std::string::npos) << r.err;
}

TEST(Smaller, RawBytesAreNotEchoed) {
  ScratchDir dir;
  write_text(dir / "t.txt", std::string("0.5\n\x01\xff\x1b[2J\n", 10));
  try {
    (void)anc::io::read_taps_file(dir / "t.txt");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    for (const char c : m) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "byte " << static_cast<int>(c) << " in " << m;
    EXPECT_NE(m.find("\\x01"), std::string::npos) << m;
  }
  try {
    (void)anc::io::parse_config(std::string("[network]\nnodes = 2\n\"\x01\xfe\" = 1\n"), "c.toml");
    ADD_FAILURE();
  } catch (const anc::io::ConfigError& e) {
    for (const char c : std::string(e.what())) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << e.what();
  }
}

}  // namespace
