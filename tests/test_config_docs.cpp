// SPDX-License-Identifier: Apache-2.0
// docs/configuration.md against the parser: every key io::parse_config
// accepts (io::config_keys(), the lists it validates against) has a row in
// the page, and every row names a key the parser accepts. A row is a
// Markdown table line whose first cell is the dotted key in backticks:
//   | `filter.mu_fast` | number | 0.005 | >= 0 | ... |
// Rows of the [live] and [identify] tables are parsed by
// tools/anc/live_config.cpp, not by anc::io: with the tools built
// (ANC_TEST_LIVE_KEYS) each of those rows must name a key that parser knows.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "anc/io/config.hpp"
#include "anc/io/toml_section.hpp"
#ifdef ANC_TEST_LIVE_KEYS
#  include "live_config.hpp"
#endif

namespace {

const std::string kPage = std::string(ANC_SOURCE_DIR) + "/docs/configuration.md";

// Tables documented in the page whose keys another parser owns.
const std::set<std::string> kLiveTables = {"live", "identify"};

/// Every "table.key" of the page's key rows; `live` selects the rows of the
/// live tables, or all the others.
std::set<std::string> documented_keys(const std::string& path, bool live = false) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot open " << path;
  const std::regex row(R"(^\|\s*`([A-Za-z0-9_]+)\.([A-Za-z0-9_]+)`\s*\|)");
  std::set<std::string> keys;
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    if ((kLiveTables.count(m[1].str()) == 1) != live) continue;
    EXPECT_TRUE(keys.insert(m[1].str() + "." + m[2].str()).second) << "documented twice: " << m[1] << "." << m[2];
  }
  return keys;
}

std::string join(const std::set<std::string>& s) {
  std::ostringstream out;
  for (const auto& k : s) out << "\n  " << k;
  return out.str();
}

TEST(ConfigDocs, EveryParserKeyIsDocumentedAndNoOther) {
  const auto list = anc::io::config_keys();
  const std::set<std::string> parser(list.begin(), list.end());
  ASSERT_EQ(parser.size(), list.size()) << "config_keys() lists a key twice";
  ASSERT_FALSE(parser.empty());
  const std::set<std::string> doc = documented_keys(kPage);

  std::set<std::string> undocumented, unknown;
  for (const auto& k : parser)
    if (!doc.count(k)) undocumented.insert(k);
  for (const auto& k : doc)
    if (!parser.count(k)) unknown.insert(k);
  EXPECT_TRUE(undocumented.empty()) << "keys the parser accepts but " << kPage
                                    << " does not document:" << join(undocumented);
  EXPECT_TRUE(unknown.empty()) << "keys " << kPage << " documents but the parser rejects:" << join(unknown);
}

// The published list is the one the parser enforces: each listed key, given
// a value of the wrong kind, is rejected for its value (so it is known), and a
// key not in the list is "unknown".
std::string error_of(const std::string& text) {
  try {
    (void)anc::io::parse_config(text, "c.toml");
  } catch (const anc::io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigDocs, TheListIsWhatTheParserAccepts) {
  for (const auto& k : anc::io::config_keys()) {
    const auto dot = k.find('.');
    const std::string table = k.substr(0, dot), key = k.substr(dot + 1);
    const std::string bad = key + " = { x = 1 }\n";  // an inline table: the wrong kind for every key
    std::string text = "[network]\n";
    if (k != "network.nodes") text += "nodes = 2\n";
    if (table == "network") text += bad;
    text += "[paths]\n";
    if (k != "paths.secondary") text += "secondary = [1.0]\n";
    if (table == "paths") text += bad;
    if (table != "network" && table != "paths") text += "[" + table + "]\n" + bad;
    const std::string msg = error_of(text);
    EXPECT_NE(msg.find(k), std::string::npos) << k << ": " << msg;
    EXPECT_EQ(msg.find("unknown key"), std::string::npos) << k << ": " << msg;
  }
  EXPECT_NE(error_of("[network]\nnodes = 2\nno_such_key = 1\n[paths]\nsecondary = [1.0]\n")
                .find("unknown key network.no_such_key"),
            std::string::npos);
}

// Why a key cannot dodge the list: a section built with its key list refuses
// to read a key outside it, and to finish while a listed key was never read.
TEST(ConfigDocs, ASectionReadsExactlyItsKeyList) {
  static constexpr std::string_view keys[] = {"a", "b"};
  const toml::table t = toml::parse("a = 1\n");
  {
    anc::io::TomlSection s(&t, "x", "c.toml", keys);
    EXPECT_THROW((void)s.integer("c"), std::logic_error);
  }
  {
    anc::io::TomlSection s(&t, "x", "c.toml", keys);
    (void)s.integer("a");
    EXPECT_THROW(s.reject_unknown(), std::logic_error);  // "b" never read
    (void)s.integer("b");
    EXPECT_NO_THROW(s.reject_unknown());
  }
}

#ifdef ANC_TEST_LIVE_KEYS
// Each documented [live] / [identify] key, given a value of the wrong kind,
// is rejected by anc live's loader for its value, not as an unknown key.
TEST(ConfigDocs, EveryDocumentedLiveKeyIsKnownToTheLiveParser) {
  const auto keys = documented_keys(kPage, true);
  ASSERT_FALSE(keys.empty());
  const std::string path = ::testing::TempDir() + "config_docs_live.toml";
  for (const auto& k : keys) {
    const auto dot = k.find('.');
    {
      std::ofstream f(path);
      f << "[network]\nnodes = 2\n[" << k.substr(0, dot) << "]\n" << k.substr(dot + 1) << " = { x = 1 }\n";
    }
    std::string msg;
    try {
      (void)anc::cli::load_live_config(path);
    } catch (const anc::io::ConfigError& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find(k), std::string::npos) << k << ": " << msg;
    EXPECT_EQ(msg.find("unknown key"), std::string::npos) << k << " is documented but unknown: " << msg;
  }
  std::remove(path.c_str());
}
#endif

}  // namespace
