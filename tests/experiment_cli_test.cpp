// `anc experiment all` gives byte-identical CSVs for --threads 1 and 2 (the
// per-trial random streams and the trial-order reduction at work end to end).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

int run(const std::string& args) {
  const std::string cmd = std::string(ANC_BINARY) + " " + args + " 2>/dev/null >/dev/null";
  return std::system(cmd.c_str());
}

}  // namespace

TEST(ExperimentCli, ThreadCountDoesNotChangeTheCsvs) {
  const fs::path root = fs::path(testing::TempDir()) / "anc_experiment_cli_test";
  fs::remove_all(root);
  const std::string common = " --trials 5 --iterations 400 --seed 7 --no-plot --out ";
  ASSERT_EQ(run("experiment all --threads 1" + common + (root / "t1").string()), 0);
  ASSERT_EQ(run("experiment all --threads 2" + common + (root / "t2").string()), 0);
  std::size_t compared = 0;
  for (const auto& entry : fs::directory_iterator(root / "t1")) {
    if (entry.path().extension() != ".csv") continue;
    const fs::path other = root / "t2" / entry.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(slurp(entry.path()), slurp(other)) << entry.path().filename();
    ++compared;
  }
  EXPECT_GE(compared, 9u);  // nodes/edges of E1 and E3, stepsize, both learning CSVs, paths, zeros
  EXPECT_TRUE(fs::exists(root / "t1" / "summary.md"));
  fs::remove_all(root);
}

TEST(ExperimentCli, BadNameFailsWithNonZeroExit) {
  EXPECT_NE(run("experiment e9-nothing --trials 1 --out " + (fs::path(testing::TempDir()) / "anc_bad").string()), 0);
}
