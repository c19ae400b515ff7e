// SPDX-License-Identifier: Apache-2.0
// Sound files through libsndfile: block-wise reading into planar channels and
// block-wise writing from planar channels, for the offline pipeline.
//
// Any format libsndfile reads (WAV, FLAC, AIFF, ...) is accepted. Samples are
// float/double in [-1, 1) full scale (libsndfile's normalisation), or int16
// (Q15, v / 2^15) for the Q15 kernel. Reading a float or double file checks
// every sample and rejects NaN/Inf naming the channel and the frame. Writing
// to an integer format clips values beyond full scale and counts them.
//
// int16 (short) I/O: a PCM16 file is read and written natively
// (sf_readf_short / sf_writef_short, bit exact). Any other input format is
// converted once, in read(): round(v·2^15) saturated to int16, samples with
// |v| > 1 counted per channel (clipped()). Any other output format receives
// v / 2^15, which float, double and PCM24 hold exactly.
//
// Output is written to a temporary file in the destination's folder
// (anc/io/outputs.hpp) and only renamed to the destination by commit() (or
// finish() then publish_all() with the other outputs of a command); a writer
// destroyed without it (an error anywhere) removes its temporary file, so
// nothing partial is left. A non-finite sample never reaches the file: it is
// written as 0 and counted (nonfinite()).
//
// Not for the audio path: reads and writes make system calls. The interleave
// scratch buffers are allocated on the first call (or by reserve()), so steady
// state does not allocate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "anc/io/outputs.hpp"

using SNDFILE = struct sf_private_tag;  // libsndfile's opaque handle

namespace anc::io {

struct SoundFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Output sample format of `anc process --format`.
enum class SampleFormat { same, float32, pcm16, pcm24 };
SampleFormat parse_sample_format(const std::string& name);  // same|float|pcm16|pcm24
const char* to_string(SampleFormat f);

class SoundReader {
 public:
  /// Opens `path`; throws SoundFileError naming the file (missing,
  /// unreadable, not a sound file).
  explicit SoundReader(const std::string& path);
  /// Reads a sound file held in memory (libsndfile's virtual I/O); `name`
  /// stands for the file in messages. `bytes` must outlive the reader.
  SoundReader(const std::string& name, std::span<const unsigned char> bytes);
  ~SoundReader();
  SoundReader(const SoundReader&) = delete;
  SoundReader& operator=(const SoundReader&) = delete;

  const std::string& path() const noexcept { return path_; }
  std::int64_t frames() const noexcept { return frames_; }  // as reported by the header
  std::size_t channels() const noexcept { return channels_; }
  int sample_rate() const noexcept { return rate_; }
  int format() const noexcept { return format_; }  // libsndfile SF_FORMAT_* code
  bool is_float() const noexcept;                  // float or double samples: NaN/Inf are possible

  /// Names used in error messages for channel c (0-based), e.g. "x_1".
  void set_channel_names(std::vector<std::string> names) { names_ = std::move(names); }

  void reserve(std::size_t max_frames);

  /// Reads up to `frames` frames; channel c goes to out + c·stride. Returns
  /// the frames read (0 at the end). Throws SoundFileError on a read error or
  /// a non-finite sample ("IN.wav: NaN sample in channel 3 (d_1) at frame 17").
  template <class T>
  std::size_t read(T* out, std::size_t stride, std::size_t frames);

  /// Samples of channel c beyond full scale that read<short> had to clip
  /// when converting a non-PCM16 file to int16.
  std::uint64_t clipped(std::size_t c) const { return clipped_[c]; }

 private:
  template <class T>
  void check_finite(const T* interleaved, std::size_t frames) const;
  std::size_t read_converted(short* out, std::size_t stride, std::size_t frames);
  std::string channel_label(std::size_t c) const;
  void take_info(const void* sf_info);
  struct Memory;
  std::string path_;
  std::unique_ptr<Memory> memory_;  // virtual I/O state of the in-memory reader
  SNDFILE* sf_ = nullptr;
  std::int64_t frames_ = 0, position_ = 0;
  std::size_t channels_ = 0;
  int rate_ = 0, format_ = 0;
  std::vector<std::string> names_;
  std::vector<std::uint64_t> clipped_;
  std::vector<float> scratch_f_;
  std::vector<double> scratch_d_;
  std::vector<short> scratch_s_;
};

/// The libsndfile format for an output: the container from the output's
/// extension (.wav .flac .aif/.aiff .caf .w64 .rf64; else the input's), the
/// sample type from `f` (same = the input's). Throws if the container cannot
/// hold it. `frames` (the expected length; < 0: unknown) decides the size: a
/// WAV whose data can exceed 4 GiB becomes RF64 (SoundWriter sets libsndfile's
/// auto-downgrade, so a file that stays smaller is still a plain WAV); an
/// AIFF that large is refused (its sizes are 32-bit).
int output_format(int input_format, SampleFormat f, const std::string& out_path, std::size_t channels, int sample_rate,
                  std::int64_t frames = -1);

/// The largest data chunk a 32-bit RIFF/AIFF size field holds, with room for
/// the header chunks.
inline constexpr std::uint64_t kMaxRiffDataBytes = 0xFFFFFFFFull - (1u << 16);

class SoundWriter {
 public:
  /// Creates a temporary file next to `path`; throws (SoundFileError or
  /// OutputError) naming `path` if the folder is not writable, the format is
  /// not supported, or `path` exists and is not a regular file.
  SoundWriter(const std::string& path, std::size_t channels, int sample_rate, int format);
  ~SoundWriter();  // removes the temporary file unless commit() succeeded
  SoundWriter(const SoundWriter&) = delete;
  SoundWriter& operator=(const SoundWriter&) = delete;

  const std::string& path() const noexcept { return path_; }
  bool is_integer() const noexcept { return integer_; }
  void reserve(std::size_t max_frames);

  /// Writes `frames` frames; channel c comes from in + c·stride. For integer
  /// formats, values beyond full scale are clipped to ±1 and counted.
  template <class T>
  void write(const T* in, std::size_t stride, std::size_t frames);

  std::uint64_t clipped(std::size_t channel) const { return clipped_[channel]; }
  /// Samples of a channel that were NaN or Inf, written as 0.
  std::uint64_t nonfinite(std::size_t channel) const { return nonfinite_[channel]; }
  std::uint64_t frames_written() const noexcept { return written_; }

  /// Completes and closes the file under its temporary name (throws on any
  /// write error: a full disk is never a success); then file() is ready for
  /// publish_all().
  void finish();
  TempFile& file() noexcept { return file_; }
  /// finish(), then renames the file to path(). Throws on failure (and then
  /// the temporary file is removed).
  void commit();

 private:
  void close_sf();
  template <class T>
  void put(const T* interleaved, std::size_t frames);
  std::string path_;
  TempFile file_;
  SNDFILE* sf_ = nullptr;
  std::size_t channels_ = 0;
  bool integer_ = false, pcm16_ = false;
  std::uint64_t written_ = 0;
  std::vector<std::uint64_t> clipped_, nonfinite_;
  std::vector<float> scratch_f_;
  std::vector<double> scratch_d_;
  std::vector<short> scratch_s_;
};

}  // namespace anc::io
