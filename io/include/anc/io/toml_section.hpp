// SPDX-License-Identifier: Apache-2.0
// Reading one TOML table with the conventions of every configuration file of
// the project ([audio]…[paths] of io/config, [live]/[identify], the plant's
// file): every key read is remembered and whatever is left over is an
// "unknown key" error; wrong types and out-of-range values throw ConfigError
// with a message that starts with the file name and names table.key.
// A section built with its list of accepted keys checks that list both ways:
// reading a key not in it, or never reading one that is, is a std::logic_error
// (a programming error, caught by any test that parses a file), so the list
// is exactly what the parser accepts and can be published (io::config_keys).
// Set-up code only (allocates, throws); never on the audio path.
#pragma once

#include <toml++/toml.h>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "anc/io/config_error.hpp"

namespace anc::io {

class TomlSection {
 public:
  /// `t` may be null (the table is absent: every key takes its default).
  TomlSection(const toml::table* t, std::string table, std::string file);
  /// As above, accepting exactly `keys` (which must outlive the section).
  TomlSection(const toml::table* t, std::string table, std::string file, std::span<const std::string_view> keys);

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  /// The node of `key` (marks it as read); null if absent.
  const toml::node* get(const std::string& key);
  bool has(const std::string& key) const { return t_ && t_->contains(key); }

  // Optional values: nullopt if absent, ConfigError on a wrong type.
  std::optional<std::int64_t> integer(const std::string& key);
  std::optional<double> number(const std::string& key);  // integer or finite float
  std::optional<std::string> string(const std::string& key);
  std::optional<bool> boolean(const std::string& key);

  // Values with a default and a range.
  /// An integer >= lo (the default when absent).
  std::size_t count(const std::string& key, std::size_t def, std::int64_t lo);
  /// An integer in [lo, hi].
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t lo, std::int64_t hi = INT64_MAX);
  double number(const std::string& key, double def) { return number(key).value_or(def); }
  /// A number with lo <= v (lo < v when lo_open) and v <= hi.
  double number(const std::string& key, double def, double lo, bool lo_open, double hi = HUGE_VAL);
  std::string string(const std::string& key, const std::string& def) { return string(key).value_or(def); }
  /// A non-empty array of strings.
  std::vector<std::string> strings(const std::string& key, const std::vector<std::string>& def);

  /// A non-empty list of finite numbers (`n` is the node of `key`).
  std::vector<double> row(const toml::node& n, const std::string& key) const;
  /// [...] (one row) or [[...], ...] (one row per node); nullopt if absent.
  std::optional<std::vector<std::vector<double>>> rows(const std::string& key);

  /// Throws "file: unknown key table.key" for the first key never read (or,
  /// with a key list, not in it).
  void reject_unknown() const;

 private:
  bool declared(const std::string& key) const;

  const toml::table* t_;
  std::string table_;
  std::string file_;
  std::set<std::string> seen_;
  std::optional<std::span<const std::string_view>> keys_;
};

/// Filter taps given inline (`key`, one row or one per node) or as a taps
/// file (`file_key`, relative to `base`, the configuration's folder); empty
/// if neither is given, an error if both are. A file read is appended to
/// `files_read` as (path, "table.file_key") when given.
std::vector<std::vector<double>> taps_entry(TomlSection& s, const std::string& key, const std::string& file_key,
                                            const std::filesystem::path& base,
                                            std::vector<std::pair<std::string, std::string>>* files_read = nullptr);

/// Parses a TOML file; a missing file and syntax errors become ConfigError
/// ("file: cannot open configuration file", "file:line:col: message").
toml::table parse_toml_file(const std::string& path);

}  // namespace anc::io
