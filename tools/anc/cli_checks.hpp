// SPDX-License-Identifier: Apache-2.0
// Validators for the numbers of the command line: finite and in range, with
// the bounds printed short ("1e+06", not DBL_MAX's 309 digits) and the value
// as typed made printable. Every numeric option of a subcommand that feeds a
// size, a duration or a loop count uses one.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

#include "anc/io/text_file.hpp"

namespace anc::cli {

/// A finite number in [lo, hi] ("nan", "inf", "1e999" and out-of-range values
/// are usage errors naming the range).
inline CLI::Validator FiniteRange(double lo, double hi) {
  char range[96];
  std::snprintf(range, sizeof range, "[%g, %g]", lo, hi);
  const std::string r = range;
  return CLI::Validator(
      [lo, hi, r](std::string& text) -> std::string {
        const char* s = text.c_str();
        char* end = nullptr;
        const double v = std::strtod(s, &end);
        if (end == s || *end != '\0' || !std::isfinite(v) || v < lo || v > hi)
          return "value " + io::printable(text, 40) + " is not a finite number in " + r;
        return {};
      },
      "FINITE in " + r);
}

}  // namespace anc::cli
