// SPDX-License-Identifier: Apache-2.0
// Memory stays flat as files grow: the peak resident set of `anc process` on
// a 10-minute and on a 1-minute 16-node recording differ by less than 10 %.
// Measured on the child process itself (wait4's rusage, the per-child form of
// getrusage(RUSAGE_CHILDREN)), not by timing. Were the file held in memory,
// the 10-minute run would need 10x the sample memory (tens to hundreds of MB).
//
// To keep the test quick the recordings are 8 kHz, 16 channels x_1..x_16
// (d synthesized from paths.primary), PCM16, and the filters are short.
#include <gtest/gtest.h>

#include <cstdint>

#include "anc_cli.hpp"

namespace {

using namespace anc_test;

constexpr int kNodes = 16;
constexpr int kRate = 8000;

void write_noise_wav(const std::string& path, std::size_t frames) {
  SF_INFO info{};
  info.channels = kNodes;
  info.samplerate = kRate;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* sf = sf_open(path.c_str(), SFM_WRITE, &info);
  ASSERT_NE(sf, nullptr) << sf_strerror(nullptr);
  std::vector<short> chunk(8192 * kNodes);
  std::uint32_t state = 12345;
  for (std::size_t done = 0; done < frames;) {
    const std::size_t n = std::min<std::size_t>(8192, frames - done);
    for (std::size_t i = 0; i < n * kNodes; ++i) {
      state = state * 1664525u + 1013904223u;  // LCG: cheap, deterministic noise at about -12 dBFS
      chunk[i] = static_cast<short>(static_cast<std::int32_t>(state >> 16) / 4 - 8192);
    }
    ASSERT_EQ(sf_writef_short(sf, chunk.data(), static_cast<sf_count_t>(n)), static_cast<sf_count_t>(n));
    done += n;
  }
  sf_close(sf);
}

TEST(Memory, PeakRssDoesNotGrowWithFileLength) {
  ScratchDir dir;
  write_text(dir / "c.toml",
             "[audio]\nsample_rate = 8000\nblock_size = 256\n[network]\nnodes = 16\ncombination = \"none\"\n"
             "[filter]\nfast_taps = 4\nslow_taps = 2\nmu_fast = 0.001\nmu_slow = 0.001\n"
             "[paths]\nsecondary = [1.0, 0.5]\nprimary = [0.5, 0.25]\n");
  long rss[2] = {0, 0};
  const std::size_t minutes[2] = {1, 10};
  for (int i = 0; i < 2; ++i) {
    const std::size_t frames = minutes[i] * 60 * kRate;
    write_noise_wav(dir / "in.wav", frames);
    const RunResult r = run_anc(
        {"process", "--config", dir / "c.toml", dir / "in.wav", dir / "out.wav", "--quiet", "--json", dir / "s.json"},
        dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(read_text(dir / "s.json").find("\"frames\": " + std::to_string(frames) + ","), std::string::npos);
    rss[i] = r.max_rss_kb;
    std::error_code ec;
    fs::remove(dir / "in.wav", ec);
    fs::remove(dir / "out.wav", ec);
  }
  RecordProperty("rss_1min_kb", std::to_string(rss[0]));
  RecordProperty("rss_10min_kb", std::to_string(rss[1]));
  std::printf("peak RSS: 1 minute %ld kB, 10 minutes %ld kB (input %zu MB)\n", rss[0], rss[1],
              static_cast<std::size_t>(600) * kRate * kNodes * 2 / 1000000);
  ASSERT_GT(rss[0], 0);
  EXPECT_LT(std::abs(static_cast<double>(rss[1] - rss[0])) / static_cast<double>(rss[0]), 0.10);
}

}  // namespace
