// SPDX-License-Identifier: Apache-2.0
// The TOML configuration loader: every key reaches the right EngineConfig /
// RunConfig field, defaults are the documented ones, and bad keys or values
// are rejected with a message naming the key.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "anc/engine/engine.hpp"
#include "anc/engine/engine_q15.hpp"
#include "anc/engine/validate.hpp"
#include "anc/io/config.hpp"

namespace {

using anc::io::ConfigError;
using anc::io::parse_config;

const char* kMinimal = "[network]\nnodes = 3\n[paths]\nsecondary = [1.0, 0.5]\n";

std::string error_of(const std::string& text) {
  try {
    (void)parse_config(text, "c.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsAreTheDocumentedOnes) {
  const auto rc = parse_config(kMinimal, "c.toml");
  const auto& c = rc.engine;
  EXPECT_EQ(rc.kernel, anc::io::Kernel::f32);
  EXPECT_EQ(rc.block_size, 64u);
  EXPECT_FALSE(rc.sample_rate.has_value());
  EXPECT_TRUE(rc.primary.empty());
  EXPECT_EQ(c.mode, anc::Mode::anc_offline);
  EXPECT_EQ(c.nodes, 3u);
  EXPECT_EQ(c.decimation, 2u);
  EXPECT_EQ(c.phase, 0u);
  EXPECT_EQ(c.decimator_taps, 0u);  // = 16Δ + 1 in the engine
  EXPECT_EQ(anc::decimator_taps_for(c).size(), 33u);
  EXPECT_EQ(c.fast_taps, 16u);
  EXPECT_EQ(c.slow_taps, 8u);
  EXPECT_DOUBLE_EQ(c.mu_fast, 0.005);
  EXPECT_DOUBLE_EQ(c.mu_slow, 0.005);
  EXPECT_FALSE(c.normalized);
  EXPECT_DOUBLE_EQ(c.epsilon, 1e-6);
  EXPECT_DOUBLE_EQ(c.leakage, 0.0);
  EXPECT_EQ(c.update, anc::Update::every_sample);
  EXPECT_EQ(c.combine_every, 1u);
  EXPECT_EQ(rc.topology, anc::Topology::ring);
  EXPECT_EQ(rc.combination, anc::Combination::metropolis);
  // Ring of 3 with Metropolis: every n_k = 3, so c_lk = 1/3 everywhere.
  for (std::size_t l = 0; l < 3; ++l)
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(c.combination(l, k), 1.0 / 3.0, 1e-15);
  ASSERT_EQ(c.secondary.size(), 1u);
  EXPECT_EQ(c.secondary[0], (std::vector<double>{1.0, 0.5}));
  EXPECT_TRUE(c.secondary_model.empty());
  EXPECT_EQ(c.layout, anc::EngineConfig::Layout::automatic);
}

TEST(Config, EveryKeyReachesItsField) {
  const auto rc = parse_config(R"(
[audio]
sample_rate = 8000
block_size = 7
[rates]
decimation = 3
phase = 2
decimator_coeffs = [0.25, 0.5, 0.25]
[network]
nodes = 4
topology = "explicit"
edges = [[0, 1], [1, 2], [2, 3]]
combination = "uniform"
combine_every = 2
[filter]
kernel = "f64"
fast_taps = 5
slow_taps = 0
mu_fast = 0
mu_slow = 0.25
normalized = true
epsilon = 0.5
leakage = 0.125
update = "slow_rate"
post_shift = 3
layout = "taps"
[paths]
secondary = [[1.0], [0.5], [0.25], [2.0]]
secondary_model = [1.0, 0.0]
primary = [0.0, 1.0]
)",
                               "c.toml");
  const auto& c = rc.engine;
  EXPECT_EQ(rc.sample_rate.value_or(0), 8000.0);
  EXPECT_EQ(rc.block_size, 7u);
  EXPECT_EQ(c.decimation, 3u);
  EXPECT_EQ(c.phase, 2u);
  EXPECT_EQ(c.decimator_coeffs, (std::vector<double>{0.25, 0.5, 0.25}));
  EXPECT_EQ(c.nodes, 4u);
  EXPECT_EQ(rc.topology, anc::Topology::explicit_edges);
  EXPECT_EQ(rc.graph.edges().size(), 3u);
  EXPECT_EQ(rc.combination, anc::Combination::uniform);
  // Uniform on a line: node 0 has n_0 = 2, so c_00 = c_10 = 1/2.
  EXPECT_DOUBLE_EQ(c.combination(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(c.combination(1, 0), 0.5);
  EXPECT_DOUBLE_EQ(c.combination(2, 0), 0.0);
  EXPECT_EQ(c.combine_every, 2u);
  EXPECT_EQ(rc.kernel, anc::io::Kernel::f64);
  EXPECT_EQ(c.fast_taps, 5u);
  EXPECT_EQ(c.slow_taps, 0u);
  EXPECT_EQ(c.mu_fast, 0.0);
  EXPECT_EQ(c.mu_slow, 0.25);
  EXPECT_TRUE(c.normalized);
  EXPECT_EQ(c.epsilon, 0.5);
  EXPECT_EQ(c.leakage, 0.125);
  EXPECT_EQ(c.update, anc::Update::slow_rate);
  EXPECT_EQ(rc.post_shift, 3);
  EXPECT_EQ(c.layout, anc::EngineConfig::Layout::tap_lanes);
  EXPECT_EQ(c.secondary.size(), 4u);
  EXPECT_EQ(c.secondary[3], (std::vector<double>{2.0}));
  EXPECT_EQ(c.secondary_model, (std::vector<std::vector<double>>{{1.0, 0.0}}));
  EXPECT_EQ(rc.primary, (std::vector<std::vector<double>>{{0.0, 1.0}}));
  EXPECT_EQ(rc.input_channels(), 4u);
}

TEST(Config, RejectsUnknownKeysNamingThem) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[filter]\nmu_fst = 0.1\n"), "c.toml: unknown key filter.mu_fst");
  EXPECT_EQ(error_of(std::string(kMinimal) + "[extra]\na = 1\n"), "c.toml: unknown key extra");
}

struct BadValue {
  const char* toml;
  const char* message;
};

class ConfigBadValue : public ::testing::TestWithParam<BadValue> {};

TEST_P(ConfigBadValue, IsRejectedNamingTheKey) {
  const std::string msg = error_of(GetParam().toml);
  EXPECT_NE(msg.find(GetParam().message), std::string::npos) << "got: " << msg;
  EXPECT_EQ(msg.rfind("c.toml:", 0), 0u) << msg;
}

#define NET "[network]\nnodes = 3\n"
#define SEC "[paths]\nsecondary = [1.0]\n"
INSTANTIATE_TEST_SUITE_P(
    All, ConfigBadValue,
    ::testing::Values(
        BadValue{NET SEC "[audio]\nblock_size = 0\n", "audio.block_size must be >= 1"},
        BadValue{NET SEC "[audio]\nsample_rate = -1\n", "audio.sample_rate must be > 0"},
        BadValue{NET SEC "[rates]\ndecimation = 0\n", "rates.decimation must be >= 1"},
        BadValue{NET SEC "[rates]\ndecimation = 2\nphase = 2\n", "rates.phase must be < rates.decimation"},
        BadValue{NET SEC "[rates]\ndecimator_taps = 0\n", "rates.decimator_taps must be >= 1"},
        BadValue{"[network]\nnodes = 0\n" SEC, "network.nodes must be >= 1"},
        BadValue{SEC, "network.nodes is required"},
        BadValue{NET "topology = \"torus\"\n" SEC, "network.topology must be one of"},
        BadValue{NET "topology = \"geometric\"\nradius = 0\n" SEC, "network.radius must be > 0"},
        BadValue{NET "combination = \"max\"\n" SEC, "network.combination must be one of"},
        BadValue{NET "combine_every = 0\n" SEC, "network.combine_every must be >= 1"},
        BadValue{NET "topology = \"explicit\"\nedges = [[0, 1]]\n" SEC, "disconnected"},
        BadValue{NET "topology = \"explicit\"\nedges = [[0, 3]]\n" SEC, "network.edges has an index"},
        BadValue{NET SEC "[filter]\nkernel = \"f16\"\n", "filter.kernel must be one of"},
        BadValue{NET SEC "[filter]\nfast_taps = 0\n", "filter.fast_taps must be >= 1"},
        BadValue{NET SEC "[filter]\nslow_taps = -1\n", "filter.slow_taps must be >= 0"},
        BadValue{NET SEC "[filter]\nmu_fast = -0.1\n", "filter.mu_fast must be >= 0"},
        BadValue{NET SEC "[filter]\nmu_slow = -1e-9\n", "filter.mu_slow must be >= 0"},
        BadValue{NET SEC "[filter]\nmu_fast = \"big\"\n", "filter.mu_fast must be a number"},
        BadValue{NET SEC "[filter]\nepsilon = 0\n", "filter.epsilon must be > 0"},
        BadValue{NET SEC "[filter]\nleakage = -1\n", "filter.leakage must be >= 0"},
        BadValue{NET SEC "[filter]\nupdate = \"never\"\n", "filter.update must be"},
        BadValue{NET SEC "[filter]\npost_shift = 8\n", "filter.post_shift must be in 0..7"},
        BadValue{NET SEC "[filter]\nlayout = \"soa\"\n", "filter.layout must be auto, lanes, taps or reference"},
        BadValue{NET SEC "[filter]\nkernel = \"q15\"\noutput_limit = 1.5\n",
                 "filter.output_limit must be <= 1 (full scale) for filter.kernel = \"q15\""},
        BadValue{NET SEC "[filter]\noutput_limit = 1e39\n",
                 "filter.output_limit = 1e+39 is beyond the range of a 32-bit"},
        BadValue{NET SEC "[filter]\noutput_limit = -1\n", "filter.output_limit must be finite and > 0"},
        BadValue{"[network]\nnodes = 3\ndrop_link = [[0, 0, 5]]\n" SEC, "network.drop_link needs two different nodes"},
        BadValue{"[network]\nnodes = 3\ndrop_link = [[0, 3, 5]]\n" SEC, "network.drop_link needs two different nodes"},
        BadValue{"[network]\nnodes = 3\ndrop_link = [0, 1, 5]\n" SEC,
                 "network.drop_link must be an array of [node, neighbour, step]"},
        BadValue{NET SEC "[transport]\nkind = \"dds\"\n", "transport.kind must be inproc or zeromq"},
        BadValue{NET SEC "[transport]\nsync = \"eventually\"\n", "transport.sync must be lockstep or latest"},
        BadValue{NET SEC "[transport]\nendpoints = [\"tcp://127.0.0.1:1\"]\n",
                 "transport.endpoints must have one endpoint per node (3)"},
        BadValue{NET SEC "[transport]\ntimeout_ms = 100\nheartbeat_ms = 100\n",
                 "transport.heartbeat_ms must be < transport.timeout_ms"},
        BadValue{NET SEC "[transport]\ndrop = 1.5\n", "transport.drop must be"},
        BadValue{NET SEC "[transport]\nfault_exit_at_step = -2\n", "transport.fault_exit_at_step must be >= -1"},
        BadValue{NET SEC "[transport]\nbogus = 1\n", "transport.bogus"},
        BadValue{NET, "paths.secondary (or paths.secondary_file) is required"},
        BadValue{NET SEC "[filter]\nmode = \"identify\"\n", "filter.mode must be anc or estimation"},
        BadValue{NET "[paths]\nsecondary = [[1.0], [2.0]]\n", "paths.secondary must have 1 row or one per node"},
        BadValue{NET "[paths]\nsecondary = []\n", "paths.secondary must be a non-empty array"},
        BadValue{NET SEC "secondary_file = \"s.txt\"\n", "paths.secondary and paths.secondary_file are both given"},
        BadValue{NET "[paths]\nsecondary_file = \"/nonexistent/s.txt\"\n", "paths.secondary_file"},
        BadValue{NET SEC "primary = [1.0, \"a\"]\n", "paths.primary must be an array of numbers"},
        BadValue{NET SEC "[filter\n", "c.toml:5:8: Error while parsing table header"}));

// One validator: a value the engines reject is rejected by the parser with
// the same message (the file name in front), for both sample formats.
struct SharedRule {
  const char* toml;  // appended to a minimal f32 (or q15) file
  bool q15;
  const char* message;
};

class ConfigSharedRule : public ::testing::TestWithParam<SharedRule> {};

template <class Eng>
std::string engine_error(const anc::EngineConfig& c) {
  try {
    Eng e(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST_P(ConfigSharedRule, ParserAndEngineGiveTheSameMessage) {
  const SharedRule& r = GetParam();
  const std::string head =
      std::string(NET "[paths]\nsecondary = [0.5]\n[filter]\nkernel = \"") + (r.q15 ? "q15" : "f32") + "\"\n";
  // The same values, taken from a file that differs only in the bad one.
  const std::string good = head + "mu_fast = 0.01\n";
  anc::EngineConfig c = parse_config(good, "c.toml").engine;
  const std::string parsed = error_of(head + r.toml);
  EXPECT_EQ(parsed, std::string("c.toml: ") + r.message);
  // Apply the bad value to the engine configuration directly.
  const std::string key = std::string(r.toml).substr(0, std::string(r.toml).find(' '));
  const double v = std::stod(std::string(r.toml).substr(std::string(r.toml).find('=') + 1));
  if (key == "mu_fast") c.mu_fast = v;
  if (key == "epsilon") c.epsilon = v;
  if (key == "leakage") c.leakage = v;
  if (key == "post_shift") c.q15_post_shift = static_cast<int>(v);
  if (key == "output_limit") c.watchdog_output_limit = v;
  const auto format = r.q15 ? anc::SampleFormat::q15 : anc::SampleFormat::floating;
  ASSERT_TRUE(anc::find_config_issue(c, format).has_value()) << r.toml;
  EXPECT_EQ(anc::find_config_issue(c, format)->message, r.message);
  EXPECT_EQ(r.q15 ? engine_error<anc::EngineQ15>(c) : engine_error<anc::Engine<float>>(c), r.message);
}

INSTANTIATE_TEST_SUITE_P(
    All, ConfigSharedRule,
    ::testing::Values(SharedRule{"mu_fast = -0.5\n", false, "filter.mu_fast must be >= 0"},
                      SharedRule{"mu_fast = 1.0\n", true, "filter.mu_fast must be in [0, 1) for kernel q15"},
                      SharedRule{"epsilon = 0\n", false, "filter.epsilon must be > 0"},
                      SharedRule{"leakage = 300\n", false,
                                 "filter.leakage times the step size must be < 1 (the weights would be flipped "
                                 "each update)"},
                      SharedRule{"leakage = 1.5\n", true, "filter.leakage must be in [0, 1) for kernel q15"},
                      SharedRule{"post_shift = 9\n", false, "filter.post_shift must be in 0..7"},
                      SharedRule{"output_limit = 0\n", false, "filter.output_limit must be finite and > 0"},
                      SharedRule{"output_limit = 1e-6\n", true,
                                 "filter.output_limit must be at least 1 LSB (2^-15) for filter.kernel = \"q15\""}));

TEST(Config, OutputLimitDefaultsToFullScale) {
  EXPECT_EQ(parse_config(kMinimal, "c.toml").engine.watchdog_output_limit, 1.0);
  const auto rc = parse_config(std::string(kMinimal) + "[filter]\noutput_limit = 0.25\n", "c.toml");
  EXPECT_EQ(rc.engine.watchdog_output_limit, 0.25);
}

TEST(Config, EstimationModeNeedsNoSecondaryPath) {
  const auto rc = parse_config("[network]\nnodes = 3\n[filter]\nmode = \"estimation\"\n", "c.toml");
  EXPECT_EQ(rc.engine.mode, anc::Mode::estimation);
  EXPECT_TRUE(rc.engine.secondary.empty());
}

TEST(Config, MuZeroIsAccepted) {
  const auto rc = parse_config(std::string(kMinimal) + "[filter]\nmu_fast = 0.0\nmu_slow = 0\n", "c.toml");
  EXPECT_EQ(rc.engine.mu_fast, 0.0);
  EXPECT_EQ(rc.engine.mu_slow, 0.0);
}

}  // namespace

namespace {

std::string matrix_rows(std::size_t rows, double first = 0.5) {
  std::string s = "[";
  for (std::size_t i = 0; i < rows; ++i) s += (i ? ", [" : "[") + std::to_string(first) + ", 0.1]";
  return s + "]";
}

TEST(ConfigCoupled, SecondaryMatrixAlgorithmAndChannels) {
  const std::string text =
      "[network]\nnodes = 3\n[filter]\nalgorithm = \"adfxlms\"\n[paths]\nsecondary_matrix = " + matrix_rows(9) +
      "\nprimary = [[1.0], [0.5], [0.25]]\n";
  const auto rc = parse_config(text, "c.toml");
  EXPECT_EQ(rc.engine.algorithm, anc::Algorithm::adfxlms);
  EXPECT_EQ(rc.engine.secondary_matrix.size(), 9u);
  EXPECT_TRUE(rc.engine.coupled());
  EXPECT_EQ(rc.input_channels(), 1u);  // the shared x; d from the primary paths
  const auto rc2 = parse_config("[network]\nnodes = 3\n[paths]\nsecondary_matrix = " + matrix_rows(9) + "\n", "c.toml");
  EXPECT_EQ(rc2.engine.algorithm, anc::Algorithm::fxdmlms);
  EXPECT_EQ(rc2.input_channels(), 4u);  // x, d_1..d_3
}

TEST(ConfigCoupled, BadValuesAreRejectedNamingTheKey) {
  const std::string net = "[network]\nnodes = 3\n";
  const auto has = [](const std::string& msg, const std::string& what) { return msg.find(what) != std::string::npos; };
  std::string m = error_of(net + "[paths]\nsecondary_matrix = " + matrix_rows(4) + "\n");
  EXPECT_TRUE(has(m, "paths.secondary_matrix must have N² = 9 rows")) << m;
  m = error_of(net + "[filter]\nalgorithm = \"foo\"\n[paths]\nsecondary = [1.0]\n");
  EXPECT_TRUE(has(m, "filter.algorithm must be one of")) << m;
  m = error_of(net + "[filter]\nalgorithm = \"multichannel\"\n[paths]\nsecondary = [1.0]\n");
  EXPECT_TRUE(has(m, "filter.algorithm = multichannel needs a coupled plant")) << m;
  m = error_of(net + "[paths]\nsecondary = [1.0]\nsecondary_matrix = " + matrix_rows(9) + "\n");
  EXPECT_TRUE(has(m, "both given")) << m;
  m = error_of(net + "[paths]\nsecondary_matrix = " + matrix_rows(9) + "\nprimary = [1.0]\n");
  EXPECT_TRUE(has(m, "paths.primary must have one row per node (3)")) << m;
  m = error_of(net + "[room]\ncoupling = 0.5\n");
  EXPECT_TRUE(has(m, "needs audio.sample_rate")) << m;
  m = error_of("[audio]\nsample_rate = 8000\n" + net + "[room]\ncoupling = 1.5\n");
  EXPECT_TRUE(has(m, "room.coupling must be <= 1")) << m;
  m = error_of("[audio]\nsample_rate = 8000\n" + net + "[room]\nsource = [7.0, 1.0, 1.0]\n");
  EXPECT_TRUE(has(m, "room.source must lie inside room.size")) << m;
  m = error_of("[audio]\nsample_rate = 8000\n" + net + "[room]\n[paths]\nsecondary = [1.0]\n");
  EXPECT_TRUE(has(m, "[room] computes the primary and secondary paths")) << m;
  m = error_of(net + "[filter]\nkernel = \"q15\"\nalgorithm = \"adfxlms\"\n[paths]\nsecondary_matrix = " +
               matrix_rows(9) + "\n");
  EXPECT_TRUE(has(m, "q15 runs the coupled plant with fxdmlms or none, not adfxlms")) << m;
  EXPECT_EQ(error_of(net + "[filter]\nkernel = \"q15\"\n[paths]\nsecondary_matrix = " + matrix_rows(9) + "\n"), "");
  m = error_of(net + "[filter]\nkernel = \"q15\"\nalgorithm = \"none\"\n[paths]\nsecondary_matrix = " +
               matrix_rows(9, 1.5) + "\n");
  EXPECT_TRUE(has(m, "paths.secondary_matrix (node 0): tap 0 (1.500000) does not fit Q15")) << m;
}

TEST(ConfigCoupled, RoomKeysReachTheirFields) {
  const auto rc = parse_config(
      "[audio]\nsample_rate = 8000\n[network]\nnodes = 2\n[filter]\nalgorithm = \"multichannel\"\n"
      "[room]\nsize = [5, 4, 3]\nbeta = 0.3\norder = 1\nsource = [1, 1, 1]\nspeakers = [[2, 2, 1], [3, 2, 1]]\n"
      "mics = [[2.1, 2, 1], [3.1, 2, 1]]\nprimary_taps = 300\nsecondary_taps = 200\nprimary_delay = 7\n"
      "coupling = 0.25\n",
      "c.toml");
  ASSERT_TRUE(rc.room.has_value());
  const auto& r = *rc.room;
  EXPECT_EQ(r.size, (std::array<double, 3>{5, 4, 3}));
  EXPECT_DOUBLE_EQ(r.beta, 0.3);
  EXPECT_EQ(r.order, 1u);
  EXPECT_EQ(*r.source, (std::array<double, 3>{1, 1, 1}));
  EXPECT_EQ(r.speakers.size(), 2u);
  EXPECT_EQ(r.mics[1], (std::array<double, 3>{3.1, 2, 1}));
  EXPECT_EQ(r.primary_taps, 300u);
  EXPECT_EQ(r.secondary_taps, 200u);
  EXPECT_EQ(r.primary_delay, 7u);
  EXPECT_DOUBLE_EQ(r.coupling, 0.25);
  EXPECT_EQ(rc.input_channels(), 1u);
  EXPECT_TRUE(rc.engine.secondary_matrix.empty());  // resolved by the tool (anc::sim)
}

}  // namespace

TEST(Config, OnlineModelAndPathChangeKeysReachTheirFields) {
  const auto rc = parse_config(R"(
[audio]
sample_rate = 8000
[network]
nodes = 2
[paths]
secondary = [1.0, 0.5]
[online_model]
method = "akhtar"
taps = 12
noise_rms = 0.2
noise_rms_min = 0.01
schedule = "residual"
noise_ratio_db = -9
mu = 0.03
normalized = false
mu_min = 0.002
mu_max = 0.04
smoothing = 0.99
seed = 5
refilter = "transient"
[path_change]
at = 1.5
delay = 2
gain = -0.5
)",
                               "c.toml");
  const anc::OnlineModelConfig& o = rc.engine.online;
  EXPECT_EQ(o.method, anc::OnlineMethod::akhtar);
  EXPECT_EQ(o.taps, 12u);
  EXPECT_EQ(o.noise_rms, 0.2);
  EXPECT_EQ(o.noise_rms_min, 0.01);
  EXPECT_EQ(o.schedule, anc::OnlineModelConfig::Schedule::residual);
  EXPECT_EQ(o.noise_ratio_db, -9.0);
  EXPECT_EQ(o.mu, 0.03);
  EXPECT_FALSE(o.normalized);
  EXPECT_EQ(o.mu_min, 0.002);
  EXPECT_EQ(o.mu_max, 0.04);
  EXPECT_EQ(o.smoothing, 0.99);
  EXPECT_EQ(o.seed, 5u);
  EXPECT_EQ(o.refilter, anc::OnlineModelConfig::Refilter::transient);
  EXPECT_EQ(rc.engine.plant_change.at, 12000u);
  EXPECT_EQ(rc.engine.plant_change.secondary, (std::vector<std::vector<double>>{{0.0, 0.0, -0.5, -0.25}}));

  const auto defaults = parse_config("[network]\nnodes = 1\n[paths]\nsecondary = [1.0]\n", "c.toml");
  EXPECT_EQ(defaults.engine.online.method, anc::OnlineMethod::none);
  EXPECT_FALSE(defaults.engine.plant_change.enabled());
  EXPECT_EQ(anc::online_model_taps(defaults.engine), 9u);  // the model's length + 8

  const auto error = [](const std::string& text) {
    try {
      (void)parse_config(text, "c.toml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string base = "[network]\nnodes = 1\n[paths]\nsecondary = [1.0, 0.5]\n";
  EXPECT_EQ(error(base + "[path_change]\nat = 1\n"),
            "c.toml: path_change.at needs audio.sample_rate (the change time is in seconds)");
  EXPECT_EQ(error(base + "[online_model]\nmethod = \"lms\"\n"),
            "c.toml: online_model.method must be none, eriksson or akhtar");
  EXPECT_EQ(error(base + "[online_model]\nmethod = \"eriksson\"\ntaps = 1\n"),
            "c.toml: online_model.taps (1) must be >= the initial model's length (2)");
  EXPECT_EQ(error(base + "[filter]\nkernel = \"q15\"\n[online_model]\nmethod = \"eriksson\"\n"),
            "c.toml: online_model.method: online modelling runs in f32 or f64, not q15");
}
