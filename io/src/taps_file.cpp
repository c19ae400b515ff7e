// SPDX-License-Identifier: Apache-2.0
#include "anc/io/taps_file.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "anc/io/text_file.hpp"

namespace anc::io {

std::vector<std::vector<double>> read_taps_file(const std::string& path) {
  return parse_taps_text(read_text_file(path, "taps file"), path);  // capped: never /dev/zero whole
}

std::vector<std::vector<double>> parse_taps_text(std::string_view text, const std::string& path) {
  std::istringstream in{std::string(text)};
  std::vector<std::vector<double>> rows;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    for (char& ch : line)
      if (ch == ',' || ch == '\t' || ch == '\r') ch = ' ';
    std::istringstream fields(line);
    std::string tok;
    std::vector<double> row;
    while (fields >> tok) {
      if (tok[0] == '#') break;
      double v = 0.0;
      const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
      if (ec != std::errc{} || end != tok.data() + tok.size() || !std::isfinite(v))
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a finite number: '" + printable(tok) +
                                 "'");
      row.push_back(v);
      if (row.size() > kMaxTapsPerRow)
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": more than " + std::to_string(kMaxTapsPerRow) +
                                 " taps in a row");
    }
    if (!row.empty()) rows.push_back(std::move(row));
    if (rows.size() > kMaxTapsPerRow)
      throw std::runtime_error(path + ": more than " + std::to_string(kMaxTapsPerRow) + " rows of taps");
  }
  if (rows.empty()) throw std::runtime_error(path + ": no taps in file");
  // A single column (one tap per line) is one path.
  bool column = true;
  for (const auto& r : rows) column = column && r.size() == 1;
  if (column && rows.size() > 1) {
    std::vector<double> one;
    for (const auto& r : rows) one.push_back(r[0]);
    rows = {std::move(one)};
  }
  return rows;
}

void write_taps_file(const std::string& path, const std::vector<std::vector<double>>& rows) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write taps file");
  out.precision(17);
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) out << (i ? " " : "") << r[i];
    out << '\n';
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace anc::io
