// SPDX-License-Identifier: Apache-2.0
// Text inputs (configuration and taps files) read with a size cap, and text
// from a file made fit for a one-line message. Set-up code: throws
// std::runtime_error naming the file.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace anc::io {

/// The largest configuration or taps file read (16 MiB): a file that is
/// larger (or /dev/zero) is refused after reading at most this much.
inline constexpr std::size_t kMaxTextFileBytes = std::size_t{16} << 20;

/// The whole of `path` ("what" names it in messages: "configuration file",
/// "taps file"). A missing, unreadable or directory path, or one larger than
/// `max_bytes`, is an error naming the file.
std::string read_text_file(const std::string& path, const std::string& what, std::size_t max_bytes = kMaxTextFileBytes);

/// `text` fit for a one-line message: control and non-ASCII bytes as \xNN,
/// cut to `max` characters with "...".
std::string printable(std::string_view text, std::size_t max = 60);

}  // namespace anc::io
