// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: sound-file ingestion as anc process does it (SoundReader
// over libsndfile's virtual I/O, from memory): float and int16 reads in
// blocks, every sample finite (NaN/Inf are a clean SoundFileError), or a
// clean error naming the file.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "anc/io/sound_file.hpp"

namespace {

constexpr std::size_t kBlock = 256;
constexpr std::size_t kMaxFrames = 1 << 16;  // per input: keeps each run short

template <class T>
void read_all(std::span<const unsigned char> bytes) {
  try {
    anc::io::SoundReader r("fuzz.wav", bytes);
    if (r.channels() < 1 || r.channels() > 65536) std::abort();
    if (r.channels() > 64) return;  // a plausible recording; the buffers below stay small
    r.reserve(kBlock);
    std::vector<T> planar(kBlock * r.channels());
    for (std::size_t total = 0; total < kMaxFrames;) {
      const std::size_t got = r.read(planar.data(), kBlock, kBlock);
      if (got == 0) break;
      if (got > kBlock) std::abort();
      if constexpr (std::is_floating_point_v<T>) {
        for (std::size_t c = 0; c < r.channels(); ++c)
          for (std::size_t i = 0; i < got; ++i)
            if (!std::isfinite(planar[c * kBlock + i])) std::abort();
      }
      total += got;
    }
  } catch (const anc::io::SoundFileError& e) {
    if (std::string(e.what()).rfind("fuzz.wav", 0) != 0) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const unsigned char> bytes(data, size);
  read_all<float>(bytes);
  read_all<short>(bytes);
  return 0;
}
