// SPDX-License-Identifier: Apache-2.0
// Helpers for tests that run the `anc` binary on real files, as a user would:
// a scratch folder, WAV files written and read with libsndfile directly (not
// through anc::io), and a child-process runner that captures stdout, stderr,
// the exit status and the child's resource usage (wait4).
#pragma once

#include <fcntl.h>
#include <sndfile.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef ANC_EXE
#  error "ANC_EXE (path of the anc executable) must be defined by the build"
#endif

extern char** environ;

namespace anc_test {

namespace fs = std::filesystem;

/// A fresh folder under the temp dir, removed with its contents at the end.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (fs::temp_directory_path() / "anc-test-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }
  /// Every entry of the folder (to check that nothing was left behind).
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename().string());
    return out;
  }

 private:
  fs::path path_;
};

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

inline std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// Interleaved samples of a sound file.
struct Audio {
  int channels = 0;
  int rate = 0;
  int format = 0;
  std::vector<double> samples;  // frames × channels, interleaved
  std::size_t frames() const { return channels ? samples.size() / static_cast<std::size_t>(channels) : 0; }
  double at(std::size_t frame, int ch) const {
    return samples[frame * static_cast<std::size_t>(channels) + static_cast<std::size_t>(ch)];
  }
};

/// Writes `planar` (channel c at [c·frames, (c+1)·frames)) to a WAV file.
inline void write_wav(const std::string& path, int channels, int rate, int subtype, const std::vector<double>& planar) {
  SF_INFO info{};
  info.channels = channels;
  info.samplerate = rate;
  info.format = SF_FORMAT_WAV | subtype;
  SNDFILE* sf = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!sf) throw std::runtime_error(path + ": " + sf_strerror(nullptr));
  const std::size_t frames = planar.size() / static_cast<std::size_t>(channels);
  std::vector<double> inter(planar.size());
  for (std::size_t t = 0; t < frames; ++t)
    for (int c = 0; c < channels; ++c)
      inter[t * static_cast<std::size_t>(channels) + static_cast<std::size_t>(c)] =
          planar[static_cast<std::size_t>(c) * frames + t];
  if (sf_writef_double(sf, inter.data(), static_cast<sf_count_t>(frames)) != static_cast<sf_count_t>(frames))
    throw std::runtime_error(path + ": short write");
  sf_close(sf);
}

inline Audio read_audio(const std::string& path) {
  SF_INFO info{};
  SNDFILE* sf = sf_open(path.c_str(), SFM_READ, &info);
  if (!sf) throw std::runtime_error(path + ": " + sf_strerror(nullptr));
  Audio a;
  a.channels = info.channels;
  a.rate = info.samplerate;
  a.format = info.format;
  a.samples.resize(static_cast<std::size_t>(info.frames) * static_cast<std::size_t>(info.channels));
  const sf_count_t got = sf_readf_double(sf, a.samples.data(), info.frames);
  sf_close(sf);
  if (got != info.frames) throw std::runtime_error(path + ": short read");
  return a;
}

struct RunResult {
  int status = -1;  // exit code, or -1 if killed by a signal
  std::string out, err;
  long max_rss_kb = 0;
};

/// Starts `anc args...` with stdout/stderr into the files named; returns its pid.
inline pid_t spawn_anc(const std::vector<std::string>& args, const std::string& out_path, const std::string& err_path) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all{ANC_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, ANC_EXE, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " ANC_EXE);
  return pid;
}

/// Runs `anc args...` with stdout/stderr captured in files of `dir`.
inline RunResult run_anc(const std::vector<std::string>& args, const ScratchDir& dir) {
  const std::string out_path = dir / ".stdout", err_path = dir / ".stderr";
  const pid_t pid = spawn_anc(args, out_path, err_path);
  int status = 0;
  struct rusage ru{};
  ::wait4(pid, &status, 0, &ru);  // the usage of this child alone
  RunResult r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out_path);
  r.err = read_text(err_path);
  r.max_rss_kb = ru.ru_maxrss;
  std::error_code ec;
  fs::remove(out_path, ec);
  fs::remove(err_path, ec);
  return r;
}

}  // namespace anc_test
