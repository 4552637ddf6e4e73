// SPDX-License-Identifier: Apache-2.0
// The vertex graph shared by perception and the bundled scenarios
// (core/gkgraph/neighbours.h).
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "core/gkgraph/neighbours.h"

namespace gkplan {
namespace {

std::vector<std::pair<int, int>> Edges(const std::vector<NeighbourPair>& pairs) {
  std::vector<std::pair<int, int>> out;
  for (const auto& p : pairs) out.emplace_back(p.i, p.j);
  return out;
}

TEST(ConnectNeighbours, KeepsPairsWithinTheRadiusSortedByIndex) {
  // A 0.3 m square: the four sides are within 0.5 m, the diagonals
  // (0.3 × √2 = 0.424 m) too; everything is kept once.
  const std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {0.3, 0, 0}, {0.3, 0.3, 0}, {0, 0.3, 0}};
  const auto pairs = ConnectNeighbours(p, 0.5);
  EXPECT_EQ(Edges(pairs), (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}));
  EXPECT_DOUBLE_EQ(pairs[1].distance, 0.3 * std::sqrt(2.0));
}

TEST(ConnectNeighbours, SpanningTreeJoinsClustersFartherApartThanTheRadius) {
  // Two pairs 0.1 m wide, 2 m apart: the radius links each pair; the
  // spanning tree adds the shortest link between them, 1 -> 2 (1.9 m), and
  // nothing else.
  const std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {0.1, 0, 0}, {2.0, 0, 0}, {2.1, 0, 0}};
  const auto pairs = ConnectNeighbours(p, 0.5);
  EXPECT_EQ(Edges(pairs), (std::vector<std::pair<int, int>>{{0, 1}, {1, 2}, {2, 3}}));
  EXPECT_DOUBLE_EQ(pairs[1].distance, 1.9);
}

TEST(ConnectNeighbours, OnePointOrNoneHasNoPairs) {
  EXPECT_TRUE(ConnectNeighbours({}, 0.5).empty());
  EXPECT_TRUE(ConnectNeighbours({Eigen::Vector3d::Zero()}, 0.5).empty());
}

}  // namespace
}  // namespace gkplan
