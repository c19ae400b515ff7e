// SPDX-License-Identifier: Apache-2.0
#include "anc/engine/network.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "anc/dsp/random.hpp"

namespace anc {
namespace {

Graph empty_graph(std::size_t n) {
  if (n < 1) throw std::invalid_argument("network.nodes must be >= 1");
  Graph g;
  g.nodes = n;
  g.adjacency.assign(n, {});
  g.positions.resize(n);
  const double two_pi = 6.28318530717958647692;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = two_pi * static_cast<double>(k) / static_cast<double>(n);
    g.positions[k] = {0.5 + 0.45 * std::cos(a), 0.5 + 0.45 * std::sin(a)};
  }
  return g;
}

void add_edge(Graph& g, std::size_t a, std::size_t b) {
  auto& na = g.adjacency[a];
  if (std::find(na.begin(), na.end(), b) != na.end()) return;
  na.push_back(static_cast<std::uint32_t>(b));
  g.adjacency[b].push_back(static_cast<std::uint32_t>(a));
}

void sort_adjacency(Graph& g) {
  for (auto& a : g.adjacency) std::sort(a.begin(), a.end());
}

}  // namespace

std::vector<std::pair<std::uint32_t, std::uint32_t>> Graph::edges() const {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t k = 0; k < nodes; ++k)
    for (std::uint32_t l : adjacency[k])
      if (l > k) out.emplace_back(static_cast<std::uint32_t>(k), l);
  return out;
}

bool Graph::connected() const {
  if (nodes == 0) return false;
  std::vector<char> seen(nodes, 0);
  std::vector<std::uint32_t> stack{0};
  seen[0] = 1;
  std::size_t count = 1;
  while (!stack.empty()) {
    const std::uint32_t k = stack.back();
    stack.pop_back();
    for (std::uint32_t l : adjacency[k])
      if (!seen[l]) {
        seen[l] = 1;
        ++count;
        stack.push_back(l);
      }
  }
  return count == nodes;
}

Graph make_ring(std::size_t n) {
  Graph g = empty_graph(n);
  for (std::size_t k = 0; n > 1 && k < n; ++k) add_edge(g, k, (k + 1) % n);
  sort_adjacency(g);
  return g;
}

Graph make_line(std::size_t n) {
  Graph g = empty_graph(n);
  for (std::size_t k = 0; k + 1 < n; ++k) add_edge(g, k, k + 1);
  return g;
}

Graph make_star(std::size_t n) {
  Graph g = empty_graph(n);
  for (std::size_t k = 1; k < n; ++k) add_edge(g, 0, k);
  g.positions[0] = {0.5, 0.5};
  return g;
}

Graph make_full(std::size_t n) {
  Graph g = empty_graph(n);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) add_edge(g, a, b);
  return g;
}

Graph make_geometric(std::size_t n, double radius, std::uint64_t seed, std::size_t max_draws) {
  if (!(radius > 0.0)) throw std::invalid_argument("network.radius must be > 0");
  if (n < 1) throw std::invalid_argument("network.nodes must be >= 1");
  const double r2 = radius * radius;
  std::vector<std::array<double, 2>> pos(n);
  std::vector<std::uint32_t> parent(n);
  const auto near = [&](std::size_t a, std::size_t b) {
    const double dx = pos[a][0] - pos[b][0];
    const double dy = pos[a][1] - pos[b][1];
    return dx * dx + dy * dy <= r2;
  };
  const auto root = [&](std::uint32_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  // Each draw is checked for connectivity before a graph is built: first
  // that no node is isolated (rejects a hopeless radius after a few
  // distances), then union-find over the pairs within the radius, stopping
  // once all nodes are one component. The graph of a draw is the same as
  // building it first and testing it.
  const auto connected = [&] {
    if (n == 1) return true;
    for (std::size_t a = 0; a < n; ++a) {
      bool any = false;
      for (std::size_t b = 0; b < n && !any; ++b) any = b != a && near(a, b);
      if (!any) return false;
    }
    for (std::size_t k = 0; k < n; ++k) parent[k] = static_cast<std::uint32_t>(k);
    std::size_t components = n;
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) {
        if (!near(a, b)) continue;
        const std::uint32_t ra = root(static_cast<std::uint32_t>(a)), rb = root(static_cast<std::uint32_t>(b));
        if (ra == rb) continue;
        parent[ra] = rb;
        if (--components == 1) return true;
      }
    return false;
  };
  for (std::size_t draw = 0; draw < max_draws; ++draw) {
    Rng rng(seed + draw, 0x67656f6d);  // stream tag: "geom"
    for (auto& p : pos) p = {rng.uniform(), rng.uniform()};
    if (!connected()) continue;
    Graph g = empty_graph(n);
    g.positions = pos;
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if (near(a, b)) add_edge(g, a, b);
    sort_adjacency(g);
    g.seed_used = seed + draw;
    return g;
  }
  throw std::invalid_argument("network.radius " + std::to_string(radius) + " gives no connected geometric graph of " +
                              std::to_string(n) + " nodes");
}

Graph make_explicit(std::size_t n, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
  Graph g = empty_graph(n);
  for (const auto& [a, b] : edges) {
    if (a >= n || b >= n)
      throw std::invalid_argument("network.edges: edge [" + std::to_string(a) + ", " + std::to_string(b) +
                                  "] names a node >= nodes = " + std::to_string(n));
    if (a == b)
      throw std::invalid_argument("network.edges: self-loop [" + std::to_string(a) + ", " + std::to_string(b) + "]");
    add_edge(g, a, b);
  }
  sort_adjacency(g);
  if (!g.connected()) throw std::invalid_argument("network.edges: the explicit graph is disconnected");
  return g;
}

Topology parse_topology(const std::string& name) {
  if (name == "ring") return Topology::ring;
  if (name == "line") return Topology::line;
  if (name == "star") return Topology::star;
  if (name == "full") return Topology::full;
  if (name == "geometric") return Topology::geometric;
  if (name == "explicit") return Topology::explicit_edges;
  throw std::invalid_argument("network.topology: unknown value '" + name +
                              "' (ring, line, star, full, geometric, explicit)");
}

Combination parse_combination(const std::string& name) {
  if (name == "metropolis") return Combination::metropolis;
  if (name == "uniform") return Combination::uniform;
  if (name == "relative_degree") return Combination::relative_degree;
  if (name == "none") return Combination::none;
  throw std::invalid_argument("network.combination: unknown value '" + name +
                              "' (metropolis, uniform, relative_degree, none)");
}

const char* to_string(Topology t) {
  switch (t) {
    case Topology::ring:
      return "ring";
    case Topology::line:
      return "line";
    case Topology::star:
      return "star";
    case Topology::full:
      return "full";
    case Topology::geometric:
      return "geometric";
    case Topology::explicit_edges:
      return "explicit";
  }
  return "?";
}

const char* to_string(Combination c) {
  switch (c) {
    case Combination::metropolis:
      return "metropolis";
    case Combination::uniform:
      return "uniform";
    case Combination::relative_degree:
      return "relative_degree";
    case Combination::none:
      return "none";
  }
  return "?";
}

CombinationMatrix combination_matrix(const Graph& g, Combination rule) {
  const std::size_t n = g.nodes;
  CombinationMatrix m;
  m.nodes = n;
  m.c.assign(n * n, 0.0);
  auto at = [&](std::size_t l, std::size_t k) -> double& { return m.c[l + k * n]; };
  for (std::size_t k = 0; k < n; ++k) {
    const double nk = static_cast<double>(g.degree(k));
    switch (rule) {
      case Combination::none:
        at(k, k) = 1.0;
        break;
      case Combination::uniform:
        at(k, k) = 1.0 / nk;
        for (std::uint32_t l : g.adjacency[k]) at(l, k) = 1.0 / nk;
        break;
      case Combination::metropolis: {
        double off = 0.0;
        for (std::uint32_t l : g.adjacency[k]) {
          const double c = 1.0 / std::max(nk, static_cast<double>(g.degree(l)));
          at(l, k) = c;
          off += c;
        }
        at(k, k) = 1.0 - off;
        break;
      }
      case Combination::relative_degree: {
        double total = nk;
        for (std::uint32_t l : g.adjacency[k]) total += static_cast<double>(g.degree(l));
        at(k, k) = nk / total;
        for (std::uint32_t l : g.adjacency[k]) at(l, k) = static_cast<double>(g.degree(l)) / total;
        break;
      }
    }
  }
  return m;
}

}  // namespace anc
