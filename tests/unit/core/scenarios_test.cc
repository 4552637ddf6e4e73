// SPDX-License-Identifier: Apache-2.0
#include "core/scenarios/scenarios.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"

namespace gkplan {
namespace {

constexpr double kTol = 1e-9;  // [m] geometric tolerance of the checks below

TEST(ScenariosTest, NamesListTheSixBundledObjectsInOrder) {
  EXPECT_EQ(ScenarioNames(), (std::vector<std::string>{"drawer", "cabinet", "latched-door", "fridge",
                                                        "locked-cabinet", "maybe-locked-cabinet"}));
}

TEST(ScenariosTest, EveryScenarioValidates) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      EXPECT_EQ(s.name, name);
      EXPECT_FALSE(s.description.empty()) << name;
      EXPECT_NO_THROW(ValidateProblem(s.problem)) << name << " seed " << seed;
    }
  }
}

TEST(ScenariosTest, EveryCandidateHangsTheActionVertexOnAtMostTwoJoints) {
  // Far inside the limit of eight (kMaxChainJoints), also by the bound a
  // state-dependent candidate gets; a locked candidate hangs it on none.
  int most = 0;
  for (const std::string& name : ScenarioNames()) {
    const Scenario s = MakeScenario(name, 3);
    const VertexTable vertices(s.problem.vertices);
    const std::string& id = s.problem.actions.vertex.empty() ? s.problem.goal.vertex : s.problem.actions.vertex;
    for (std::size_t k = 0; k < s.problem.candidates.size(); ++k) {
      const GkGraph graph(vertices, s.problem.candidates[k], "candidates[" + std::to_string(k) + "]");
      const int length = graph.CalcMaxChainLength(vertices.Find(id));
      EXPECT_LE(length, 2) << name << " candidate " << k;
      most = std::max(most, length);
    }
  }
  EXPECT_EQ(most, 2);  // some candidate hangs it on two
}

TEST(ScenariosTest, TheSameSeedGivesTheSameScenario) {
  for (const std::string& name : ScenarioNames()) {
    const Scenario a = MakeScenario(name, 42);
    const Scenario b = MakeScenario(name, 42);
    EXPECT_EQ(a.truth, b.truth) << name;
    ASSERT_EQ(a.problem.vertices.size(), b.problem.vertices.size()) << name;
    for (std::size_t k = 0; k < a.problem.vertices.size(); ++k) {
      EXPECT_EQ(a.problem.vertices[k].id, b.problem.vertices[k].id);
      EXPECT_TRUE(a.problem.vertices[k].pose.matrix() == b.problem.vertices[k].pose.matrix()) << name;
    }
    ASSERT_EQ(a.problem.candidates.size(), b.problem.candidates.size()) << name;
    for (std::size_t i = 0; i < a.problem.candidates.size(); ++i) {
      const Mechanism& ma = a.problem.candidates[i];
      const Mechanism& mb = b.problem.candidates[i];
      EXPECT_EQ(ma.name, mb.name);
      ASSERT_EQ(ma.edges.size(), mb.edges.size());
      for (std::size_t e = 0; e < ma.edges.size(); ++e) {
        EXPECT_EQ(ma.edges[e].id, mb.edges[e].id);
        ASSERT_EQ(ma.edges[e].modes.size(), mb.edges[e].modes.size());
        for (std::size_t m = 0; m < ma.edges[e].modes.size(); ++m) {
          EXPECT_TRUE(ma.edges[e].modes[m].joint.axis == mb.edges[e].modes[m].joint.axis);
          EXPECT_TRUE(ma.edges[e].modes[m].joint.point == mb.edges[e].modes[m].joint.point);
        }
      }
    }
    ASSERT_EQ(a.markers.size(), b.markers.size());
    for (std::size_t k = 0; k < a.markers.size(); ++k) EXPECT_EQ(a.markers[k].size, b.markers[k].size);
  }
}

TEST(ScenariosTest, DifferentSeedsMoveTheMarkers) {
  for (const std::string& name : ScenarioNames()) {
    const Scenario a = MakeScenario(name, 1);
    const Scenario b = MakeScenario(name, 2);
    ASSERT_EQ(a.markers.size(), b.markers.size()) << name;
    int moved = 0;
    for (const SceneMarker& m : a.markers) {
      const int ia = VertexTable(a.problem.vertices).Find(m.vertex);
      const int ib = VertexTable(b.problem.vertices).Find(m.vertex);
      ASSERT_GE(ia, 0);
      ASSERT_GE(ib, 0);
      const Eigen::Vector3d pa = a.problem.vertices[ia].pose.translation();
      const Eigen::Vector3d pb = b.problem.vertices[ib].pose.translation();
      if ((pa - pb).norm() > 1e-3) ++moved;
    }
    EXPECT_GE(moved, static_cast<int>(a.markers.size()) / 2) << name;
  }
}

TEST(ScenariosTest, TruthIndexesACandidateAndTheBeliefIsUniform) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 10; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      const std::size_t n = s.problem.candidates.size();
      ASSERT_GE(n, 2u) << name;
      EXPECT_LT(s.truth, n) << name;
      ASSERT_EQ(s.problem.belief.size(), n);
      for (double b : s.problem.belief) EXPECT_DOUBLE_EQ(b, 1.0 / static_cast<double>(n));
    }
  }
}

TEST(ScenariosTest, CabinetSeedsPickBothHingeSides) {
  std::set<std::string> sides;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const Scenario s = MakeScenario("cabinet", seed);
    sides.insert(s.problem.candidates[s.truth].name);
  }
  EXPECT_EQ(sides, (std::set<std::string>{"hinge-left", "hinge-right"}));
}

TEST(ScenariosTest, GoalAndActionsAreAtTheGraspVertex) {
  for (const std::string& name : ScenarioNames()) {
    const Scenario s = MakeScenario(name, 3);
    const std::string grasp = name == "drawer" ? "v7" : "grasp";
    EXPECT_EQ(s.problem.goal.vertex, grasp) << name;
    EXPECT_EQ(s.problem.goal.kind, Goal::Kind::kDisplacement);
    const double goal = name == "fridge" ? 0.4 : 0.3;  // [m]
    EXPECT_DOUBLE_EQ(s.problem.goal.displacement, goal) << name;
    EXPECT_EQ(s.problem.actions.vertex, grasp);
    EXPECT_EQ(s.problem.actions.sphere_samples, 20u);
    EXPECT_TRUE(s.problem.actions.forces.empty());
    EXPECT_DOUBLE_EQ(s.problem.actions.step, 0.05);
  }
}

TEST(ScenariosTest, MarkerVerticesAreNamedAfterTheirTags) {
  for (const std::string& name : ScenarioNames()) {
    const Scenario s = MakeScenario(name, 4);
    const std::string prefix = name == "drawer" ? "v" : "tag";
    std::set<int> ids;
    for (const SceneMarker& m : s.markers) {
      EXPECT_EQ(m.vertex, prefix + std::to_string(m.tag_id)) << name;
      EXPECT_GE(m.size, 0.05);
      EXPECT_LE(m.size, 0.08);
      EXPECT_TRUE(ids.insert(m.tag_id).second) << name << ": duplicate tag " << m.tag_id;
    }
    EXPECT_EQ(s.markers.size() + (name == "drawer" ? 0 : 1), s.problem.vertices.size()) << name;
  }
}

// A marker lies on a face of a box when its centre is on the face plane, its
// square lies inside the face, and its +z is the face's outward normal. A
// marker on a fixed vertex must sit on a fixed box, a moving one on a box
// that moves.
bool OnAFace(const SceneMarker& m, const Vertex& v, const SceneBox& box) {
  if (v.fixed != box.attached_to.empty()) return false;
  const Eigen::Vector3d p_B = box.X_WB.inverse() * v.pose.translation();
  const Eigen::Vector3d z_B = box.X_WB.linear().transpose() * v.pose.linear().col(2);
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      if (std::abs(p_B[axis] - sign * box.size[axis] / 2) > kTol) continue;
      if ((z_B - sign * Eigen::Vector3d::Unit(axis)).norm() > 1e-9) continue;
      bool inside = true;
      for (int other = 0; other < 3; ++other) {
        if (other != axis) inside = inside && std::abs(p_B[other]) + m.size / 2 <= box.size[other] / 2 + kTol;
      }
      if (inside) return true;
    }
  }
  return false;
}

TEST(ScenariosTest, MarkersLieOnTheirBoxFaces) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      const VertexTable table(s.problem.vertices);
      for (const SceneMarker& m : s.markers) {
        const int k = table.Find(m.vertex);
        ASSERT_GE(k, 0) << m.vertex;
        bool found = false;
        for (const SceneBox& box : s.boxes) found = found || OnAFace(m, s.problem.vertices[k], box);
        EXPECT_TRUE(found) << name << " seed " << seed << ": " << m.vertex << " is on no box face";
      }
    }
  }
}

TEST(ScenariosTest, MarkersOnTheSameFaceDoNotOverlap) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      const VertexTable table(s.problem.vertices);
      for (std::size_t a = 0; a < s.markers.size(); ++a) {
        for (std::size_t b = a + 1; b < s.markers.size(); ++b) {
          const Eigen::Vector3d pa = s.problem.vertices[table.Find(s.markers[a].vertex)].pose.translation();
          const Eigen::Vector3d pb = s.problem.vertices[table.Find(s.markers[b].vertex)].pose.translation();
          if (std::abs(pa.x() - pb.x()) > kTol) continue;  // different faces
          const double half = (s.markers[a].size + s.markers[b].size) / 2;
          EXPECT_TRUE(std::abs(pa.y() - pb.y()) >= half || std::abs(pa.z() - pb.z()) >= half)
              << name << " seed " << seed << ": " << s.markers[a].vertex << " overlaps " << s.markers[b].vertex;
        }
      }
    }
  }
}

// Every tag keeps its quiet zone: the camera draws a white border of one cell
// (size / 8, the black square being 8 cells of tag36h11) around each black
// square, and two tags on the same face lie at least their two borders apart
// (square to square, along y or z), so no two white borders touch or overlap
// and the detector can find both (cabinet seed 5 had two whose borders did).
TEST(ScenariosTest, TagsOnTheSameFaceKeepTheirWhiteBordersApart) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 100; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      const VertexTable table(s.problem.vertices);
      for (std::size_t a = 0; a < s.markers.size(); ++a) {
        for (std::size_t b = a + 1; b < s.markers.size(); ++b) {
          const Eigen::Vector3d pa = s.problem.vertices[table.Find(s.markers[a].vertex)].pose.translation();
          const Eigen::Vector3d pb = s.problem.vertices[table.Find(s.markers[b].vertex)].pose.translation();
          if (std::abs(pa.x() - pb.x()) > kTol) continue;  // different faces
          const double sa = s.markers[a].size, sb = s.markers[b].size;
          const double gap = std::max(std::abs(pa.y() - pb.y()), std::abs(pa.z() - pb.z())) - (sa + sb) / 2;
          EXPECT_GT(gap, (sa + sb) / 8) << name << " seed " << seed << ": " << s.markers[a].vertex << " and "
                                        << s.markers[b].vertex << " are " << gap << " m apart";
        }
      }
    }
  }
}

TEST(ScenariosTest, DrawerIsTheGraphOfFigureTwo) {
  const Scenario s = MakeScenario("drawer", 0);
  ASSERT_EQ(s.problem.vertices.size(), 8u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(s.problem.vertices[k].id, "v" + std::to_string(k + 1));
    EXPECT_EQ(s.problem.vertices[k].fixed, k < 6);
  }
  const Mechanism& truth = s.problem.candidates[s.truth];
  EXPECT_EQ(truth.name, "slide");
  ASSERT_EQ(truth.edges.size(), 10u);
  const VertexTable table(s.problem.vertices);
  int prismatic = 0;
  for (const Edge& e : truth.edges) {
    ASSERT_EQ(e.modes.size(), 1u);
    const Joint& j = e.modes[0].joint;
    if (j.type == JointType::kRigid) continue;
    ++prismatic;
    EXPECT_EQ(j.type, JointType::kPrismatic);
    EXPECT_TRUE((e.from == "v4" && e.to == "v7") || (e.from == "v5" && e.to == "v8")) << e.id;
    const Eigen::Vector3d axis_W = s.problem.vertices[table.Find(e.from)].pose.linear() * j.axis;
    EXPECT_NEAR((axis_W - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(j.lower, -0.1);
    EXPECT_DOUBLE_EQ(j.upper, 0.4);
  }
  EXPECT_EQ(prismatic, 2);
}

TEST(ScenariosTest, PushingThePartOpenDrawerMovesItInOneStep) {
  const Scenario s = MakeScenario("drawer", 0);
  const State x = Simulate(s.problem, s.truth, -Eigen::Vector3d::UnitX());
  const Eigen::Vector3d moved = x[6].translation() - s.problem.vertices[6].pose.translation();
  EXPECT_NEAR((moved + 0.05 * Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-6);
}

TEST(ScenariosTest, HingeAxesOpenTowardTheRobot) {
  // A small opening under every hinge candidate moves the panel's markers
  // toward +x, never into the carcass.
  const Scenario s = MakeScenario("cabinet", 0);
  for (std::uint32_t i = 0; i < s.problem.candidates.size(); ++i) {
    const State x = Simulate(s.problem, i, Eigen::Vector3d::UnitX());
    const Eigen::Vector3d moved = x.back().translation() - s.problem.vertices.back().pose.translation();
    EXPECT_GT(moved.x(), 0.01) << s.problem.candidates[i].name;
  }
}

TEST(ScenariosTest, ParallelFrameDoorEdgesShareOneWorldAxis) {
  // Except in the locked cabinet's deliberately disagreeing candidates, every
  // articulated edge of a mode index carries the same world axis and line.
  for (const std::string& name : ScenarioNames()) {
    if (name == "locked-cabinet") continue;
    const Scenario s = MakeScenario(name, 5);
    const VertexTable table(s.problem.vertices);
    for (const Mechanism& m : s.problem.candidates) {
      const Edge* first = nullptr;
      for (const Edge& e : m.edges) {
        if (e.id == "handle" || e.modes.back().joint.type == JointType::kRigid) continue;
        if (first == nullptr) {
          first = &e;
          continue;
        }
        const Eigen::Isometry3d& X_W1 = s.problem.vertices[table.Find(first->from)].pose;
        const Eigen::Isometry3d& X_W2 = s.problem.vertices[table.Find(e.from)].pose;
        const Joint& j1 = first->modes.back().joint;
        const Joint& j2 = e.modes.back().joint;
        ASSERT_EQ(j1.type, j2.type);
        const Eigen::Vector3d a1 = X_W1.linear() * j1.axis;
        EXPECT_LT((a1 - X_W2.linear() * j2.axis).norm(), 1e-12) << name << " " << m.name << " " << e.id;
        if (j1.type == JointType::kRevolute) {
          EXPECT_LT(((X_W2 * j2.point) - (X_W1 * j1.point)).cross(a1).norm(), 1e-12) << name << " " << m.name;
        }
      }
    }
  }
}

TEST(ScenariosTest, EveryEdgeFixesItsReferencePose) {
  // Explicit references keep joint coordinates, limits and the latch absolute
  // when a problem is rebuilt from a later snapshot.
  for (const std::string& name : ScenarioNames()) {
    const Scenario s = MakeScenario(name, 6);
    const VertexTable table(s.problem.vertices);
    for (const Mechanism& m : s.problem.candidates) {
      for (const Edge& e : m.edges) {
        ASSERT_TRUE(e.reference.has_value()) << name << " " << e.id;
        const Eigen::Isometry3d X_ij = s.problem.vertices[table.Find(e.from)].pose.inverse() *
                                       s.problem.vertices[table.Find(e.to)].pose;
        EXPECT_TRUE(e.reference->isApprox(X_ij, 1e-12)) << name << " " << e.id;
      }
    }
  }
}

TEST(ScenariosTest, UnknownNameThrowsListingTheKnownOnes) {
  try {
    MakeScenario("wardrobe", 0);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(),
                 "name: unknown scenario 'wardrobe' (known: drawer, cabinet, latched-door, fridge, locked-cabinet, "
                 "maybe-locked-cabinet)");
  }
}

}  // namespace
}  // namespace gkplan
