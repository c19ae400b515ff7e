// SPDX-License-Identifier: Apache-2.0
// Sensor-network graphs and Adapt-then-Combine combination matrices (§5).
//
// A Graph is undirected; neighbourhoods N_k are closed (they include k).
// A CombinationMatrix C holds c_lk (weight of neighbour l's estimate at node
// k): every column sums to one, entries are non-negative and zero off N_k.
// Set-up time only: these allocate and throw std::invalid_argument on bad
// input, with a message naming the problem.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace anc {

enum class Topology { ring, line, star, full, geometric, explicit_edges };
enum class Combination { metropolis, uniform, relative_degree, none };

struct Graph {
  std::size_t nodes = 0;
  /// adjacency[k]: the neighbours of k, excluding k, ascending.
  std::vector<std::vector<std::uint32_t>> adjacency;
  /// Node positions in the unit square (geometric graphs; a circle layout otherwise).
  std::vector<std::array<double, 2>> positions;
  /// The seed that produced a geometric graph (after redraws), else 0.
  std::uint64_t seed_used = 0;

  /// n_k = |N_k|, the closed-neighbourhood size.
  std::size_t degree(std::size_t k) const { return adjacency[k].size() + 1; }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges() const;
  bool connected() const;
};

Graph make_ring(std::size_t n);
Graph make_line(std::size_t n);
Graph make_star(std::size_t n);
Graph make_full(std::size_t n);
/// N points uniform in the unit square, edge iff distance <= radius; redrawn
/// with seed + 1, seed + 2, … until connected (at most max_draws draws).
Graph make_geometric(std::size_t n, double radius, std::uint64_t seed, std::size_t max_draws = 10000);
/// Throws if an index is out of range, an edge is a self-loop, or the graph
/// is disconnected.
Graph make_explicit(std::size_t n, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges);

Topology parse_topology(const std::string& name);
Combination parse_combination(const std::string& name);
const char* to_string(Topology t);
const char* to_string(Combination c);

struct CombinationMatrix {
  std::size_t nodes = 0;
  std::vector<double> c;  // column-major: c[l + k * nodes] = c_lk
  double operator()(std::size_t l, std::size_t k) const { return c[l + k * nodes]; }
};

CombinationMatrix combination_matrix(const Graph& g, Combination rule);

}  // namespace anc
