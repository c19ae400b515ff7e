// Reading of the live-only tables ([live], [identify], and the plant's file)
// with the same conventions as io/config: every key read is remembered, left
// over keys are "unknown key" errors, and every message starts with the file
// name and names the key. Set-up code only (allocates, throws).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <toml++/toml.h>
#include <vector>

namespace anc::cli {

struct TomlError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class TomlTable {
 public:
  TomlTable(const toml::table* t, std::string table, std::string file)
      : t_(t), table_(std::move(table)), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw TomlError(file_ + ": " + table_ + "." + key + " " + what);
  }
  const toml::node* get(const std::string& key) {
    seen_.insert(key);
    return t_ ? t_->get(key) : nullptr;
  }
  double number(const std::string& key, double def) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (n->is_integer()) return static_cast<double>(n->as_integer()->get());
    if (!n->is_floating_point()) fail(key, "must be a number");
    const double v = n->as_floating_point()->get();
    if (!std::isfinite(v)) fail(key, "must be finite");
    return v;
  }
  /// A number with lo <= v (strict when lo_open) and v <= hi.
  double number(const std::string& key, double def, double lo, bool lo_open, double hi = HUGE_VAL) {
    const double v = number(key, def);
    if (lo_open ? !(v > lo) : !(v >= lo)) fail(key, std::string("must be ") + (lo_open ? "> " : ">= ") + fmt(lo));
    if (v > hi) fail(key, "must be <= " + fmt(hi));
    return v;
  }
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t lo, std::int64_t hi = INT64_MAX) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_integer()) fail(key, "must be an integer");
    const std::int64_t v = n->as_integer()->get();
    if (v < lo) fail(key, "must be >= " + std::to_string(lo));
    if (v > hi) fail(key, "must be <= " + std::to_string(hi));
    return v;
  }
  std::string string(const std::string& key, const std::string& def) {
    const toml::node* n = get(key);
    if (!n) return def;
    if (!n->is_string()) fail(key, "must be a string");
    return n->as_string()->get();
  }
  std::vector<std::string> strings(const std::string& key, const std::vector<std::string>& def) {
    const toml::node* n = get(key);
    if (!n) return def;
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail(key, "must be a non-empty array of strings");
    std::vector<std::string> out;
    for (const toml::node& e : *a) {
      if (!e.is_string()) fail(key, "must be a non-empty array of strings");
      out.push_back(e.as_string()->get());
    }
    return out;
  }
  /// [...] (one row) or [[...], ...] (one row per node); nullopt if absent.
  std::optional<std::vector<std::vector<double>>> rows(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail(key, "must be a non-empty array of numbers or of arrays of numbers");
    std::vector<std::vector<double>> out;
    if (a->front().is_array()) {
      for (const toml::node& e : *a) out.push_back(row(e, key));
    } else {
      out.push_back(row(*n, key));
    }
    return out;
  }
  void reject_unknown() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string key(k.str());
      if (!seen_.count(key)) throw TomlError(file_ + ": unknown key " + table_ + "." + key);
    }
  }

 private:
  static std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }
  std::vector<double> row(const toml::node& n, const std::string& key) {
    const toml::array* a = n.as_array();
    if (!a || a->empty()) fail(key, "must be a non-empty array of numbers");
    std::vector<double> out;
    for (const toml::node& e : *a) {
      if (e.is_integer()) {
        out.push_back(static_cast<double>(e.as_integer()->get()));
      } else if (e.is_floating_point() && std::isfinite(e.as_floating_point()->get())) {
        out.push_back(e.as_floating_point()->get());
      } else {
        fail(key, "must contain finite numbers only");
      }
    }
    return out;
  }

  const toml::table* t_;
  std::string table_;
  std::string file_;
  std::set<std::string> seen_;
};

/// Parses a TOML file; syntax errors become "file:line:col: message".
inline toml::table parse_toml_file(const std::string& path) {
  if (!std::ifstream(path)) throw TomlError(path + ": cannot open configuration file");
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw TomlError(path + ":" + std::to_string(e.source().begin.line) + ":" +
                    std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
  }
}

}  // namespace anc::cli
