// SPDX-License-Identifier: Apache-2.0
#include "anc/io/outputs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace anc::io {
namespace fs = std::filesystem;
namespace {

std::string errno_text(int e) { return std::strerror(e); }

bool stat_path(const std::string& p, struct stat& st) { return ::stat(p.c_str(), &st) == 0; }

bool same_file(const struct stat& a, const struct stat& b) { return a.st_dev == b.st_dev && a.st_ino == b.st_ino; }

std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

std::string named(const NamedPath& p) { return p.path + " (" + p.label + ")"; }

fs::path folder_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

// Temporary names alive now, for remove_temp_files_from_signal(): a fixed
// table (no allocation in the handler), claimed slot by slot.
constexpr std::size_t kSlots = 32, kSlotBytes = 4096;
std::array<std::atomic<int>, kSlots> g_slot_state{};  // 0 free, 1 being written, 2 ready
std::array<std::array<char, kSlotBytes>, kSlots> g_slot_path{};
std::atomic<unsigned> g_temp_counter{0};

int register_temp(const std::string& path) {
  if (path.size() >= kSlotBytes) return -1;
  for (std::size_t i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slot_state[i].compare_exchange_strong(expected, 1)) {
      std::memcpy(g_slot_path[i].data(), path.c_str(), path.size() + 1);
      g_slot_state[i].store(2);
      return static_cast<int>(i);
    }
  }
  return -1;  // more than kSlots at once: still removed on unwinding
}

void unregister_temp(int slot) noexcept {
  if (slot >= 0) g_slot_state[static_cast<std::size_t>(slot)].store(0);
}

}  // namespace

void check_outputs(std::span<const NamedPath> inputs, std::span<const NamedPath> outputs) {
  struct Seen {
    const NamedPath* p;
    struct stat st;
  };
  std::vector<Seen> in;
  for (const NamedPath& p : inputs) {
    struct stat st{};
    if (!p.path.empty() && stat_path(p.path, st)) in.push_back({&p, st});
  }
  std::vector<Seen> out_existing;
  std::vector<std::pair<const NamedPath*, fs::path>> out_new;
  for (const NamedPath& o : outputs) {
    if (o.path.empty()) continue;
    struct stat st{};
    if (stat_path(o.path, st)) {
      if (S_ISDIR(st.st_mode)) throw OutputError(named(o) + ": is a directory; name a file to write");
      if (!S_ISREG(st.st_mode) && !(o.direct_ok && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))))
        throw OutputError(named(o) + ": is " + kind_of(st.st_mode) + "; refusing to write or replace it");
      for (const Seen& i : in)
        if (same_file(st, i.st))
          throw OutputError(named(o) + ": is the same file as " + named(*i.p) + "; refusing to overwrite it");
      for (const Seen& j : out_existing)
        if (same_file(st, j.st))
          throw OutputError(named(o) + ": is the same file as " + named(*j.p) + "; give each output its own file");
      out_existing.push_back({&o, st});
      if (!S_ISREG(st.st_mode)) {  // written directly: the device itself must be writable
        if (::access(o.path.c_str(), W_OK) != 0) throw OutputError(named(o) + ": cannot write: " + errno_text(errno));
        continue;
      }
    } else {
      std::error_code ec;
      const fs::path canon = fs::weakly_canonical(o.path, ec);
      for (const auto& [j, c] : out_new)
        if (!ec && c == canon)
          throw OutputError(named(o) + ": is the same file as " + named(*j) + "; give each output its own file");
      out_new.emplace_back(&o, ec ? fs::path(o.path) : canon);
    }
    const fs::path dir = folder_of(o.path);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw OutputError(named(o) + ": folder " + dir.string() + " does not exist");
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
      throw OutputError(named(o) + ": cannot write in folder " + dir.string() + ": " + errno_text(errno));
  }
}

// ---------------------------------------------------------------- TempFile

TempFile::TempFile(std::string path, bool direct_ok) : path_(std::move(path)) {
  struct stat st{};
  const bool exists = stat_path(path_, st);
  if (exists && !S_ISREG(st.st_mode)) {
    if (!direct_ok || !(S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)))
      throw OutputError(path_ + ": is " + kind_of(st.st_mode) + "; refusing to write or replace it");
    fd_ = ::open(path_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd_ < 0) throw OutputError(path_ + ": cannot open: " + errno_text(errno));
    direct_ = true;
    return;
  }
  // An existing destination reached through a symlink: the link stays, its
  // target is replaced.
  std::error_code ec;
  target_ = exists ? fs::canonical(path_, ec).string() : path_;
  if (ec) target_ = path_;
  const fs::path dir = folder_of(target_);
  if (!fs::is_directory(dir, ec)) throw OutputError(path_ + ": folder " + dir.string() + " does not exist");
  for (int attempt = 0; attempt < 100 && fd_ < 0; ++attempt) {
    std::string name(".anc-");
    name.append(std::to_string(::getpid())).append("-").append(std::to_string(g_temp_counter.fetch_add(1)));
    name.append(".tmp");
    temp_ = (dir / name).string();
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST) throw OutputError(path_ + ": cannot create file: " + errno_text(errno));
  }
  if (fd_ < 0) throw OutputError(path_ + ": cannot create a temporary file");
  slot_ = register_temp(temp_);
}

TempFile::~TempFile() {
  if (!published_) discard();
}

void TempFile::discard() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  unregister_temp(slot_);
  slot_ = -1;
  temp_.clear();
}

void TempFile::write_all(std::string_view bytes) {
  if (fd_ < 0) throw OutputError(path_ + ": write after close");
  while (!bytes.empty()) {
    const ssize_t put = ::write(fd_, bytes.data(), bytes.size());
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) throw OutputError(path_ + ": write failed: " + errno_text(put < 0 ? errno : EIO));
    bytes.remove_prefix(static_cast<std::size_t>(put));
  }
}

void TempFile::finish() {
  if (finished_) return;
  if (fd_ < 0) throw OutputError(path_ + ": already closed");
  if (!direct_ && ::fsync(fd_) != 0) throw OutputError(path_ + ": cannot write: " + errno_text(errno));
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw OutputError(path_ + ": cannot write: " + errno_text(errno));
  finished_ = true;
}

void TempFile::publish() {
  if (published_) return;
  finish();
  if (!direct_ && std::rename(temp_.c_str(), target_.c_str()) != 0)
    throw OutputError(path_ + ": cannot rename the temporary file into place: " + errno_text(errno));
  unregister_temp(slot_);
  slot_ = -1;
  temp_.clear();
  published_ = true;
}

void publish_all(std::span<TempFile* const> files) {
  for (TempFile* f : files)
    if (f) f->finish();
  // Every destination that exists keeps a second name (a hard link in its
  // folder) until all renames succeeded, so that a rename failing after
  // others puts the earlier ones back: old files restored, new ones removed.
  struct Kept {
    TempFile* f;
    std::string backup;
    int slot;
  };
  std::vector<Kept> kept;
  for (TempFile* f : files) {
    if (!f || f->direct_ || f->published_) continue;
    Kept k{f, "", -1};
    struct stat st{};
    if (stat_path(f->target_, st)) {
      std::string b = (folder_of(f->target_) / (".anc-" + std::to_string(::getpid()) + "-" +
                                                std::to_string(g_temp_counter.fetch_add(1)) + ".old"))
                          .string();
      if (::link(f->target_.c_str(), b.c_str()) == 0) {
        k.backup = std::move(b);
        k.slot = register_temp(k.backup);
      }
    }
    kept.push_back(std::move(k));
  }
  const auto drop_backups = [&] {
    for (Kept& k : kept) {
      if (!k.backup.empty()) ::unlink(k.backup.c_str());
      unregister_temp(k.slot);
    }
  };
  std::size_t done = 0;
  try {
    for (; done < kept.size(); ++done) kept[done].f->publish();
  } catch (const OutputError& e) {
    for (std::size_t i = 0; i < done; ++i) {
      Kept& k = kept[i];
      if (!k.backup.empty()) {
        if (::rename(k.backup.c_str(), k.f->target_.c_str()) == 0) k.backup.clear();
      } else {
        ::unlink(k.f->target_.c_str());
      }
    }
    drop_backups();
    throw OutputError(std::string(e.what()) + "; no output was published" +
                      (done ? " (the " + std::to_string(done) + " renamed before were put back)" : std::string()));
  }
  drop_backups();
}

void write_text_file(const std::string& path, std::string_view text, bool direct_ok) {
  TempFile f(path, direct_ok);
  f.write_all(text);
  f.publish();
}

void remove_temp_files_from_signal() noexcept {
  for (std::size_t i = 0; i < kSlots; ++i)
    if (g_slot_state[i].load() == 2) ::unlink(g_slot_path[i].data());
}

}  // namespace anc::io
