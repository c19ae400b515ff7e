// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: TOML text -> a validated RunConfig or a clean ConfigError
// whose message starts with the file name and is printable. Anything else (a
// crash, a sanitizer report, another exception type) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "anc/io/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string name = "/nonexistent-fuzz-dir/fuzz.toml";  // relative taps files resolve nowhere
  try {
    const anc::io::RunConfig rc = anc::io::parse_config(text, name);
    if (rc.engine.nodes < 1 || rc.engine.nodes > 4096 || rc.block_size < 1) std::abort();
  } catch (const anc::io::ConfigError& e) {
    const std::string m = e.what();
    if (m.rfind(name, 0) != 0) std::abort();  // every message names the file first
    for (const char c : m)
      if (static_cast<unsigned char>(c) < 0x20) std::abort();  // one printable line
  }
  return 0;
}
