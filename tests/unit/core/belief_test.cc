// SPDX-License-Identifier: Apache-2.0
// UpdateBelief (paper Eq. 4, docs/design.md §6).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "checked_plan.h"
#include "test_problems.h"
#include "tests/unit/error_of.h"

namespace gkplan {
namespace {

using testing::ErrorOf;

constexpr double kNoise = 0.003;        // [m] position noise of the simulated camera
constexpr double kPositionSigma = 0.01;  // [m] the API default
constexpr double kOrientationSigma = 0.05;  // [rad] the API default
constexpr std::uint64_t kPlanExpansions = 5000;  // belief states per plan

std::vector<Observation> ObserveAll(const Problem& p, const State& x) {
  std::vector<Observation> z;
  for (std::size_t k = 0; k < x.size(); ++k) z.push_back({p.vertices[k].id, x[k]});
  return z;
}

std::vector<Observation> ObserveWithNoise(const Problem& p, const State& x, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, kNoise);
  std::vector<Observation> z = ObserveAll(p, x);
  for (Observation& o : z) o.pose.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  return z;
}

/// The outcome of `node` whose predicted state is nearest to the observation
/// `z` (sum of squared position errors), as the bridge matches them.
std::uint32_t NearestOutcome(const Policy& policy, const PolicyNode& node, const std::vector<Observation>& z) {
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t pick = node.outcomes.front().node;
  for (const Outcome& o : node.outcomes) {
    const State& x = policy.nodes.at(o.node).vertices;
    double error = 0.0;
    for (std::size_t k = 0; k < z.size(); ++k) error += (x[k].translation() - z[k].pose.translation()).squaredNorm();
    if (error < best) {
      best = error;
      pick = o.node;
    }
  }
  return pick;
}

// Sense-plan-act as the bridge runs it (Algorithm 3): take the policy's action
// on the true mechanism, observe with noise, update the belief, move the
// problem's movable vertices to what was observed, follow the predicted outcome nearest to the
// observation, and replan only where the policy ends.
void ExpectTruthIdentified(const std::string& name, std::uint64_t seed) {
  const Scenario s = MakeScenario(name, seed);
  Problem p = s.problem;
  std::mt19937_64 rng(1234);
  double truth_belief = p.belief[s.truth];
  PlanResult plan;
  std::uint32_t node = 0;
  for (int step = 0; step < 4 && truth_belief <= 0.95; ++step) {
    if (plan.policy.nodes.empty() || plan.policy.nodes.at(node).action < 0) {
      // Only the first actions matter here, and a capped search's best
      // partial policy has them; the cap keeps the test quick when proving a
      // branch hopeless takes the planner long.
      plan = testing::PlanChecked(p, Termination().WithMaxExpansions(kPlanExpansions));
      node = 0;
    }
    const PolicyNode& at = plan.policy.nodes.at(node);
    ASSERT_GE(at.action, 0) << name << ": no action at step " << step;
    ASSERT_FALSE(at.outcomes.empty()) << name;
    const Eigen::Vector3d force = ActionForce(p, static_cast<std::uint32_t>(at.action));
    const State truth_next = Simulate(p, s.truth, force);
    const std::vector<Observation> z = ObserveWithNoise(p, truth_next, rng);
    const BeliefUpdate u = UpdateBelief(p, force, z, kPositionSigma, kOrientationSigma);
    ASSERT_TRUE(u.explained) << name << ": worst vertex " << u.worst_vertex;
    p.belief = u.belief;
    // Fixed vertices are attached to the world and stay where they were first
    // seen. Re-anchoring them to every noisy sighting would also shift the
    // hinge axes, which live in their frames, and parallel hinge edges whose
    // lines drift apart by more than the GK-Graph's 1 mm agreement tolerance
    // lock the door (kAxisDistanceTolerance in core/gkgraph/gkgraph.cc).
    for (std::size_t k = 0; k < z.size(); ++k) {
      if (!p.vertices[k].fixed) p.vertices[k].pose = z[k].pose;
    }
    truth_belief = u.belief[s.truth];
    node = NearestOutcome(plan.policy, at, z);
  }
  EXPECT_GT(truth_belief, 0.95) << name << " seed " << seed;
}

TEST(BeliefTest, DrawerMechanismIsIdentifiedWithinFourActions) { ExpectTruthIdentified("drawer", 0); }
TEST(BeliefTest, CabinetHingeIsIdentifiedWithinFourActions) {
  ExpectTruthIdentified("cabinet", 0);
  ExpectTruthIdentified("cabinet", 1);
}
TEST(BeliefTest, LatchedDoorHingeIsIdentifiedWithinFourActions) {
  // Seed 3 has the hinge on the right; the first push tells the candidates
  // nothing, so the belief must come from the later, noisier states.
  ExpectTruthIdentified("latched-door", 1);
  ExpectTruthIdentified("latched-door", 3);
}
TEST(BeliefTest, FridgeHingeIsIdentifiedWithinFourActions) { ExpectTruthIdentified("fridge", 0); }
TEST(BeliefTest, MaybeLockedCabinetMechanismIsIdentifiedWithinFourActions) {
  // The first seed whose truth moves (the locked truth is dead_end_test's).
  std::uint64_t seed = 0;
  while (MakeScenario("maybe-locked-cabinet", seed).truth == 5) ++seed;
  ExpectTruthIdentified("maybe-locked-cabinet", seed);
}

TEST(BeliefTest, AnExactObservationOfTheTruthFavoursTheTruth) {
  const Scenario s = MakeScenario("drawer", 0);
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();
  const BeliefUpdate u = UpdateBelief(s.problem, pull, ObserveAll(s.problem, Simulate(s.problem, s.truth, pull)));
  EXPECT_TRUE(u.explained);
  EXPECT_DOUBLE_EQ(u.log_likelihood[s.truth], 0.0);
  for (std::size_t i = 0; i < u.belief.size(); ++i) {
    if (i != s.truth) {
      EXPECT_LT(u.belief[i], u.belief[s.truth]);
    }
  }
  double sum = 0.0;
  for (double b : u.belief) sum += b;
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

TEST(BeliefTest, LogLikelihoodsAndPosteriorMatchEquationFourByHand) {
  // A fixed "w" at the origin and a handle "d" at (0.2, 0, 0) that slides
  // along x, slides along y or is rigid, prior (0.5, 0.3, 0.2). The force
  // (1, 0.5, 0) with a 0.05 m step predicts d at
  //   slide-x (0.25, 0, 0), slide-y (0.2, 0.025, 0), rigid (0.2, 0, 0),
  // all unrotated. d is seen at (0.24, 0.005, 0) turned 0.01 rad about z, w
  // where it was. With σp = 0.01 m, σo = 0.05 rad, update.cc's
  //   log L = -1/2 Σ_vertices (|Δp|² / σp² + angle² / σo²)
  // (no normalising constant) gives, w contributing 0 and the angle term
  // (0.01 / 0.05)² = 0.04 to every candidate:
  //   slide-x  Δp = (-0.01, 0.005): (1e-4 + 2.5e-5) / 1e-4 = 1.25;  log L = -(1.25 + 0.04) / 2 = -0.645
  //   slide-y  Δp = (0.04, -0.02):  (1.6e-3 + 4e-4) / 1e-4 = 20;    log L = -(20 + 0.04) / 2 = -10.02
  //   rigid    Δp = (0.04, 0.005):  (1.6e-3 + 2.5e-5) / 1e-4 = 16.25; log L = -(16.25 + 0.04) / 2 = -8.145
  // Posterior b_i = prior_i e^{log L_i} / Σ_j prior_j e^{log L_j}:
  //   0.5 e^-0.645 = 0.262331271053296, 0.3 e^-10.02 = 1.33502852764223e-05,
  //   0.2 e^-8.145 = 5.80365303282373e-05, sum 0.262402657868901, so
  //   b = (0.999727949342493, 5.08770962338811e-05, 2.21173561272511e-04).
  Problem p = testing::SlideProblem(0, 0.5);
  Mechanism slide_y = p.candidates[0];
  slide_y.name = "slide-y";
  slide_y.edges[0].modes[0].joint.axis = Eigen::Vector3d::UnitY();
  Mechanism rigid;
  rigid.name = "rigid";
  rigid.edges.push_back(testing::RigidEdge("e", "w", "d"));
  p.candidates.push_back(slide_y);
  p.candidates.push_back(rigid);
  p.belief = {0.5, 0.3, 0.2};
  p.actions.step = 0.05;
  Eigen::Isometry3d seen = Eigen::Isometry3d::Identity();
  seen.linear() = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  seen.translation() = Eigen::Vector3d(0.24, 0.005, 0.0);
  const std::vector<Observation> z{{"w", p.vertices[0].pose}, {"d", seen}};

  const BeliefUpdate u = UpdateBelief(p, Eigen::Vector3d(1, 0.5, 0), z, 0.01, 0.05);
  ASSERT_EQ(u.log_likelihood.size(), 3u);
  EXPECT_NEAR(u.log_likelihood[0], -0.645, 1e-12);
  EXPECT_NEAR(u.log_likelihood[1], -10.02, 1e-12);
  EXPECT_NEAR(u.log_likelihood[2], -8.145, 1e-12);
  ASSERT_EQ(u.belief.size(), 3u);
  EXPECT_NEAR(u.belief[0], 0.999727949342493, 1e-12);
  EXPECT_NEAR(u.belief[1], 5.08770962338811e-05, 1e-12);
  EXPECT_NEAR(u.belief[2], 2.21173561272511e-04, 1e-12);
  EXPECT_TRUE(u.explained);
  EXPECT_EQ(u.worst_vertex, "d");
}

TEST(BeliefTest, OnlyTheObservedVerticesCount) {
  // The fixed vertices are where every candidate predicts them: seeing only
  // them says nothing about the mechanism.
  const Scenario s = MakeScenario("cabinet", 0);
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();
  std::vector<Observation> z;
  for (const Vertex& v : s.problem.vertices) {
    if (v.fixed) z.push_back({v.id, v.pose});
  }
  ASSERT_FALSE(z.empty());
  const BeliefUpdate u = UpdateBelief(s.problem, pull, z);
  EXPECT_TRUE(u.explained);
  for (std::size_t i = 0; i < u.belief.size(); ++i) EXPECT_NEAR(u.belief[i], s.problem.belief[i], 1e-12);
}

TEST(BeliefTest, ZeroPriorCandidatesStayAtZero) {
  Scenario s = MakeScenario("drawer", 0);
  s.problem.belief = {0.0, 0.25, 0.25, 0.25, 0.25};  // the true slide ruled out
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();
  const BeliefUpdate u = UpdateBelief(s.problem, pull, ObserveAll(s.problem, Simulate(s.problem, 1, pull)));
  EXPECT_EQ(u.belief[0], 0.0);
  EXPECT_TRUE(std::isinf(u.log_likelihood[0]) && u.log_likelihood[0] < 0);
  EXPECT_GT(u.belief[1], 0.5);
}

TEST(BeliefTest, EmptyBeliefMeansUniform) {
  Scenario s = MakeScenario("cabinet", 0);
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();
  const std::vector<Observation> z = ObserveAll(s.problem, Simulate(s.problem, s.truth, pull));
  const BeliefUpdate uniform = UpdateBelief(s.problem, pull, z);
  s.problem.belief.clear();
  const BeliefUpdate empty = UpdateBelief(s.problem, pull, z);
  ASSERT_EQ(empty.belief.size(), uniform.belief.size());
  for (std::size_t i = 0; i < uniform.belief.size(); ++i) EXPECT_NEAR(empty.belief[i], uniform.belief[i], 1e-15);
}

TEST(BeliefTest, AnObservationNoCandidateExplainsLeavesTheBeliefUnchanged) {
  const Scenario s = MakeScenario("drawer", 0);
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();
  std::vector<Observation> z = ObserveAll(s.problem, Simulate(s.problem, s.truth, pull));
  for (Observation& o : z) o.pose.translation().y() += 1.0;  // everything 1 m sideways
  z[7].pose.translation().y() += 1.0;                          // v8 the furthest off
  const BeliefUpdate u = UpdateBelief(s.problem, pull, z);
  EXPECT_FALSE(u.explained);
  EXPECT_EQ(u.belief, s.problem.belief);
  EXPECT_EQ(u.worst_vertex, "v8");
}

TEST(BeliefTest, WorstVertexIsSetWhenTheObservationIsExplained) {
  const Scenario s = MakeScenario("drawer", 0);
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();
  std::vector<Observation> z = ObserveAll(s.problem, Simulate(s.problem, s.truth, pull));
  z[2].pose.translation().z() += 0.005;  // v3 seen 5 mm off
  const BeliefUpdate u = UpdateBelief(s.problem, pull, z);
  EXPECT_TRUE(u.explained);
  EXPECT_EQ(u.worst_vertex, "v3");
}

TEST(BeliefTest, UnknownObservedVertexIsRejected) {
  const Scenario s = MakeScenario("drawer", 0);
  const std::vector<Observation> z{{"v1", s.problem.vertices[0].pose}, {"foo", Eigen::Isometry3d::Identity()}};
  EXPECT_EQ(ErrorOf([&] { UpdateBelief(s.problem, Eigen::Vector3d::UnitX(), z); }),
            "observed[1].id: unknown vertex 'foo' (expected the id of one of the problem's vertices)");
}

TEST(BeliefTest, NonFiniteObservedPoseIsRejected) {
  const Scenario s = MakeScenario("drawer", 0);
  Eigen::Isometry3d seen = Eigen::Isometry3d::Identity();
  seen.translation() = Eigen::Vector3d(0.3, std::nan(""), 0.1);
  const std::vector<Observation> z{{"v1", s.problem.vertices[0].pose}, {"v7", seen}};
  EXPECT_EQ(ErrorOf([&] { UpdateBelief(s.problem, Eigen::Vector3d::UnitX(), z); }),
            "observed[1].pose: not finite (translation (0.3, nan, 0.1)) (expected finite numbers)");
}

TEST(BeliefTest, NonPositivePositionSigmaIsRejected) {
  const Scenario s = MakeScenario("drawer", 0);
  EXPECT_EQ(ErrorOf([&] { UpdateBelief(s.problem, Eigen::Vector3d::UnitX(), {}, -1.0, 0.05); }),
            "position_sigma: must be > 0 (got -1)");
}

TEST(BeliefTest, NonPositiveOrientationSigmaIsRejected) {
  const Scenario s = MakeScenario("drawer", 0);
  EXPECT_EQ(ErrorOf([&] { UpdateBelief(s.problem, Eigen::Vector3d::UnitX(), {}, 0.01, 0.0); }),
            "orientation_sigma: must be > 0 (got 0)");
}

TEST(BeliefTest, NonFiniteForceIsRejected) {
  const Scenario s = MakeScenario("drawer", 0);
  const Eigen::Vector3d nan_force(std::nan(""), 0.0, 0.0);
  EXPECT_EQ(ErrorOf([&] { UpdateBelief(s.problem, nan_force, {}); }),
            "force: not finite (nan, 0, 0) (expected finite components)");
}

TEST(BeliefTest, AForceMovingTheVertexMoreThanTenMetresIsRejected) {
  // 0.05 m x 1e6: 50 km of travel, 10^7 of the SIM's 5 mm sub-steps (a fuzzed
  // request once asked for 10^241 and overflowed the sub-step count).
  const Scenario s = MakeScenario("drawer", 0);
  EXPECT_EQ(ErrorOf([&] { UpdateBelief(s.problem, Eigen::Vector3d(1e6, 0, 0), {}); }),
            "force: (1e+06, 0, 0) moves its vertex 50000 m per action at actions.step 0.05 m (expected step x "
            "|force| at most 10 m)");
  EXPECT_EQ(ErrorOf([&] { Simulate(s.problem, 0, Eigen::Vector3d(0, 0, -1e6)); }),
            "force: (0, 0, -1e+06) moves its vertex 50000 m per action at actions.step 0.05 m (expected step x "
            "|force| at most 10 m)");
  // 200 x 0.05 m = 10 m is the limit itself, and still simulated.
  EXPECT_NO_THROW(Simulate(s.problem, 0, Eigen::Vector3d(200, 0, 0)));
}

TEST(BeliefTest, AnInvalidProblemIsRejected) {
  Scenario s = MakeScenario("drawer", 0);
  s.problem.belief = {1.0, 1.0, 0.0, 0.0, 0.0};
  EXPECT_THROW(UpdateBelief(s.problem, Eigen::Vector3d::UnitX(), {}), InvalidArgument);
}

}  // namespace
}  // namespace gkplan
