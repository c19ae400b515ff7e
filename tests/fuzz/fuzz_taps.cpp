// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the taps-file parser -> non-empty rows of finite taps,
// or a clean std::runtime_error naming the file.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include "anc/io/taps_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto rows = anc::io::parse_taps_text(text, "fuzz.txt");
    if (rows.empty()) std::abort();
    for (const auto& r : rows) {
      if (r.empty() || r.size() > anc::io::kMaxTapsPerRow) std::abort();
      for (const double v : r)
        if (!std::isfinite(v)) std::abort();
    }
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    if (m.rfind("fuzz.txt", 0) != 0) std::abort();
    for (const char c : m)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) std::abort();
  }
  return 0;
}
