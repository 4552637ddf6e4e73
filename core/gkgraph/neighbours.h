// SPDX-License-Identifier: Apache-2.0
// The vertex graph that perception builds and the bundled scenarios mirror
// (docs/design.md §7 step 2): every pair of vertices within a radius, plus a
// minimum spanning tree so that no vertex is left without a neighbour.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace gkplan {

struct NeighbourPair {
  int i = 0, j = 0;        ///< indices into the points, i < j
  double distance = 0.0;  ///< [m]
};

/// The pairs of `points` [m] closer than `radius` [m], together with the
/// edges of a minimum spanning tree of the complete graph weighted by
/// distance (Boost Graph's Kruskal), so the result is connected. Sorted by
/// (i, j), each pair once.
std::vector<NeighbourPair> ConnectNeighbours(const std::vector<Eigen::Vector3d>& points, double radius);

}  // namespace gkplan
