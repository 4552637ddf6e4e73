// SPDX-License-Identifier: Apache-2.0
// BuildCandidates on hand-placed vertices, against edge sets and cuts worked
// out by hand.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>

#include "perception/candidates.h"

namespace gkplan::perception {
namespace {

Vertex At(const std::string& id, double x, double y, double z) {
  Vertex v;
  v.id = id;
  v.pose.translation() = Eigen::Vector3d(x, y, z);
  return v;
}

/// A 0.6 m × 0.8 m panel facing the camera 1 m ahead (plane z = 1, normal −z).
Rectangle Panel() {
  Rectangle r;
  r.center = Eigen::Vector3d(0, 0, 1);
  r.u = Eigen::Vector3d::UnitX();
  r.v = -Eigen::Vector3d::UnitY();
  r.normal = -Eigen::Vector3d::UnitZ();
  r.half_u = 0.3;
  r.half_v = 0.4;
  return r;
}

// Two markers on the panel (d1, d2), one on the frame 5 cm behind it (f1)
// and two more frame markers over a metre away (f2, f3). Within the 0.5 m
// radius: d1–d2 (0.283 m), d1–f1 (0.354 m), f2–f3 (0.3 m); d2–f1 is 0.587 m.
// The two groups are joined by their shortest link, f1–f2 (1.05 m; f1–f3 is
// 1.092 m, d1–f2 1.401 m): the minimum spanning tree's one long edge.
TEST(Candidates, FarVerticesJoinByTheirShortestLinkAndTheCutSeparatesThePanel) {
  const std::vector<Vertex> markers = {At("d1", 0.1, 0, 1), At("d2", -0.1, 0.2, 1), At("f1", 0.45, 0, 1.05),
                                       At("f2", 1.5, 0, 1.05), At("f3", 1.5, 0.3, 1.05)};
  const Rectangle panel = Panel();
  const std::vector<Axis> axes = ProposeAxes(panel, 0);
  const CandidateSet set = BuildCandidates(markers, {panel}, axes, Eigen::Vector3d(0, 0.1, 0.95));

  // The hinges along the four sides and the slide all cut d1–f1 alone:
  // five candidates, none a duplicate.
  ASSERT_EQ(set.candidates.size(), 5u);
  const std::set<std::pair<std::string, std::string>> expected = {
      {"d1", "d2"}, {"d1", "f1"}, {"f1", "f2"}, {"f2", "f3"}, {"d1", "grasp"}};
  for (const Mechanism& m : set.candidates) {
    std::set<std::pair<std::string, std::string>> got;
    for (const Edge& e : m.edges) {
      got.insert(e.from < e.to ? std::make_pair(e.from, e.to) : std::make_pair(e.to, e.from));
      const bool articulated = e.modes.front().joint.type != JointType::kRigid;
      EXPECT_EQ(articulated, e.from == "f1" && e.to == "d1") << m.name << " " << e.id << " " << e.from << "-" << e.to;
    }
    EXPECT_EQ(got, expected) << m.name;
  }
  ASSERT_EQ(set.vertices.size(), 6u);
  for (const Vertex& v : set.vertices) EXPECT_EQ(v.fixed, v.id[0] == 'f') << v.id;
}

TEST(Candidates, RepeatedMarkerIdIsRejected) {
  const std::vector<Vertex> markers = {At("tag1", 0, 0, 1), At("tag1", 0.1, 0, 1)};
  try {
    BuildCandidates(markers, {}, {}, Eigen::Vector3d(0, 0, 1));
    ADD_FAILURE() << "no InvalidArgument thrown";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "markers[1].id: \"tag1\" repeats or is reserved, expected unique ids other than \"grasp\"");
  }
}

}  // namespace
}  // namespace gkplan::perception
