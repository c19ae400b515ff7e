// SPDX-License-Identifier: Apache-2.0
// `anc experiment all` gives byte-identical CSVs for --threads 1 and 2 (the
// per-trial random streams and the trial-order reduction at work end to end);
// the plot script draws every figure; bad names and --error-snr values fail.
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
  const fs::path root = fs::path(testing::TempDir()) / "anc_test_experiment_cli";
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
  EXPECT_GE(compared, 11u);  // nodes/edges of E1 and E3, both stepsize CSVs and the search, learning, paths, zeros
  EXPECT_TRUE(fs::exists(root / "t1" / "summary.md"));
  fs::remove_all(root);
}

TEST(ExperimentCli, PlotScriptDrawsEveryFigure) {
  // Smoke test of tools/plot_experiment.py (python3-matplotlib): every
  // figure of `all` is a PNG file.
  const fs::path dir = fs::path(testing::TempDir()) / "anc_experiment_plot_test";
  fs::remove_all(dir);
  ASSERT_EQ(run("experiment all --trials 1 --iterations 200 --threads 2 --out " + dir.string()), 0);
  for (const char* name :
       {"fig3_e1_topology.png", "fig4_e1_variance_snr.png", "fig5_e1_stepsize.png", "fig5b_e1_stepsize_all.png",
        "fig6_e1_emse.png", "fig6b_e1_msd.png", "fig6c_e1_update.png", "fig7_e3_topology.png", "fig8_e3_variance.png",
        "fig_e3_paths.png", "fig9_e3_residual.png", "fig9b_e3_kernels.png", "fig10_e3_stepsize.png"}) {
    const std::string png = slurp(dir / name);
    ASSERT_GT(png.size(), 8u) << name;
    EXPECT_EQ(png.substr(1, 3), "PNG") << name;
  }
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << "left behind: " << entry.path();
  fs::remove_all(dir);
}

TEST(ExperimentCli, BadNameFailsWithNonZeroExit) {
  EXPECT_NE(run("experiment e9-nothing --trials 1 --out " + (fs::path(testing::TempDir()) / "anc_bad").string()), 0);
}

TEST(ExperimentCli, BadErrorSnrFailsBeforeRunning) {
  const fs::path dir = fs::path(testing::TempDir()) / "anc_bad_snr";
  fs::remove_all(dir);
  for (const char* bad : {"abc", "25:15", "20:", "nan"})
    EXPECT_NE(
        run(std::string("experiment e3-learning --trials 1 --no-plot --error-snr ") + bad + " --out " + dir.string()),
        0)
        << bad;
  EXPECT_FALSE(fs::exists(dir / "summary.md"));
  fs::remove_all(dir);
}
