// SPDX-License-Identifier: Apache-2.0
// Text files of filter taps: one tap per line (one path), or one row of
// whitespace- or comma-separated taps per line (one path per node).
// Blank lines and lines starting with '#' are ignored. At most
// kMaxTextFileBytes are read (anc/io/text_file.hpp), and at most
// kMaxTapsPerRow taps in a row or rows in a file are accepted.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace anc::io {

inline constexpr std::size_t kMaxTapsPerRow = 65536;

/// Throws std::runtime_error naming the file (and line) on any problem.
std::vector<std::vector<double>> read_taps_file(const std::string& path);
/// The same on the text of a taps file; `name` stands for the file in messages.
std::vector<std::vector<double>> parse_taps_text(std::string_view text, const std::string& name);

/// Writes one row per path, full precision; throws std::runtime_error on failure.
void write_taps_file(const std::string& path, const std::vector<std::vector<double>>& rows);

}  // namespace anc::io
