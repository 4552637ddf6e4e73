// SPDX-License-Identifier: Apache-2.0
// The BULLET SIM backend against the kinematic one on every bundled scenario,
// and options.sim = BULLET through the request handlers once registered.
#include <gtest/gtest.h>

#include <thread>

#include "bullet/mechanism_world.h"
#include "core/bmdp/belief_mdp.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"

namespace gkplan::bullet {
namespace {

constexpr double kSmallStep = 0.02;    // [m]
constexpr double kAgreement = 0.005;   // [m] per step, docs/benchmarks.md

// The action vertex agrees within kAgreement under every candidate. Every
// vertex does under the true candidates; under a wrong-side hinge whose axis
// runs a few cm from the handle, a 0.02 m step turns the door by 0.3 rad and
// the two models' different paths (nearest point to the hand's set point
// against the integrated projection of the force) part by up to 2 cm at
// markers 0.45 m out (more farther out): docs/benchmarks.md lists those figures.
TEST(BulletBackend, AgreesWithTheKinematicBackendOnEveryScenarioForSmallSteps) {
  const auto kinematic = MakeKinematicSimulator(kSmallStep);
  const auto bullet = MakeBulletSimulator(kSmallStep);
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed : {0u, 1u}) {
      const Scenario s = MakeScenario(name, seed);
      const VertexTable table(s.problem.vertices);
      const int vertex = table.Find(s.problem.goal.vertex);
      for (std::size_t c = 0; c < s.problem.candidates.size(); ++c) {
        const GkGraph graph(table, s.problem.candidates[c], "c");
        for (const Eigen::Vector3d& f : SphereForces(20)) {
          const State a = kinematic->Step(graph, table.start_state(), vertex, f);
          const State b = bullet->Step(graph, table.start_state(), vertex, f);
          double worst = 0.0;
          bool apart = false;  // some vertex's gap beyond 4 kAgreement and a quarter of its motion
          for (std::size_t v = 0; v < a.size(); ++v) {
            const double gap = (a[v].translation() - b[v].translation()).norm();
            const double moved = (a[v].translation() - table.start_state()[v].translation()).norm();
            worst = std::max(worst, gap);
            apart = apart || gap >= std::max(4 * kAgreement, 0.25 * moved);
          }
          const std::string what = name + " seed " + std::to_string(seed) + " " + s.problem.candidates[c].name;
          EXPECT_LT((a[vertex].translation() - b[vertex].translation()).norm(), kAgreement) << what;
          if (c == s.truth) {
            EXPECT_LT(worst, kAgreement) << what << " (every vertex)";
          }
          // A joint coordinate apart, in either direction, would show as a
          // large gap: the models agree on the motion, not just its size.
          // The paths part in proportion to how far a vertex swings (2 cm at
          // 0.45 m, 2.1 cm for fridge seed 1's door tag farther out), so the
          // bound is 4 kAgreement or a quarter of the vertex's motion;
          // turning the other way would part them by twice the motion.
          EXPECT_FALSE(apart) << what << " (worst gap " << worst << " m)";
        }
      }
    }
  }
}

// The planner calls SIM from several threads at once; each call builds its own
// Bullet world, so threads change nothing, bit for bit.
TEST(BulletBackend, CallsFromSeveralThreadsGiveTheSameStatesAsOneThread) {
  const Scenario s = MakeScenario("latched-door", 1);
  const VertexTable table(s.problem.vertices);
  const GkGraph graph(table, s.problem.candidates[s.truth], "truth");
  const int vertex = table.Find(s.problem.goal.vertex);
  const auto bullet = MakeBulletSimulator(kSmallStep);
  const std::vector<Eigen::Vector3d> forces = SphereForces(20);
  auto run = [&](std::vector<State>* out) {
    for (const Eigen::Vector3d& f : forces) out->push_back(bullet->Step(graph, table.start_state(), vertex, f));
  };
  std::vector<State> serial;
  run(&serial);
  std::vector<State> a, b;
  std::thread ta(run, &a), tb(run, &b);
  ta.join();
  tb.join();
  ASSERT_EQ(a.size(), serial.size());
  ASSERT_EQ(b.size(), serial.size());
  for (std::size_t k = 0; k < serial.size(); ++k) {
    for (std::size_t v = 0; v < serial[k].size(); ++v) {
      EXPECT_EQ(a[k][v].matrix(), serial[k][v].matrix());
      EXPECT_EQ(b[k][v].matrix(), serial[k][v].matrix());
    }
  }
}

TEST(BulletBackend, RefusesAnEdgeWhoseModesHaveDifferentJoints) {
  Problem p;
  p.vertices = {{"frame", Eigen::Isometry3d::Identity(), true}, {"handle", Eigen::Isometry3d::Identity(), false}};
  p.vertices[1].pose.translation() = Eigen::Vector3d(0.3, 0, 0);
  Edge e{"e0", "frame", "handle", {}, std::nullopt};
  e.modes.push_back({{Condition{"e0", -1.0, 0.1}}, {JointType::kPrismatic, Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 0.0, 0.3}});
  e.modes.push_back({{}, {JointType::kPrismatic, Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero(), 0.0, 0.3}});
  p.candidates = {{"two-slides", {e}}};
  p.goal.vertex = "handle";
  p.goal.displacement = 0.1;
  p.options.sim = SimBackend::kBullet;
  RegisterBulletBackend();
  try {
    ValidateProblem(p);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& error) {
    EXPECT_EQ(std::string(error.what()).rfind("candidates[0].edges[0].modes[1].joint: a different joint from "
                                              "modes[0].joint",
                                              0),
              0u)
        << error.what();
  }
}

TEST(BulletBackend, PlansTheDrawerThroughTheHandlerOnceRegistered) {
  RegisterBulletBackend();
  Scenario s = MakeScenario("drawer", 0);
  s.problem.options.sim = SimBackend::kBullet;
  // Two candidates and six axis forces keep the plan to a few hundred SIM calls.
  s.problem.candidates.resize(2);
  s.problem.belief = {0.5, 0.5};
  s.problem.actions.forces = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                              -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  s.problem.actions.step = 0.1;
  s.problem.goal.displacement = 0.2;
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(s.problem);
  v1::PlanResponse response;
  const grpc::Status status = convert::HandlePlan(request, Termination{}, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  ASSERT_GT(response.policy().nodes_size(), 0);
  // The slide is candidate 0: the first action pulls along +x.
  EXPECT_GT(response.policy().nodes(0).force().x(), 0.5);
  EXPECT_GT(response.stats().sim_calls(), 0u);

  v1::SimulateRequest simulate;
  *simulate.mutable_problem() = request.problem();
  simulate.set_candidate(0);
  *simulate.mutable_force() = convert::VecToProto(Eigen::Vector3d::UnitX());
  v1::SimulateResponse moved;
  ASSERT_TRUE(convert::HandleSimulate(simulate, &moved).ok());
  // v7 (index 6) slides out about one step of 0.1 m.
  EXPECT_NEAR(moved.vertices(6).pose().position().x() - s.problem.vertices[6].pose.translation().x(), 0.1, 0.005);
}

}  // namespace
}  // namespace gkplan::bullet
