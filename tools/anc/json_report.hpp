// SPDX-License-Identifier: Apache-2.0
// JSON reports of the live subcommands (anc live --summary, anc plant
// --report) through nlohmann::json: keys in the order written, numbers
// rounded to the precision each report keeps, non-finite numbers as null
// (JSON has no Inf/NaN). Included only by the sources that write a report,
// so nlohmann stays private to anc_cli. Non-real-time code only.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "anc/version.hpp"  // "version" of every report: anc::kVersion

namespace anc::cli {

using Json = nlohmann::ordered_json;

/// Version of the report formats; raise it when a field changes meaning.
constexpr int kReportSchema = 1;

/// v as printf's `fmt` would print it (the precision the report keeps); null
/// when v is not finite.
inline Json json_number(double v, const char* fmt = "%.6g") {
  if (!std::isfinite(v)) return nullptr;
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return std::strtod(buf, nullptr);
}

inline Json json_array(const std::vector<double>& v, const char* fmt = "%.6g") {
  Json a = Json::array();
  for (const double x : v) a.push_back(json_number(x, fmt));
  return a;
}

/// The document as written to a file: two-space indent, a final newline;
/// bytes that are not UTF-8 (in a path or name) become U+FFFD, not an error.
inline std::string json_text(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n"; }

}  // namespace anc::cli
