// SPDX-License-Identifier: Apache-2.0
#include "anc/io/sound_file.hpp"

#include <fcntl.h>
#include <sndfile.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>
#include <type_traits>

namespace anc::io {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

bool float_subtype(int format) {
  const int sub = format & SF_FORMAT_SUBMASK;
  return sub == SF_FORMAT_FLOAT || sub == SF_FORMAT_DOUBLE;
}

template <class T>
sf_count_t readf(SNDFILE* sf, T* buf, sf_count_t frames) {
  if constexpr (std::is_same_v<T, float>)
    return sf_readf_float(sf, buf, frames);
  else if constexpr (std::is_same_v<T, double>)
    return sf_readf_double(sf, buf, frames);
  else
    return sf_readf_short(sf, buf, frames);
}

template <class T>
sf_count_t writef(SNDFILE* sf, const T* buf, sf_count_t frames) {
  if constexpr (std::is_same_v<T, float>)
    return sf_writef_float(sf, buf, frames);
  else if constexpr (std::is_same_v<T, double>)
    return sf_writef_double(sf, buf, frames);
  else
    return sf_writef_short(sf, buf, frames);
}

}  // namespace

SampleFormat parse_sample_format(const std::string& name) {
  if (name == "same") return SampleFormat::same;
  if (name == "float") return SampleFormat::float32;
  if (name == "pcm16") return SampleFormat::pcm16;
  if (name == "pcm24") return SampleFormat::pcm24;
  throw std::invalid_argument("unknown sample format '" + name + "' (same, float, pcm16, pcm24)");
}

const char* to_string(SampleFormat f) {
  switch (f) {
    case SampleFormat::same:
      return "same";
    case SampleFormat::float32:
      return "float";
    case SampleFormat::pcm16:
      return "pcm16";
    case SampleFormat::pcm24:
      return "pcm24";
  }
  return "?";
}

// ---------------------------------------------------------------- reader

SoundReader::SoundReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw SoundFileError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw SoundFileError(path + ": is a directory, not a sound file");
  if (::access(path.c_str(), R_OK) != 0) throw SoundFileError(path + ": cannot read: " + std::strerror(errno));
  SF_INFO info{};
  sf_ = sf_open(path.c_str(), SFM_READ, &info);
  if (!sf_) throw SoundFileError(path + ": not a readable sound file (" + sf_strerror(nullptr) + ")");
  take_info(&info);
}

struct SoundReader::Memory {
  std::span<const unsigned char> bytes;
  sf_count_t pos = 0;

  static Memory& of(void* p) { return *static_cast<Memory*>(p); }
  static sf_count_t length(void* p) { return static_cast<sf_count_t>(of(p).bytes.size()); }
  static sf_count_t seek(sf_count_t offset, int whence, void* p) {
    Memory& m = of(p);
    const sf_count_t base = whence == SEEK_CUR ? m.pos : whence == SEEK_END ? length(p) : 0;
    const sf_count_t to = base + offset;
    if (to < 0 || to > length(p)) return -1;
    m.pos = to;
    return m.pos;
  }
  static sf_count_t read(void* dst, sf_count_t count, void* p) {
    Memory& m = of(p);
    const sf_count_t n = std::clamp<sf_count_t>(count, 0, length(p) - m.pos);
    if (n > 0) std::memcpy(dst, m.bytes.data() + m.pos, static_cast<std::size_t>(n));
    m.pos += n;
    return n;
  }
  static sf_count_t write(const void*, sf_count_t, void*) { return 0; }
  static sf_count_t tell(void* p) { return of(p).pos; }
};

SoundReader::SoundReader(const std::string& name, std::span<const unsigned char> bytes)
    : path_(name), memory_(std::make_unique<Memory>()) {
  memory_->bytes = bytes;
  static SF_VIRTUAL_IO io{&Memory::length, &Memory::seek, &Memory::read, &Memory::write, &Memory::tell};
  SF_INFO info{};
  sf_ = sf_open_virtual(&io, SFM_READ, &info, memory_.get());
  if (!sf_) throw SoundFileError(name + ": not a readable sound file (" + sf_strerror(nullptr) + ")");
  take_info(&info);
}

void SoundReader::take_info(const void* sf_info) {
  const SF_INFO& info = *static_cast<const SF_INFO*>(sf_info);
  if (info.channels < 1 || info.channels > 65536 || info.samplerate < 1) {
    sf_close(sf_);
    sf_ = nullptr;
    throw SoundFileError(path_ + ": not a usable sound file (" + std::to_string(info.channels) + " channel(s) at " +
                         std::to_string(info.samplerate) + " Hz)");
  }
  frames_ = info.frames;
  channels_ = static_cast<std::size_t>(info.channels);
  rate_ = info.samplerate;
  format_ = info.format;
  clipped_.assign(channels_, 0);
}

SoundReader::~SoundReader() {
  if (sf_) sf_close(sf_);
}

bool SoundReader::is_float() const noexcept { return float_subtype(format_); }

void SoundReader::reserve(std::size_t max_frames) {
  const std::size_t n = max_frames * channels_;
  scratch_f_.reserve(n);
  scratch_d_.reserve(n);
  scratch_s_.reserve(n);
}

std::string SoundReader::channel_label(std::size_t c) const {
  std::string s = "channel " + std::to_string(c + 1);
  if (c < names_.size() && !names_[c].empty()) s += " (" + names_[c] + ")";
  return s;
}

template <class T>
void SoundReader::check_finite(const T* in, std::size_t n) const {
  for (std::size_t i = 0; i < n * channels_; ++i) {
    if (!std::isfinite(in[i])) {
      const std::size_t frame = static_cast<std::size_t>(position_) + i / channels_;
      std::ostringstream msg;
      msg << path_ << ": " << (std::isnan(in[i]) ? "NaN" : "Inf") << " sample in " << channel_label(i % channels_)
          << " at frame " << frame << " (t = " << static_cast<double>(frame) / rate_ << " s)";
      throw SoundFileError(msg.str());
    }
  }
}

template <class T>
std::size_t SoundReader::read(T* out, std::size_t stride, std::size_t frames) {
  if constexpr (std::is_same_v<T, short>) {
    // int16 for the Q15 kernel: a PCM16 file is decoded natively (exact);
    // any other format once here, from libsndfile's normalised doubles.
    if ((format_ & SF_FORMAT_SUBMASK) != SF_FORMAT_PCM_16) return read_converted(out, stride, frames);
  }
  std::vector<T>* scratch = nullptr;
  if constexpr (std::is_same_v<T, float>)
    scratch = &scratch_f_;
  else if constexpr (std::is_same_v<T, double>)
    scratch = &scratch_d_;
  else
    scratch = &scratch_s_;
  if (scratch->size() < frames * channels_) scratch->resize(frames * channels_);
  const sf_count_t got = readf(sf_, scratch->data(), static_cast<sf_count_t>(frames));
  if (got < 0 || sf_error(sf_) != SF_ERR_NO_ERROR)
    throw SoundFileError(path_ + ": read error at frame " + std::to_string(position_) + ": " + sf_strerror(sf_));
  const auto n = static_cast<std::size_t>(got);
  const T* in = scratch->data();
  for (std::size_t c = 0; c < channels_; ++c) {
    T* dst = out + c * stride;
    for (std::size_t i = 0; i < n; ++i) dst[i] = in[i * channels_ + c];
  }
  if constexpr (std::is_floating_point_v<T>) {
    if (is_float()) check_finite(in, n);
  }
  position_ += got;
  return n;
}

std::size_t SoundReader::read_converted(short* out, std::size_t stride, std::size_t frames) {
  if (scratch_d_.size() < frames * channels_) scratch_d_.resize(frames * channels_);
  const sf_count_t got = readf(sf_, scratch_d_.data(), static_cast<sf_count_t>(frames));
  if (got < 0 || sf_error(sf_) != SF_ERR_NO_ERROR)
    throw SoundFileError(path_ + ": read error at frame " + std::to_string(position_) + ": " + sf_strerror(sf_));
  const auto n = static_cast<std::size_t>(got);
  const double* in = scratch_d_.data();
  if (is_float()) check_finite(in, n);
  // Q15: v·2^15 rounded to nearest, saturated to [−32768, 32767]. Values
  // beyond full scale (|v| > 1) are counted as clipped; the last half LSB
  // below +1 (e.g. the largest PCM24 value) saturates silently.
  for (std::size_t c = 0; c < channels_; ++c) {
    short* dst = out + c * stride;
    std::uint64_t clips = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = in[i * channels_ + c];
      clips += (v > 1.0 || v < -1.0) ? 1u : 0u;
      const double s = std::clamp(v * 32768.0, -32768.0, 32767.0);
      dst[i] = static_cast<short>(std::lround(s));
    }
    clipped_[c] += clips;
  }
  position_ += got;
  return n;
}

template std::size_t SoundReader::read<float>(float*, std::size_t, std::size_t);
template std::size_t SoundReader::read<double>(double*, std::size_t, std::size_t);
template std::size_t SoundReader::read<short>(short*, std::size_t, std::size_t);

// ---------------------------------------------------------------- format

namespace {

std::uint64_t bytes_per_sample(int sub) {
  switch (sub) {
    case SF_FORMAT_PCM_S8:
    case SF_FORMAT_PCM_U8:
    case SF_FORMAT_ULAW:
    case SF_FORMAT_ALAW:
      return 1;
    case SF_FORMAT_PCM_16:
      return 2;
    case SF_FORMAT_PCM_24:
      return 3;
    case SF_FORMAT_DOUBLE:
      return 8;
    default:
      return 4;  // PCM_32, FLOAT; compressed subtypes are smaller
  }
}

}  // namespace

int output_format(int input_format, SampleFormat f, const std::string& out_path, std::size_t channels, int sample_rate,
                  std::int64_t frames) {
  const std::string ext = lower_extension(out_path);
  int major = input_format & SF_FORMAT_TYPEMASK;
  if (ext == ".wav")
    major = channels > 2 ? SF_FORMAT_WAVEX : SF_FORMAT_WAV;
  else if (ext == ".flac")
    major = SF_FORMAT_FLAC;
  else if (ext == ".aif" || ext == ".aiff")
    major = SF_FORMAT_AIFF;
  else if (ext == ".caf")
    major = SF_FORMAT_CAF;
  else if (ext == ".w64")
    major = SF_FORMAT_W64;
  else if (ext == ".rf64")
    major = SF_FORMAT_RF64;
  int sub = input_format & SF_FORMAT_SUBMASK;
  switch (f) {
    case SampleFormat::same:
      break;
    case SampleFormat::float32:
      sub = SF_FORMAT_FLOAT;
      break;
    case SampleFormat::pcm16:
      sub = SF_FORMAT_PCM_16;
      break;
    case SampleFormat::pcm24:
      sub = SF_FORMAT_PCM_24;
      break;
  }
  // 32-bit size fields: a WAV that can outgrow them is written as RF64 (with
  // auto-downgrade), an AIFF is refused.
  const bool large =
      frames > 0 && static_cast<std::uint64_t>(frames) * channels * bytes_per_sample(sub) > kMaxRiffDataBytes;
  if (large && (major == SF_FORMAT_WAV || major == SF_FORMAT_WAVEX)) major = SF_FORMAT_RF64;
  if (large && major == SF_FORMAT_AIFF)
    throw SoundFileError(out_path +
                         ": more than 4 GiB of audio, which AIFF cannot hold (use a .wav name, written as "
                         "RF64, or .w64, .caf, .flac)");
  SF_INFO info{};
  info.channels = static_cast<int>(channels);
  info.samplerate = sample_rate;
  info.format = major | sub;
  if (!sf_format_check(&info)) {
    // A WAV of more than 2 channels falls back to plain WAV if WAVEX refuses.
    info.format = SF_FORMAT_WAV | sub;
    if (major == SF_FORMAT_WAVEX && sf_format_check(&info)) return info.format;
    throw SoundFileError(
        out_path + ": this container cannot hold " + std::to_string(channels) +
        " channels of the requested sample format (try --format pcm16, pcm24 or float, or a .wav name)");
  }
  return info.format;
}

// ---------------------------------------------------------------- writer

SoundWriter::SoundWriter(const std::string& path, std::size_t channels, int sample_rate, int format)
    : path_(path), file_(path), channels_(channels), clipped_(channels, 0), nonfinite_(channels, 0) {
  SF_INFO info{};
  info.channels = static_cast<int>(channels);
  info.samplerate = sample_rate;
  info.format = format;
  sf_ = sf_open_fd(file_.fd(), SFM_WRITE, &info, SF_FALSE);  // file_ owns the descriptor
  if (!sf_) throw SoundFileError(path + ": cannot write this format: " + sf_strerror(nullptr));
  integer_ = !float_subtype(format);
  pcm16_ = (format & SF_FORMAT_SUBMASK) == SF_FORMAT_PCM_16;
  // Clipping mode also makes libsndfile scale float -> int by 2^15 (as when
  // reading), not 0x7FFF, so an integer file passed through unchanged comes
  // back bit for bit (test_process: FlacAndAiffInAndOut).
  if (integer_) sf_command(sf_, SFC_SET_CLIPPING, nullptr, SF_TRUE);
  // RF64 (chosen for a size beyond 4 GiB, or asked for) stays a plain WAV
  // when the file turns out smaller.
  if ((format & SF_FORMAT_TYPEMASK) == SF_FORMAT_RF64) sf_command(sf_, SFC_RF64_AUTO_DOWNGRADE, nullptr, SF_TRUE);
}

SoundWriter::~SoundWriter() {
  if (sf_) sf_close(sf_);
}

void SoundWriter::reserve(std::size_t max_frames) {
  scratch_f_.reserve(max_frames * channels_);
  scratch_d_.reserve(max_frames * channels_);
  scratch_s_.reserve(max_frames * channels_);
}

template <class T>
void SoundWriter::put(const T* interleaved, std::size_t frames) {
  if (!sf_) throw SoundFileError(path_ + ": write after the file was finished");
  if (writef(sf_, interleaved, static_cast<sf_count_t>(frames)) != static_cast<sf_count_t>(frames))
    throw SoundFileError(path_ + ": write failed: " + sf_strerror(sf_));
  written_ += frames;
}

template <class T>
void SoundWriter::write(const T* in, std::size_t stride, std::size_t frames) {
  if constexpr (std::is_same_v<T, short>) {
    // int16 from the Q15 kernel: native into a PCM16 file; otherwise as
    // v / 2^15 (exact in float, double and PCM24; nothing can clip).
    if (!pcm16_) {
      if (scratch_d_.size() < frames * channels_) scratch_d_.resize(frames * channels_);
      double* out = scratch_d_.data();
      for (std::size_t c = 0; c < channels_; ++c) {
        const short* src = in + c * stride;
        for (std::size_t i = 0; i < frames; ++i) out[i * channels_ + c] = static_cast<double>(src[i]) * (1.0 / 32768.0);
      }
      put(out, frames);
      return;
    }
  }
  std::vector<T>* scratch = nullptr;
  if constexpr (std::is_same_v<T, float>)
    scratch = &scratch_f_;
  else if constexpr (std::is_same_v<T, double>)
    scratch = &scratch_d_;
  else
    scratch = &scratch_s_;
  if (scratch->size() < frames * channels_) scratch->resize(frames * channels_);
  T* out = scratch->data();
  for (std::size_t c = 0; c < channels_; ++c) {
    const T* src = in + c * stride;
    if constexpr (std::is_floating_point_v<T>) {
      // The output stage keeps the promise that nothing non-finite reaches a
      // file, whatever happened upstream; integer formats also clip.
      std::uint64_t clips = 0, bad = 0;
      const T hi = integer_ ? T(1) : std::numeric_limits<T>::max();
      for (std::size_t i = 0; i < frames; ++i) {
        T v = src[i];
        if (!std::isfinite(v)) {
          v = T(0);
          ++bad;
        } else if (v > hi) {
          v = hi;
          ++clips;
        } else if (v < -hi) {
          v = -hi;
          ++clips;
        }
        out[i * channels_ + c] = v;
      }
      clipped_[c] += clips;
      nonfinite_[c] += bad;
    } else {
      for (std::size_t i = 0; i < frames; ++i) out[i * channels_ + c] = src[i];
    }
  }
  put(out, frames);
}

template void SoundWriter::write<float>(const float*, std::size_t, std::size_t);
template void SoundWriter::write<double>(const double*, std::size_t, std::size_t);
template void SoundWriter::write<short>(const short*, std::size_t, std::size_t);

void SoundWriter::finish() {
  if (!sf_) return;
  sf_write_sync(sf_);
  const int err = sf_error(sf_);
  const int close_err = sf_close(sf_);
  sf_ = nullptr;
  if (err != 0 || close_err != 0)
    throw SoundFileError(path_ + ": cannot finish the file: " + sf_error_number(err ? err : close_err));
  file_.finish();
}

void SoundWriter::commit() {
  finish();
  file_.publish();
}

}  // namespace anc::io
