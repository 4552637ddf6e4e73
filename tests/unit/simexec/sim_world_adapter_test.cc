// SPDX-License-Identifier: Apache-2.0
// SimWorldAdapter and PerceiveProblem (robot_bridge/executive/sim_world.h) on
// the Bullet worlds of the bundled scenarios: what the detector reports, in
// W, against the truth; what it cannot see; the hand as the grasp vertex.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/gkgraph/types.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "robot_bridge/executive/sim_world.h"
#include "robot_bridge/reach/arm_reachability.h"
#include "robot_bridge/simworld/camera.h"

namespace gkplan::executive {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = M_PI / 180.0;

const VertexObservation* Find(const WorldObservation& z, const std::string& id) {
  for (const VertexObservation& v : z.vertices) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

int IndexOf(const WorldSpec& w, const std::string& id) {
  for (std::size_t k = 0; k < w.vertices.size(); ++k) {
    if (w.vertices[k].id == id) return static_cast<int>(k);
  }
  return -1;
}

TEST(SimWorldAdapterTest, SightingsAreTheDetectorsInWAndTheGraspVertexIsTheHand) {
  const WorldSpec w = MakeWorld(MakeScenario("drawer", 1));
  simworld::SimWorld world(w);
  SimWorldAdapter adapter(world, WorldVertexNames(w));
  const WorldObservation z = adapter.Observe();
  EXPECT_EQ(z.seq, 0u);
  EXPECT_EQ(adapter.frames(), 1u);
  EXPECT_TRUE(z.grasped);
  // Every vertex of the world is reported, seen or not.
  EXPECT_EQ(z.vertices.size(), w.vertices.size());
  int seen = 0;
  for (const VertexObservation& v : z.vertices) {
    if (!v.visible) continue;
    const Eigen::Isometry3d& truth = world.true_state()[static_cast<std::size_t>(IndexOf(w, v.id))];
    if (v.id == w.grasp_vertex) {
      // v7 carries a tag, but while held its pose is the hand's.
      EXPECT_TRUE(v.X_WV.isApprox(world.ee_state().X_WE, 1e-12));
      continue;
    }
    ++seen;
    EXPECT_LT((v.X_WV.translation() - truth.translation()).norm(), 0.01) << v.id;
    EXPECT_LT(Eigen::AngleAxisd(truth.linear().transpose() * v.X_WV.linear()).angle(), 3 * kDeg) << v.id;
  }
  EXPECT_GE(seen, 5);  // of the 7 other tags; the pulled-out drawer hides the bottom rail's
  EXPECT_TRUE(z.X_WE.isApprox(world.ee_state().X_WE, 1e-12));
}

TEST(SimWorldAdapterTest, MarkersOutOfViewAreNotVisibleButTheHeldGraspIs) {
  WorldSpec w = MakeWorld(MakeScenario("cabinet", 2));
  // The camera turned 90 degrees to the side: nothing of the cabinet in view.
  const Eigen::Vector3d eye = w.camera.X_WC.translation();
  w.camera.X_WC = simworld::LookAt(eye, eye + Eigen::Vector3d(0.0, 3.0, 0.0));
  simworld::SimWorld world(w);
  SimWorldAdapter adapter(world, WorldVertexNames(w));
  const WorldObservation z = adapter.Observe();
  for (const VertexObservation& v : z.vertices) EXPECT_EQ(v.visible, v.id == "grasp") << v.id;
}

TEST(SimWorldAdapterTest, AMarkerBehindAnotherBodyIsNotVisible) {
  WorldSpec w = MakeWorld(MakeScenario("cabinet", 2));
  simworld::SimWorld open_view(w);
  SimWorldAdapter plain(open_view, WorldVertexNames(w));
  const WorldObservation before = plain.Observe();
  const VertexObservation* tag0 = Find(before, "tag0");
  ASSERT_NE(tag0, nullptr);
  ASSERT_TRUE(tag0->visible);
  // A fixed 12 cm screen halfway between the camera and tag0.
  const Eigen::Vector3d p_tag = w.vertices[static_cast<std::size_t>(IndexOf(w, "tag0"))].pose.translation();
  SceneBox screen;
  screen.name = "screen";
  screen.X_WB.translation() = 0.5 * (p_tag + w.camera.X_WC.translation());
  screen.size = Eigen::Vector3d(0.01, 0.12, 0.12);
  w.boxes.push_back(screen);
  simworld::SimWorld screened(w);
  SimWorldAdapter adapter(screened, WorldVertexNames(w));
  const WorldObservation z = adapter.Observe();
  EXPECT_FALSE(Find(z, "tag0")->visible);
  int others = 0;
  for (const VertexObservation& v : z.vertices) others += v.visible && v.id != "tag0" && v.id != "grasp" ? 1 : 0;
  EXPECT_GE(others, 3);
}

TEST(SimWorldAdapterTest, ExecuteAnswersWithTheCommandsSeqAndTheObjectMoves) {
  const WorldSpec w = MakeWorld(MakeScenario("drawer", 1));
  simworld::SimWorld world(w);
  SimWorldAdapter adapter(world, WorldVertexNames(w));
  const WorldObservation z0 = adapter.Observe();
  EeCommand c;
  c.seq = 1;
  c.force = Eigen::Vector3d::UnitX();  // pull the drawer out
  const WorldObservation z1 = adapter.Execute(c);
  EXPECT_EQ(z1.seq, 1u);
  EXPECT_EQ(adapter.frames(), 2u);
  const VertexObservation* v8_0 = Find(z0, "v8");
  const VertexObservation* v8_1 = Find(z1, "v8");
  ASSERT_TRUE(v8_0 != nullptr && v8_1 != nullptr && v8_0->visible && v8_1->visible);
  EXPECT_NEAR(v8_1->X_WV.translation().x() - v8_0->X_WV.translation().x(), 0.05, 0.01);
  EXPECT_NEAR(Find(z1, "v7")->X_WV.translation().x() - Find(z0, "v7")->X_WV.translation().x(), 0.05, 0.01);
}

TEST(SimWorldAdapterTest, ACommandTheWorldRefusesIsAWorldErrorNamingIt) {
  const WorldSpec w = MakeWorld(MakeScenario("drawer", 1));
  simworld::SimWorld world(w);
  SimWorldAdapter adapter(world, WorldVertexNames(w));
  EeCommand c;
  c.seq = 4;
  c.force = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  try {
    adapter.Execute(c);
    FAIL() << "no WorldError";
  } catch (const WorldError& e) {
    EXPECT_THAT(e.what(), HasSubstr("the simulated world refused command 4: force: not finite"));
  }
}

TEST(SimWorldAdapterTest, BadOptionsAreNamed) {
  const WorldSpec w = MakeWorld(MakeScenario("drawer", 1));
  simworld::SimWorld world(w);
  SimWorldAdapterOptions o = WorldVertexNames(w);
  o.grasp_vertex.clear();
  try {
    SimWorldAdapter adapter(world, o);
    FAIL() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "grasp_vertex: empty (expected the problem's vertex id)");
  }
  o = WorldVertexNames(w);
  o.marker_vertices[3] = "";
  try {
    SimWorldAdapter adapter(world, o);
    FAIL() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "marker_vertices[3]: empty vertex id");
  }
}

TEST(PerceiveProblemTest, TheGraspIsWhereTheHandIsAndTheAdapterReportsItInThePerceivedFrame) {
  const WorldSpec w = MakeWorld(MakeScenario("cabinet", 3));
  simworld::SimWorld world(w);
  const PerceivedProblem p = PerceiveProblem(world);
  ASSERT_FALSE(p.problem.candidates.empty());
  EXPECT_NO_THROW(ValidateProblem(p.problem));
  EXPECT_EQ(p.problem.goal.vertex, "grasp");
  EXPECT_DOUBLE_EQ(p.problem.goal.displacement, w.goal.displacement);
  EXPECT_GE(p.markers, 5);
  const Vertex* grasp = nullptr;
  for (const Vertex& v : p.problem.vertices) {
    if (v.id == "grasp") grasp = &v;
  }
  ASSERT_NE(grasp, nullptr);
  const Eigen::Isometry3d& X_WE = world.ee_state().X_WE;
  EXPECT_LT((grasp->pose.translation() - X_WE.translation()).norm(), 1e-9);
  // Perception gives the grasp vertex the camera's orientation, not the
  // world's: X_EG carries the difference, so the hand reports the perceived frame.
  EXPECT_GT(Eigen::AngleAxisd(X_WE.linear().transpose() * grasp->pose.linear()).angle(), 10 * kDeg);
  SimWorldAdapter adapter(world, p.observe);
  const WorldObservation z = adapter.Observe();
  EXPECT_TRUE(Find(z, "grasp")->X_WV.isApprox(grasp->pose, 1e-9));
  EXPECT_TRUE(z.X_WE.isApprox(grasp->pose, 1e-9));
  // The arm's tool frame from the perceived grasp frame is the hand grasping
  // the world's vertex.
  EXPECT_TRUE((grasp->pose * HandInGraspFrame(p.observe)).isApprox(reach::HandPoseAtGrasp(X_WE), 1e-9));
  // The detections are perception's names.
  EXPECT_NE(Find(z, "tag3"), nullptr);
}

}  // namespace
}  // namespace gkplan::executive
