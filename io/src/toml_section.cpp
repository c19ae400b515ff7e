// SPDX-License-Identifier: Apache-2.0
#include "anc/io/toml_section.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "anc/io/taps_file.hpp"
#include "anc/io/text_file.hpp"

namespace anc::io {
namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

TomlSection::TomlSection(const toml::table* t, std::string table, std::string file)
    : t_(t), table_(std::move(table)), file_(std::move(file)) {}

TomlSection::TomlSection(const toml::table* t, std::string table, std::string file,
                         std::span<const std::string_view> keys)
    : t_(t), table_(std::move(table)), file_(std::move(file)), keys_(keys) {}

bool TomlSection::declared(const std::string& key) const {
  return !keys_ || std::find(keys_->begin(), keys_->end(), key) != keys_->end();
}

void TomlSection::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(file_ + ": " + table_ + "." + key + " " + what);
}

const toml::node* TomlSection::get(const std::string& key) {
  if (!declared(key))
    throw std::logic_error("TomlSection: " + table_ + "." + key + " is read but not in the table's key list");
  seen_.insert(key);
  return t_ ? t_->get(key) : nullptr;
}

std::optional<std::int64_t> TomlSection::integer(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_integer()) fail(key, "must be an integer");
  return n->as_integer()->get();
}

std::optional<double> TomlSection::number(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (n->is_integer()) return static_cast<double>(n->as_integer()->get());
  if (!n->is_floating_point()) fail(key, "must be a number");
  const double v = n->as_floating_point()->get();
  if (!std::isfinite(v)) fail(key, "must be finite");
  return v;
}

std::optional<std::string> TomlSection::string(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, "must be a string");
  return n->as_string()->get();
}

std::optional<bool> TomlSection::boolean(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, "must be true or false");
  return n->as_boolean()->get();
}

std::size_t TomlSection::count(const std::string& key, std::size_t def, std::int64_t lo) {
  const auto v = integer(key);
  if (!v) return def;
  if (*v < lo) fail(key, "must be >= " + std::to_string(lo));
  return static_cast<std::size_t>(*v);
}

std::int64_t TomlSection::integer(const std::string& key, std::int64_t def, std::int64_t lo, std::int64_t hi) {
  const auto v = integer(key);
  if (!v) return def;
  if (*v < lo) fail(key, "must be >= " + std::to_string(lo));
  if (*v > hi) fail(key, "must be <= " + std::to_string(hi));
  return *v;
}

double TomlSection::number(const std::string& key, double def, double lo, bool lo_open, double hi) {
  const double v = number(key, def);
  if (lo_open ? !(v > lo) : !(v >= lo)) fail(key, std::string("must be ") + (lo_open ? "> " : ">= ") + fmt(lo));
  if (v > hi) fail(key, "must be <= " + fmt(hi));
  return v;
}

std::vector<std::string> TomlSection::strings(const std::string& key, const std::vector<std::string>& def) {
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

std::vector<double> TomlSection::row(const toml::node& n, const std::string& key) const {
  const toml::array* a = n.as_array();
  if (!a) fail(key, "must be an array of numbers");
  std::vector<double> out;
  for (const toml::node& e : *a) {
    if (e.is_integer()) {
      out.push_back(static_cast<double>(e.as_integer()->get()));
    } else if (e.is_floating_point()) {
      const double v = e.as_floating_point()->get();
      if (!std::isfinite(v)) fail(key, "must contain finite numbers");
      out.push_back(v);
    } else {
      fail(key, "must be an array of numbers");
    }
  }
  if (out.empty()) fail(key, "must not be empty");
  return out;
}

std::optional<std::vector<std::vector<double>>> TomlSection::rows(const std::string& key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a || a->empty()) fail(key, "must be a non-empty array of numbers or of arrays of numbers");
  if (a->front().is_array()) {
    std::vector<std::vector<double>> out;
    for (const toml::node& e : *a) {
      if (!e.is_array()) fail(key, "must be an array of numbers or of arrays of numbers, not a mix");
      out.push_back(row(e, key));
    }
    return out;
  }
  return std::vector<std::vector<double>>{row(*n, key)};
}

void TomlSection::reject_unknown() const {
  if (keys_)
    for (const std::string_view k : *keys_)
      if (!seen_.count(std::string(k)))
        throw std::logic_error("TomlSection: " + table_ + "." + std::string(k) + " is in the key list but never read");
  if (!t_) return;
  for (const auto& [k, v] : *t_) {
    const std::string key(k.str());
    if (!seen_.count(key)) throw ConfigError(file_ + ": unknown key " + table_ + "." + printable(key));
  }
}

std::vector<std::vector<double>> taps_entry(TomlSection& s, const std::string& key, const std::string& file_key,
                                            const std::filesystem::path& base,
                                            std::vector<std::pair<std::string, std::string>>* files_read) {
  auto inline_rows = s.rows(key);
  const auto file = s.string(file_key);
  if (inline_rows && file) s.fail(key, "and paths." + file_key + " are both given; use one");
  if (file) {
    std::filesystem::path p(*file);
    if (p.is_relative()) p = base / p;
    if (files_read) files_read->emplace_back(p.string(), "paths." + file_key);
    try {
      return read_taps_file(p.string());
    } catch (const std::exception& e) {
      s.fail(file_key, std::string("= \"") + *file + "\": " + e.what());
    }
  }
  return inline_rows ? std::move(*inline_rows) : std::vector<std::vector<double>>{};
}

toml::table parse_toml_file(const std::string& path) {
  std::string text;
  try {
    text = read_text_file(path, "configuration file");  // capped: never /dev/zero whole
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path + ":" + std::to_string(e.source().begin.line) + ":" +
                      std::to_string(e.source().begin.column) + ": " + printable(e.description(), 200));
  }
}

}  // namespace anc::io
