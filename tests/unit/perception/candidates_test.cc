// SPDX-License-Identifier: Apache-2.0
// BuildCandidates on hand-placed vertices, against edge sets and cuts worked
// out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <utility>

#include "core/gkgraph/gkgraph.h"
#include "core/sim/simulator.h"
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

// A door 1.2 m tall with a marker near its top (d1) and one near its foot
// (d2), 0.8 m apart, each within the radius of a frame marker beside it (f1,
// f2: 0.367 m) 5 cm behind the door; f1–f2 (0.6 m) is shorter than d1–d2,
// so the graph's spanning tree joins the two halves through the frame and
// no graph edge joins d1 and d2. The door is still one body: each candidate
// links them rigidly, and the SIM moves both with the grasp.
TEST(Candidates, MarkersOfOneDoorFartherApartThanTheRadiusAreOneBody) {
  const std::vector<Vertex> markers = {At("d1", 0, 0.4, 1), At("d2", 0, -0.4, 1), At("f1", 0.35, 0.3, 1.05),
                                       At("f2", 0.35, -0.3, 1.05)};
  Rectangle door = Panel();
  door.half_v = 0.6;
  const CandidateSet set = BuildCandidates(markers, {door}, ProposeAxes(door, 0), Eigen::Vector3d(-0.2, 0.35, 0.95));
  ASSERT_EQ(set.candidates.size(), 5u);
  for (const Mechanism& m : set.candidates) {
    int links = 0;
    std::set<std::string> ids;
    for (const Edge& e : m.edges) {
      EXPECT_TRUE(ids.insert(e.id).second) << m.name << ": edge id " << e.id << " repeats";
      const bool rigid = e.modes.front().joint.type == JointType::kRigid;
      if ((e.from == "d1" && e.to == "d2") || (e.from == "d2" && e.to == "d1")) {
        EXPECT_TRUE(rigid) << m.name;
        ++links;
      }
    }
    EXPECT_EQ(links, 1) << m.name << ": the door's two markers are linked once";
    EXPECT_EQ(m.edges.back().id, "e-grasp") << m.name;
  }
  for (const Vertex& v : set.vertices) EXPECT_EQ(v.fixed, v.id[0] == 'f') << v.id;

  // The hinge along the door's side x = +0.3 (a hinge-right door seen from
  // the camera): a push that opens it moves d2 with d1 and the grasp.
  const Mechanism* hinge = nullptr;
  for (const Mechanism& m : set.candidates) {
    for (const Edge& e : m.edges) {
      if (e.modes.front().joint.type != JointType::kRevolute) continue;
      const Eigen::Isometry3d& X_CF = set.vertices[e.from == "f1" ? 2 : 3].pose;
      const Eigen::Vector3d axis = X_CF.linear() * e.modes.front().joint.axis;
      const Eigen::Vector3d point = X_CF * e.modes.front().joint.point;
      if (std::abs(axis.y()) > 0.99 && std::abs(point.x() - 0.3) < 1e-6) hinge = &m;
    }
  }
  ASSERT_NE(hinge, nullptr);
  const VertexTable table(set.vertices);
  const GkGraph graph(table, *hinge, "hinge");
  const std::unique_ptr<Simulator> sim = MakeSimulator(SimBackend::kKinematic, {0.05});
  const State x = table.start_state();
  const State y = sim->Step(graph, x, table.Find("grasp"), Eigen::Vector3d(0, 0, -1));
  const double grasp_moved = (y[table.Find("grasp")].translation() - x[table.Find("grasp")].translation()).norm();
  ASSERT_GT(grasp_moved, 0.01);
  for (const char* id : {"d1", "d2"}) {
    const int k = table.Find(id);
    // On the same rigid door: each turns about the hinge by the same angle.
    const double r = std::abs(x[k].translation().x() - 0.3);
    const double rg = std::abs(x[table.Find("grasp")].translation().x() - 0.3);
    EXPECT_GT((y[k].translation() - x[k].translation()).norm(), 0.5 * grasp_moved * r / rg) << id;
  }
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
