// SPDX-License-Identifier: Apache-2.0
// Topologies and combination rules (SPEC §5).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "anc/dsp/random.hpp"
#include "anc/engine/network.hpp"

using namespace anc;

namespace {

bool adjacent(const Graph& g, std::size_t a, std::size_t b) {
  const auto& n = g.adjacency[a];
  return std::find(n.begin(), n.end(), b) != n.end();
}

std::vector<Graph> sample_graphs() {
  return {make_ring(7),
          make_line(5),
          make_star(6),
          make_full(4),
          make_geometric(20, 0.3, 1),
          make_geometric(10, 0.45, 7),
          make_explicit(4, {{0, 1}, {1, 2}, {1, 3}}),
          make_ring(1)};
}

}  // namespace

TEST(Combination, ColumnsSumToOneNonNegativeAndZeroOffTheGraph) {
  for (const Graph& g : sample_graphs())
    for (Combination rule :
         {Combination::metropolis, Combination::uniform, Combination::relative_degree, Combination::none}) {
      const CombinationMatrix c = combination_matrix(g, rule);
      for (std::size_t k = 0; k < g.nodes; ++k) {
        double sum = 0.0;
        for (std::size_t l = 0; l < g.nodes; ++l) {
          EXPECT_GE(c(l, k), 0.0);
          if (l != k && !adjacent(g, k, l)) {
            EXPECT_EQ(c(l, k), 0.0) << to_string(rule);
          }
          sum += c(l, k);
        }
        EXPECT_NEAR(sum, 1.0, 1e-14) << to_string(rule) << " column " << k;
      }
    }
}

TEST(Combination, MetropolisIsSymmetricAndMatchesTheFormula) {
  for (const Graph& g : sample_graphs()) {
    const CombinationMatrix c = combination_matrix(g, Combination::metropolis);
    for (std::size_t k = 0; k < g.nodes; ++k)
      for (std::size_t l = 0; l < g.nodes; ++l) {
        EXPECT_DOUBLE_EQ(c(l, k), c(k, l));
        if (l != k && adjacent(g, k, l)) {
          EXPECT_DOUBLE_EQ(c(l, k), 1.0 / static_cast<double>(std::max(g.degree(k), g.degree(l))));
        }
      }
  }
}

TEST(Combination, UniformRelativeDegreeAndNone) {
  const Graph g = make_star(5);  // hub degree n_0 = 5, leaves n_k = 2
  const CombinationMatrix u = combination_matrix(g, Combination::uniform);
  EXPECT_DOUBLE_EQ(u(3, 0), 1.0 / 5.0);
  EXPECT_DOUBLE_EQ(u(0, 3), 1.0 / 2.0);
  const CombinationMatrix r = combination_matrix(g, Combination::relative_degree);
  EXPECT_DOUBLE_EQ(r(0, 3), 5.0 / 7.0);  // n_0 / (n_0 + n_3)
  EXPECT_DOUBLE_EQ(r(3, 3), 2.0 / 7.0);
  const CombinationMatrix none = combination_matrix(g, Combination::none);
  for (std::size_t k = 0; k < 5; ++k)
    for (std::size_t l = 0; l < 5; ++l) EXPECT_EQ(none(l, k), l == k ? 1.0 : 0.0);
}

TEST(Topology, ShapesAreRight) {
  EXPECT_EQ(make_ring(6).edges().size(), 6u);
  EXPECT_EQ(make_line(6).edges().size(), 5u);
  EXPECT_EQ(make_star(6).edges().size(), 5u);
  EXPECT_EQ(make_full(6).edges().size(), 15u);
  for (const Graph& g : sample_graphs()) EXPECT_TRUE(g.connected());
}

TEST(Topology, GeometricIsConnectedDeterministicAndRespectsRadius) {
  const Graph a = make_geometric(20, 0.3, 11), b = make_geometric(20, 0.3, 11);
  EXPECT_TRUE(a.connected());
  EXPECT_EQ(a.adjacency, b.adjacency);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_GE(a.seed_used, 11u);
  for (std::size_t i = 0; i < a.nodes; ++i)
    for (std::size_t j = i + 1; j < a.nodes; ++j) {
      const double dx = a.positions[i][0] - a.positions[j][0], dy = a.positions[i][1] - a.positions[j][1];
      EXPECT_EQ(adjacent(a, i, j), dx * dx + dy * dy <= 0.09);
    }
  // A small radius forces redraws; the kept seed reproduces the same graph in one draw.
  const Graph c = make_geometric(12, 0.25, 5);
  EXPECT_TRUE(c.connected());
  EXPECT_EQ(make_geometric(12, 0.25, c.seed_used, 1).adjacency, c.adjacency);
  EXPECT_NE(make_geometric(20, 0.3, 12).positions, a.positions);
}

/// The construction rule written out plainly: draw after draw, positions from
/// Rng(seed + draw, "geom"), an edge for every pair within the radius, the
/// first draw whose graph is connected (breadth-first search).
struct NaiveGeometric {
  std::vector<std::array<double, 2>> positions;
  std::vector<std::vector<std::uint32_t>> adjacency;
  std::uint64_t seed_used = 0;
  bool found = false;
};
NaiveGeometric naive_geometric(std::size_t n, double radius, std::uint64_t seed, std::size_t max_draws) {
  NaiveGeometric r;
  for (std::size_t draw = 0; draw < max_draws; ++draw) {
    Rng rng(seed + draw, 0x67656f6d);
    std::vector<std::array<double, 2>> pos(n);
    for (auto& p : pos) p = {rng.uniform(), rng.uniform()};
    std::vector<std::vector<std::uint32_t>> adj(n);
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = 0; b < n; ++b) {
        const double dx = pos[a][0] - pos[b][0], dy = pos[a][1] - pos[b][1];
        if (a != b && dx * dx + dy * dy <= radius * radius) adj[a].push_back(static_cast<std::uint32_t>(b));
      }
    std::vector<char> seen(n, 0);
    std::vector<std::size_t> queue{0};
    seen[0] = 1;
    for (std::size_t i = 0; i < queue.size(); ++i)
      for (std::uint32_t l : adj[queue[i]])
        if (!seen[l]) seen[l] = 1, queue.push_back(l);
    if (queue.size() == n) {
      r = {pos, adj, seed + draw, true};
      return r;
    }
  }
  return r;
}

TEST(Topology, GeometricEqualsTheNaiveConstruction) {
  // Radii well above, near and below the connectivity threshold: many
  // redraws with no isolated node but several components among them.
  for (const auto& [n, radius] : std::vector<std::pair<std::size_t, double>>{
           {1, 0.1}, {2, 0.5}, {10, 0.45}, {20, 0.3}, {30, 0.2}, {40, 0.18}, {60, 0.15}})
    for (std::uint64_t seed : {1u, 7u, 123u}) {
      const NaiveGeometric want = naive_geometric(n, radius, seed, 2000);
      ASSERT_TRUE(want.found) << n << " " << radius;
      const Graph g = make_geometric(n, radius, seed, 2000);
      EXPECT_EQ(g.seed_used, want.seed_used) << n << " " << radius << " " << seed;
      EXPECT_EQ(g.positions, want.positions);
      EXPECT_EQ(g.adjacency, want.adjacency);
    }
  EXPECT_FALSE(naive_geometric(30, 0.05, 1, 50).found);
  EXPECT_THROW(make_geometric(30, 0.05, 1, 50), std::invalid_argument);
  // A radius no draw can connect, at the default 10,000 draws and 2,000
  // nodes: every draw is rejected at its first isolated node.
  EXPECT_THROW(make_geometric(2000, 0.001, 3), std::invalid_argument);
}

TEST(Topology, BadExplicitGraphsAreRejected) {
  EXPECT_THROW(make_explicit(4, {{0, 1}, {2, 3}}), std::invalid_argument);  // disconnected
  EXPECT_THROW(make_explicit(3, {{0, 3}}), std::invalid_argument);          // out of range
  EXPECT_THROW(make_explicit(3, {{1, 1}, {0, 2}}), std::invalid_argument);  // self-loop
  EXPECT_THROW(make_geometric(30, 0.01, 1, 20), std::invalid_argument);     // never connected
  EXPECT_THROW(parse_topology("torus"), std::invalid_argument);
}
