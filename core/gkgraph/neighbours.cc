// SPDX-License-Identifier: Apache-2.0
#include "core/gkgraph/neighbours.h"

// Boost Graph is header-only: core links nothing for it (docs/design.md §2).
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/kruskal_min_spanning_tree.hpp>
#include <cstddef>
#include <iterator>

namespace gkplan {

std::vector<NeighbourPair> ConnectNeighbours(const std::vector<Eigen::Vector3d>& points, double radius) {
  using DistanceGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS, boost::no_property,
                                              boost::property<boost::edge_weight_t, double>>;
  const std::size_t n = points.size();
  DistanceGraph complete(n);
  std::vector<std::vector<char>> kept(n, std::vector<char>(n, 0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d = (points[i] - points[j]).norm();
      boost::add_edge(i, j, d, complete);
      if (d < radius) kept[i][j] = 1;
    }
  }
  std::vector<boost::graph_traits<DistanceGraph>::edge_descriptor> tree;
  boost::kruskal_minimum_spanning_tree(complete, std::back_inserter(tree));
  for (const auto& e : tree) {
    const std::size_t a = boost::source(e, complete), b = boost::target(e, complete);
    kept[std::min(a, b)][std::max(a, b)] = 1;
  }
  std::vector<NeighbourPair> out;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (kept[i][j]) out.push_back({static_cast<int>(i), static_cast<int>(j), (points[i] - points[j]).norm()});
    }
  }
  return out;
}

}  // namespace gkplan
