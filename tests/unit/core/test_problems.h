// SPDX-License-Identifier: Apache-2.0
// Small hand-built problems shared by the core tests.
#pragma once

#include <random>
#include <string>

#include "core/problem.h"

namespace gkplan::testing {

inline Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

/// A direction drawn uniformly on the unit sphere.
inline Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

inline Edge RigidEdge(const std::string& id, const std::string& from, const std::string& to) {
  Edge e;
  e.id = id;
  e.from = from;
  e.to = to;
  e.modes.push_back(EdgeMode{{}, Joint{}});
  return e;
}

inline Edge JointEdge(const std::string& id, const std::string& from, const std::string& to, JointType type,
                      const Eigen::Vector3d& axis, const Eigen::Vector3d& point, double lower, double upper) {
  Edge e;
  e.id = id;
  e.from = from;
  e.to = to;
  Joint j;
  j.type = type;
  j.axis = axis;
  j.point = point;
  j.lower = lower;
  j.upper = upper;
  e.modes.push_back(EdgeMode{{}, j});
  return e;
}

/// A fixed vertex "w" and a drawer vertex "d" 0.2 m in front of it, joined by
/// a prismatic edge along +x with limits [lower, upper] [m].
inline Problem SlideProblem(double lower, double upper) {
  Problem p;
  p.vertices.push_back(Vertex{"w", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"d", At(0.2, 0, 0), false});
  Mechanism m;
  m.name = "slide-x";
  m.edges.push_back(JointEdge("e", "w", "d", JointType::kPrismatic, Eigen::Vector3d::UnitX(),
                              Eigen::Vector3d::Zero(), lower, upper));
  p.candidates.push_back(m);
  p.goal.vertex = "d";
  p.goal.displacement = 0.2;
  return p;
}

/// A serial chain w → v1 → … → vn of `n` revolute joints about z, each 0.05 m
/// beyond the last along x and turning [0, 0.5] rad; the last vertex is
/// grasped and must move `goal` [m]. Each joint's axis passes through
/// `point_x` [m] along x in its parent vertex's frame.
inline Problem LongChainProblem(int n, double goal, double point_x) {
  Problem p;
  p.vertices.push_back(Vertex{"w", At(0, 0, 0), true});
  Mechanism m;
  m.name = "chain";
  for (int i = 1; i <= n; ++i) {
    p.vertices.push_back(Vertex{"v" + std::to_string(i), At(0.05 * i, 0, 0), false});
    const std::string from = i == 1 ? "w" : "v" + std::to_string(i - 1);
    m.edges.push_back(JointEdge("e" + std::to_string(i), from, "v" + std::to_string(i), JointType::kRevolute,
                                Eigen::Vector3d::UnitZ(), Eigen::Vector3d(point_x, 0, 0), 0.0, 0.5));
  }
  p.candidates.push_back(m);
  p.goal.vertex = "v" + std::to_string(n);
  p.goal.displacement = goal;
  p.actions.vertex = p.goal.vertex;
  p.actions.step = 0.05;
  p.options.max_expansions = 50;
  return p;
}

}  // namespace gkplan::testing
