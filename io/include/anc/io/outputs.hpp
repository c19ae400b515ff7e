// SPDX-License-Identifier: Apache-2.0
// Output-file safety for every command that writes files (anc process, anc
// demo, anc cluster, ...): a user's file is never destroyed by mistake and
// nothing partial is left behind as if complete (SPEC §10).
//
//  - check_outputs() runs before any work: no output may be the same file as
//    an input, the configuration or another output (compared by identity,
//    st_dev/st_ino, whatever the spelling: symlinks, hard links, "./x"); an
//    existing destination must be a regular file, or, for outputs that allow
//    it (text such as a JSON summary), a device or FIFO that is written
//    directly; a directory, socket or device is never replaced; the folder
//    must exist and be writable.
//  - TempFile writes under a short temporary name in the destination's folder
//    (so a 255-byte destination name still works and the rename is atomic);
//    publish() renames it into place; destroyed unpublished it removes itself.
//  - publish_all() publishes a set of finished files together: every file is
//    written and closed first (a full disk or any write error throws before
//    anything is renamed), then all are renamed; if a rename fails after
//    others, those are undone (existing destinations keep a hard link until
//    the end, so their old files come back).
//  - Every live temporary name is registered, so a signal handler can remove
//    them with remove_temp_files_from_signal() (async-signal-safe) before
//    leaving without unwinding.
//
// Set-up and file code: allocates, makes system calls, throws OutputError.
// Never on the audio path.
#pragma once

#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace anc::io {

struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A file a command reads or writes, with the name messages use for it
/// ("--json", "output", "--config", ...).
struct NamedPath {
  std::string path;
  std::string label;
  bool direct_ok = false;  // outputs only: an existing device/FIFO is written directly
};

/// Throws OutputError naming the path and its label when an output collides
/// with an input or another output, is a directory or other non-regular file
/// it may not write, or its folder is missing or not writable. Inputs that do
/// not exist are ignored here (their reader reports them).
void check_outputs(std::span<const NamedPath> inputs, std::span<const NamedPath> outputs);

/// A destination written under a temporary name, renamed into place by
/// publish(). With `direct_ok` and an existing device or FIFO as the
/// destination, it is opened and written directly instead (nothing to rename).
class TempFile {
 public:
  explicit TempFile(std::string path, bool direct_ok = false);
  ~TempFile();  // removes the temporary file unless published
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  const std::string& path() const noexcept { return path_; }
  int fd() const noexcept { return fd_; }
  bool direct() const noexcept { return direct_; }

  /// Writes all of `bytes` (retrying short writes); throws OutputError on
  /// any error (ENOSPC, EFBIG, EIO, ...).
  void write_all(std::string_view bytes);
  /// Flushes to the device and closes; throws OutputError if that fails.
  void finish();
  /// Renames the finished file into place (no-op when direct).
  void publish();

 private:
  friend void publish_all(std::span<TempFile* const> files);
  void discard() noexcept;
  std::string path_, target_, temp_;
  int fd_ = -1;
  int slot_ = -1;
  bool direct_ = false, finished_ = false, published_ = false;
};

/// Finishes every file (any failure throws before anything is renamed), then
/// publishes them all. A rename that fails after others succeeded puts those
/// back (an existing destination gets its old file again, a new one is
/// removed) and throws: all or nothing, also then. Devices and FIFOs written
/// directly cannot be taken back.
void publish_all(std::span<TempFile* const> files);

/// Writes `text` to `path` through a TempFile and publishes it.
void write_text_file(const std::string& path, std::string_view text, bool direct_ok = false);

/// Removes every registered temporary file: async-signal-safe (only unlink),
/// for a signal handler that then calls _exit().
void remove_temp_files_from_signal() noexcept;

}  // namespace anc::io
