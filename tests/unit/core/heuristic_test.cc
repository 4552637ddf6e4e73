// SPDX-License-Identifier: Apache-2.0
// The heuristic of state-dependent and multi-joint mechanisms (docs/planner.md,
// "Heuristic"): on random small latches, locks and chains, it never exceeds
// the value-iteration value of any belief state, and LAO* with it still finds
// value iteration's expected cost.
#include <bit>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <random>

#include "core/bmdp/belief_mdp.h"
#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "core/sim/simulator.h"
#include "core/solvers/solvers.h"
#include "core/util/format.h"
#include "proto/convert/convert.h"
#include "checked_plan.h"
#include "test_problems.h"
#include "tests/unit/error_of.h"

namespace gkplan {
namespace {

using testing::At;
using testing::ErrorOf;
using testing::LongChainProblem;
using testing::RandomUnit;
using testing::RigidEdge;

/// A joint in its `from` vertex frame (the vertices below are axis-aligned
/// translations, so frame and W directions agree).
Joint RandomJoint(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Joint j;
  if (u(rng) < 0.5) {
    j.type = JointType::kPrismatic;
    j.upper = scale * (0.05 + 0.1 * u(rng));
  } else {
    j.type = JointType::kRevolute;
    j.point = Eigen::Vector3d(0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1);
    j.upper = 0.2 + 0.6 * u(rng);
  }
  j.lower = -0.3 * j.upper * u(rng);
  j.axis = RandomUnit(rng);
  return j;
}

enum class Kind { kLatch, kLock, kChain };

/// Vertices: the fixed "w", a door body "a", a handle "b" on the door and
/// the grasp "g" on the handle.
/// - latch: w→a is rigid until the a→b handle's coordinate passes a
///   threshold, then a joint;
/// - lock: w→a is a joint only while the handle is held within a window of
///   its travel, rigid otherwise;
/// - chain: w→a and a→b are joints.
/// Each candidate draws its own door joint, so the candidates differ; the
/// goal is the grasp's displacement, or (a third of the seeds) the door's,
/// with forces still at the grasp.
Problem RandomStateDependentProblem(std::uint64_t seed, Kind* kind_out) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Kind kind = static_cast<Kind>(seed % 3);
  *kind_out = kind;
  Problem p;
  p.vertices.push_back(Vertex{"w", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"a", At(0.1 + 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), false});
  p.vertices.push_back(Vertex{"b", At(0.2 + 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), false});
  p.vertices.push_back(Vertex{"g", At(0.25 + 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), false});
  const int n = 1 + static_cast<int>(u(rng) * 3);
  // One handle shared by the candidates, as on a real door.
  const Joint handle = RandomJoint(rng, 0.5);
  const double t1 = handle.lower + (0.2 + 0.5 * u(rng)) * (handle.upper - handle.lower);
  const double t2 = t1 + (0.1 + 0.3 * u(rng)) * (handle.upper - t1);
  for (int c = 0; c < n; ++c) {
    Mechanism m;
    m.name = "m" + std::to_string(c);
    const Joint door = RandomJoint(rng, 1.0);
    Edge wa{"wa", "w", "a", {}, std::nullopt};
    Edge ab{"ab", "a", "b", {EdgeMode{{}, handle}}, std::nullopt};
    switch (kind) {
      case Kind::kLatch:
        wa.modes = {EdgeMode{{Condition{"ab", -10.0, t1}}, Joint{}}, EdgeMode{{}, door}};
        break;
      case Kind::kLock:
        wa.modes = {EdgeMode{{Condition{"ab", t1, t2}}, door}, EdgeMode{{}, Joint{}}};
        break;
      case Kind::kChain:
        wa.modes = {EdgeMode{{}, door}};
        ab.modes = {EdgeMode{{}, RandomJoint(rng, 0.5)}};
        break;
    }
    m.edges = {wa, ab, RigidEdge("bg", "b", "g")};
    p.candidates.push_back(m);
  }
  if (u(rng) < 0.5) {
    double total = 0.0;
    for (int c = 0; c < n; ++c) {
      p.belief.push_back(0.2 + u(rng));
      total += p.belief.back();
    }
    for (double& b : p.belief) b /= total;
  }
  p.goal.vertex = u(rng) < 0.33 ? "a" : "g";
  p.actions.vertex = "g";
  p.goal.displacement = 0.03 + 0.1 * u(rng);
  p.actions.sphere_samples = 6 + 2 * static_cast<std::uint32_t>(u(rng) * 2);
  p.actions.step = 0.05;
  // Coarse cells keep the whole reachable belief space small enough for the
  // value-iteration reference.
  p.options.state_tolerance = 0.01;
  p.options.orientation_tolerance = 0.1;
  p.options.epsilon = 1e-10;
  p.options.dead_end_cost = 40.0;
  return p;
}

TEST(Heuristic, NeverExceedsValueIterationOnRandomStateDependentProblems) {
  int checked = 0;
  int dead_ends = 0;  // candidates the reachability bound proves out of reach at the start
  int tightened = 0;  // states whose tight bound is above the cheap one
  int arc_bounds = 0;  // candidates with a ChainArcBound
  int arc_counted = 0;  // single-candidate states where it counts an action
  int solved_problems = 0;
  int reached_goal = 0;
  std::uint64_t lao_expansions = 0;
  std::uint64_t vi_expansions = 0;
  for (std::uint64_t seed = 0; seed < 48; ++seed) {
    Kind kind{};
    const Problem p = RandomStateDependentProblem(seed, &kind);
    const BeliefMdp mdp(p);
    for (std::size_t k = 0; k < mdp.num_candidates(); ++k) {
      if (mdp.Hopeless(CandidateMask{1} << k)) ++dead_ends;
    }
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination().WithMaxExpansions(20000));
    if (vi.status == PlanStatus::kBudgetExhausted) continue;  // too large for the reference
    ++solved_problems;
    for (std::size_t k = 0; k < mdp.num_candidates(); ++k) arc_bounds += mdp.chain_arc(k).valid ? 1 : 0;
    for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
      const SearchNode& node = graph.nodes()[n];
      const double h = mdp.EvalHeuristic(graph.state(n), node.mask);
      EXPECT_LE(h, node.value + 1e-6) << "seed " << seed << ", node " << n << ", mask " << node.mask;
      // The tight bound LAO* asks for before an expansion: never below the
      // cheap one, never above the value.
      const double tight = mdp.EvalHeuristic(graph.state(n), node.mask, true);
      EXPECT_LE(tight, node.value + 1e-6) << "seed " << seed << ", node " << n << ", mask " << node.mask;
      EXPECT_GE(tight, h - 1e-9) << "seed " << seed << ", node " << n << ", mask " << node.mask;
      if (tight > h + 1e-9) ++tightened;
      if (std::has_single_bit(node.mask)) {
        const std::size_t k = static_cast<std::size_t>(std::countr_zero(node.mask));
        if (mdp.chain_arc(k).valid && CalcChainArcTime(mdp.graphs()[k], mdp.chain_arc(k), graph.state(n)) >
                                          p.actions.step + 1e-9) {
          ++arc_counted;
        }
      }
      ++checked;
    }
    graph.ForgetExpansions();
    const PlanResult lao = SolveLaoStar(graph, Termination());
    EXPECT_EQ(convert::CheckPolicy(p, lao), "") << "seed " << seed;
    EXPECT_NEAR(lao.expected_cost, vi.expected_cost, 1e-6) << "seed " << seed;
    EXPECT_EQ(lao.status, vi.status) << "seed " << seed;
    lao_expansions += lao.stats.expansions;
    vi_expansions += vi.stats.expansions;
    if (vi.status == PlanStatus::kOptimal) ++reached_goal;
  }
  // The set must exercise real planning and the reachability bound.
  EXPECT_GE(solved_problems, 36);
  EXPECT_GE(reached_goal, 15);
  EXPECT_GT(checked, 1000);
  EXPECT_GT(dead_ends, 0);
  EXPECT_GT(tightened, 0);
  EXPECT_LT(lao_expansions, vi_expansions);
  EXPECT_GT(arc_bounds, 0);
  EXPECT_GT(arc_counted, 0);
  std::printf(
      "%d states checked, %d with the tight bound above the cheap one; %d candidates with the root's way (chain arc "
      "bound), which counts more than one action on %d single-candidate states\n",
      checked, tightened, arc_bounds, arc_counted);
}

TEST(Heuristic, LaoStarPicksValueIterationsPolicyOnRandomStateDependentProblems) {
  // The tie rule (nearest successors, then the earlier action) is part of
  // the backup both solvers share: on latches, locks and chains LAO* must
  // return value iteration's policy node for node.
  int compared = 0;
  for (std::uint64_t seed = 0; seed < 48; ++seed) {
    Kind kind{};
    const Problem p = RandomStateDependentProblem(seed, &kind);
    const BeliefMdp mdp(p);
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination().WithMaxExpansions(20000));
    if (vi.status == PlanStatus::kBudgetExhausted) continue;  // too large for the reference
    graph.ForgetExpansions();
    const PlanResult lao = SolveLaoStar(graph, Termination());
    ASSERT_EQ(lao.policy.nodes.size(), vi.policy.nodes.size()) << "seed " << seed;
    for (std::size_t i = 0; i < lao.policy.nodes.size(); ++i) {
      EXPECT_EQ(lao.policy.nodes[i].action, vi.policy.nodes[i].action) << "seed " << seed << ", node " << i;
      EXPECT_EQ(lao.policy.nodes[i].outcomes.size(), vi.policy.nodes[i].outcomes.size())
          << "seed " << seed << ", node " << i;
      if (lao.policy.nodes[i].action >= 0) ++compared;
    }
  }
  EXPECT_GT(compared, 50);
}

TEST(Heuristic, LatchedDoorHingeOnTheHandleSideIsADeadEndFromTheStartAtThirtyCentimetres) {
  // The hinge on the handle's side swings the lever's end by at most about
  // 0.25 m: over the relaxed joints (latch released, any lever angle) no
  // configuration reaches 0.3 m, so that candidate is hopeless at once.
  Scenario s = MakeScenario("latched-door", 0);
  s.problem.goal.displacement = 0.3;
  const BeliefMdp mdp(s.problem);
  const std::uint32_t handle_side = s.truth == 0 ? 1 : 0;  // the other hinge (left/right)
  EXPECT_TRUE(mdp.Hopeless(CandidateMask{1} << handle_side));
  EXPECT_FALSE(mdp.Hopeless(CandidateMask{1} << s.truth));
  // Below that swing the same hinge is not hopeless.
  s.problem.goal.displacement = 0.15;
  EXPECT_FALSE(BeliefMdp(s.problem).Hopeless(CandidateMask{1} << handle_side));
}

/// A door edge "g" 0.5 m from a hinge about z at the origin of the fixed "w",
/// open over [0, `upper`] [rad]; the goal: "g" `displacement` [m] from its start.
Problem HingeZDoor(double upper, double displacement) {
  Problem p;
  p.vertices.push_back(Vertex{"w", testing::At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"g", testing::At(0.5, 0, 0), false});
  Mechanism m;
  m.name = "hinge-z";
  m.edges.push_back(testing::JointEdge("e", "w", "g", JointType::kRevolute, Eigen::Vector3d::UnitZ(),
                                       Eigen::Vector3d::Zero(), 0.0, upper));
  p.candidates.push_back(m);
  p.goal.vertex = "g";
  p.goal.displacement = displacement;
  return p;
}

TEST(Heuristic, ChainGoalActionsCountTheArcsChordToTheNearestGoalConfigurationNotTheMissingDisplacement) {
  // A door of radius 0.5 m hinged at the origin about z, free over [0, π];
  // the goal: its edge 0.9 m from where it started, reached at 2 asin(0.9) =
  // 128.3°. Opened to 90° the edge is 0.707 m away, 0.193 m short (4 actions
  // of 0.05 m in straight line), but the nearest configuration that has the
  // goal is 38.3° further: a chord of sin(19.15°) = 0.328 m, 7 actions.
  const Problem p = HingeZDoor(3.14159265358979323846, 0.9);
  const BeliefMdp mdp(p);
  const GkGraph& graph = mdp.graphs()[0];
  std::vector<int> modes;
  ASSERT_TRUE(RelaxedModes(graph, &modes));
  const BodyTreeResult tree = graph.BuildBodyTree(mdp.start(), modes);
  ASSERT_EQ(tree.error, TreeError::kNone);
  TravelGoal goal;
  goal.anchor = Eigen::Vector3d(0.5, 0, 0);
  goal.distance = 0.9;
  auto actions_at = [&](double angle) {
    State x = mdp.start();
    x[1] = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) * x[1];
    return CalcChainGoalActions(graph, tree.tree, x, 1, goal, 0.05, 0.0, 0.005, 2000);
  };
  EXPECT_EQ(actions_at(0.0), 18);                          // 0.9 m: the chord from the anchor itself
  EXPECT_EQ(actions_at(0.5 * 3.14159265358979323846), 7);  // not 4
  EXPECT_EQ(actions_at(2.3), 0);                           // 131.8°: past the goal
  // Beyond the hinge's range no configuration has the goal: 0, reachability
  // is CalcChainReach's to decide.
  goal.distance = 1.1;
  EXPECT_EQ(actions_at(0.0), 0);
  // A slack as large as the way left counts nothing.
  goal.distance = 0.9;
  State x = mdp.start();
  x[1] = Eigen::AngleAxisd(0.5 * 3.14159265358979323846, Eigen::Vector3d::UnitZ()) * x[1];
  EXPECT_EQ(CalcChainGoalActions(graph, tree.tree, x, 1, goal, 0.05, 0.4, 0.005, 2000), 0);
}

TEST(Heuristic, HingeArcActionsCountTheRateAlongTheTangentAndNeverExceedTheKinematicSimsCount) {
  // A door of radius 0.5 m about z, to open 0.4 rad (0.2 m of arc), pushed by
  // one unit force in its plane at 60° to its start tangent: the in-plane
  // rate is 1 (4 actions of 0.05 m), but along the tangent the force has
  // only cos(60° − θ), 0.5 to 0.83, and the kinematic SIM takes more.
  Problem p = HingeZDoor(1.5, 2.0 * 0.5 * std::sin(0.2));  // the chord of 0.4 rad
  p.actions.step = 0.05;
  const BeliefMdp mdp(p);
  const GkGraph& graph = mdp.graphs()[0];
  TravelGoal goal;
  goal.anchor = Eigen::Vector3d(0.5, 0, 0);
  goal.distance = p.goal.displacement;
  const auto sim = MakeKinematicSimulator(0.05);
  for (const double degrees : {0.0, 30.0, 60.0, 75.0}) {
    const double a = degrees * 3.14159265358979323846 / 180.0;
    const Eigen::Vector3d f(-std::sin(a), std::cos(a), 0.0);  // `degrees` from the start tangent, toward the axis
    double travel = 0.0;
    double rate = 0.0;
    HingeArc arc;
    ASSERT_TRUE(CalcMinTravel(graph, mdp.start(), 1, goal, {f}, &travel, &rate, GroupLimits::kEveryMember, nullptr,
                              &arc));
    EXPECT_NEAR(travel, 0.2, 1e-9);
    EXPECT_NEAR(rate, 1.0, 1e-12);
    const double bound = CalcHingeArcActions(arc, {f}, 0.05, 0.0, 0.005);
    // The kinematic SIM's own count with that force.
    State x = mdp.start();
    int actions = 0;
    while ((x[1].translation() - goal.anchor).norm() < goal.distance && actions < 100) {
      x = sim->Step(graph, x, 1, f);
      ++actions;
    }
    EXPECT_LE(std::ceil(bound - 1e-6), actions) << degrees << "°";
    if (degrees >= 60.0) {
      EXPECT_GT(std::ceil(bound - 1e-6), 4.0) << degrees << "°: tighter than the in-plane rate";
    }
    std::printf("%.0f°: %.2f actions by the arc's rate, %d by the SIM, 4 by the in-plane rate\n", degrees, bound,
                actions);
  }
}

/// The latched door's first plan of the study's trial 2 (tests/data/study,
/// `gkplan study --object latched-door --plan-requests`): eleven perceived
/// candidates, five of them latched hinges and a latched slide, chains
/// without the closed form.
/// The problem of tests/data/study/`name`.request.json, a Plan request the
/// study recorded.
Problem StudyRequestProblem(const std::string& name) {
  const std::string file = std::string(GKPLAN_TEST_DATA) + "/study/" + name + ".request.json";
  std::ifstream in(file, std::ios::binary);
  EXPECT_TRUE(in) << file;
  std::ostringstream text;
  text << in.rdbuf();
  v1::PlanRequest request;
  convert::ParseJson(text.str(), &request, file);
  return convert::FromProto(request.problem());
}

Problem StudyLatchedDoor() { return StudyRequestProblem("latched-door-2-gkplan-plan-0"); }

/// StudyLatchedDoor with 5 mm and 0.1 rad cells, 12 directions and 0.2 m,
/// so that value iteration can enumerate each candidate alone.
Problem StudyLatchedDoorForValueIteration() {
  Problem base = StudyLatchedDoor();
  base.options.state_tolerance = 0.005;
  base.options.orientation_tolerance = 0.1;
  base.actions.sphere_samples = 12;
  base.goal.displacement = 0.2;
  return base;
}

/// `base` with all the belief on candidate `k`.
Problem Alone(const Problem& base, std::size_t k) {
  Problem p = base;
  p.belief.assign(p.candidates.size(), 0.0);
  p.belief[k] = 1.0;
  return p;
}

/// The actions the displacement still missing at `x` takes at one step each
/// (the straight-line bound with unit forces), from the goal's origin.
double StraightLineActions(const Problem& p, const State& x, int goal_vertex) {
  const double missing = p.goal.displacement - (x[goal_vertex].translation() - *p.goal.origin).norm();
  return std::ceil(std::max(0.0, missing) / p.actions.step - 1e-6);
}

TEST(Heuristic, TightChainBoundNeverExceedsValueIterationOnTheLatchedDoorAndRaisesTheStraightLineBound) {
  // The cheap bound of a chain counts only the displacement still missing;
  // the tight one the way to a configuration of the relaxed chain that has
  // it: after the handle turns down, the door's arc carries it away from the
  // anchor more slowly than it moves. On every belief state value iteration
  // reaches it must stay at or below the value, and above the cheap bound on
  // many. Each latched candidate alone (the sub-searches where the study's
  // plans spend their expansions), with 5 mm and 0.1 rad cells, 12 directions
  // and 0.2 m, so that value iteration can enumerate them; the slack the
  // bound allows for states shared within a cell is five times the study's.
  const Problem base = StudyLatchedDoorForValueIteration();
  ASSERT_TRUE(base.goal.origin.has_value());
  int candidates = 0;
  int all_checked = 0;
  int all_raised = 0;  // over the straight-line bound, by half an action or more
  for (std::size_t k = 0; k < base.candidates.size(); ++k) {
    const Problem p = Alone(base, k);
    const BeliefMdp mdp(p);
    if (!(mdp.chain_bound() & (CandidateMask{1} << k))) continue;
    ++candidates;
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination().WithMaxExpansions(100000));
    ASSERT_NE(vi.status, PlanStatus::kBudgetExhausted) << p.candidates[k].name;
    int checked = 0;
    int raised = 0;
    for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
      const SearchNode& node = graph.nodes()[n];
      if (node.hopeless) continue;
      const double h = mdp.EvalHeuristic(graph.state(n), node.mask);
      const double tight = mdp.EvalHeuristic(graph.state(n), node.mask, true);
      ASSERT_LE(tight, node.value + 1e-6) << p.candidates[k].name << ", node " << n;
      ASSERT_GE(tight, h - 1e-9) << p.candidates[k].name << ", node " << n;
      if (tight > StraightLineActions(p, graph.state(n), mdp.goal_vertex()) + 0.5) ++raised;
      ++checked;
    }
    std::printf("%s: %d belief states, the tight bound half an action or more above the straight line on %d\n", p.candidates[k].name.c_str(),
                checked, raised);
    EXPECT_GT(checked, 100) << p.candidates[k].name;
    all_checked += checked;
    all_raised += raised;
    graph.ForgetExpansions();
    const PlanResult lao = SolveLaoStar(graph, Termination());
    EXPECT_NEAR(lao.expected_cost, vi.expected_cost, 1e-6) << p.candidates[k].name;
    EXPECT_EQ(convert::CheckPolicy(p, lao), "") << p.candidates[k].name;
  }
  EXPECT_GE(candidates, 5);
  // Value iteration enumerates every state, most far from any good policy,
  // where the bounds agree; since the root's way (ChainArcBound) counts in
  // the cheap bound too, the tight one raises that on few states (the
  // random problems' test counts them), the straight line on many.
  EXPECT_GT(all_raised, all_checked / 20);
}

TEST(Heuristic, ChainArcBoundNeverExceedsValueIterationOnTheLatchedDoorAndCountsTheLeversTurn) {
  // The root's way to the goal (BuildChainArcBound): the door turns at the
  // rate the forces have along it, and only once the lever has turned past
  // its release. On every belief state value iteration reaches, for each
  // latched candidate alone (the setting of the test above), the actions it
  // counts stay at or below the value; and they count the lever's turn: at
  // the start, with the lever up, more actions than the door's own way once
  // the lever is past the release.
  const Problem base = StudyLatchedDoorForValueIteration();
  ASSERT_TRUE(base.goal.origin.has_value());
  int bounds = 0;
  int checked = 0;
  int above_straight = 0;  // states where it counts more than the straight line
  int turn_counted = 0;    // candidates whose start counts the lever's turn
  for (std::size_t k = 0; k < base.candidates.size(); ++k) {
    const Problem p = Alone(base, k);
    const BeliefMdp mdp(p);
    const ChainArcBound& bound = mdp.chain_arc(k);
    if (!bound.valid) continue;
    ++bounds;
    const GkGraph& g = mdp.graphs()[k];
    const double step = p.actions.step;
    auto actions = [&](const State& x) { return std::ceil(CalcChainArcTime(g, bound, x) / step - 1e-6); };
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination().WithMaxExpansions(100000));
    ASSERT_NE(vi.status, PlanStatus::kBudgetExhausted) << p.candidates[k].name;
    const int goal_vertex = mdp.goal_vertex();
    for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
      const SearchNode& node = graph.nodes()[n];
      if (node.hopeless || node.goal) continue;
      const State& x = graph.state(n);
      const double a = actions(x);
      ASSERT_LE(a, node.value + 1e-6) << p.candidates[k].name << ", node " << n;
      if (a > StraightLineActions(p, x, goal_vertex)) ++above_straight;
      ++checked;
    }
    // The lever's turn: from the start, and from where the SIM leaves the
    // lever after pushing it down past the release (the door still shut or
    // barely open), the door's way alone.
    const State& start = mdp.start();
    const double at_start = CalcChainArcTime(g, bound, start);
    const Eigen::Vector3d down(0.0, 0.0, -1.0);
    State pressed = start;
    for (int i = 0; i < 3; ++i) pressed = mdp.simulator().Step(g, pressed, goal_vertex, down);
    const double after = CalcChainArcTime(g, bound, pressed);
    std::printf("%s: %.3f actions from the start, %.3f after three pushes down; value %.1f\n",
                p.candidates[k].name.c_str(), at_start / step, after / step, graph.nodes()[0].value);
    if (at_start > after + 0.5 * step) ++turn_counted;
  }
  EXPECT_GE(bounds, 4);
  EXPECT_GT(checked, 1000);
  EXPECT_GT(above_straight, checked / 20);
  EXPECT_GE(turn_counted, 3);
}

TEST(Heuristic, ChainArcBoundCountsTheLeversTurnBackWhereEveryGoalConfigurationHoldsTheDoor) {
  // Seed 16's trial 5 of the study (its slowest first plan): on the wrong
  // candidate `latched-rect0-hinge-1`, hinged on a horizontal axis about
  // 0.2 m from the grasp, the grasp gets 0.304 m from its start only near the
  // door's limit with the lever turned back past the latch, which then holds
  // the door: the lever's turn back can only follow the door's last move. The
  // bound counts it (ChainArcBound::after_above), stays at or below the value
  // of every belief state value iteration reaches (that candidate alone, 5 mm
  // and 0.1 rad cells, 12 directions), and raises the door's way alone by an
  // action on some of them.
  Problem base = StudyRequestProblem("latched-door-16-5-gkplan-plan-0");
  ASSERT_FALSE(base.candidates.empty());
  base.options.state_tolerance = 0.005;
  base.options.orientation_tolerance = 0.1;
  base.actions.sphere_samples = 12;
  std::size_t k = base.candidates.size();
  for (std::size_t c = 0; c < base.candidates.size(); ++c) {
    if (base.candidates[c].name == "latched-rect0-hinge-1") k = c;
  }
  ASSERT_LT(k, base.candidates.size());
  const Problem p = Alone(base, k);
  const BeliefMdp mdp(p);
  const ChainArcBound& bound = mdp.chain_arc(k);
  ASSERT_TRUE(bound.valid);
  const int first_goal_line = bound.goal_above[0];
  ASSERT_GE(first_goal_line, 0);
  EXPECT_GT(bound.after_above[static_cast<std::size_t>(first_goal_line)], 0.0);
  // The same bound without the turn back.
  ChainArcBound door_only = bound;
  std::fill(door_only.after_above.begin(), door_only.after_above.end(), 0.0);
  std::fill(door_only.after_below.begin(), door_only.after_below.end(), 0.0);
  const GkGraph& g = mdp.graphs()[k];
  const double step = p.actions.step;
  auto actions = [&](const ChainArcBound& b, const State& x) {
    return std::ceil(CalcChainArcTime(g, b, x) / step - 1e-6);
  };
  SearchGraph graph(mdp);
  const PlanResult vi = SolveValueIteration(graph, Termination().WithMaxExpansions(100000));
  ASSERT_EQ(vi.status, PlanStatus::kOptimal);
  int checked = 0;
  int raised = 0;
  for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
    const SearchNode& node = graph.nodes()[n];
    if (node.hopeless || node.goal) continue;
    const State& x = graph.state(n);
    const double a = actions(bound, x);
    ASSERT_LE(a, node.value + 1e-6) << "node " << n;
    ASSERT_GE(a, actions(door_only, x)) << "node " << n;
    if (a > actions(door_only, x)) ++raised;
    ++checked;
  }
  std::printf("%d belief states, the lever's turn back raises the door's way by an action on %d\n", checked, raised);
  EXPECT_GT(checked, 500);
  EXPECT_GT(raised, checked / 50);
  graph.ForgetExpansions();
  const PlanResult lao = SolveLaoStar(graph, Termination());
  EXPECT_NEAR(lao.expected_cost, vi.expected_cost, 1e-6);
  EXPECT_EQ(convert::CheckPolicy(p, lao), "");
}

/// Whether the goal of `p` is out of reach under candidate `k` by the fine
/// reachability grid alone (1 mm, 200,000 points), as BeliefMdp decided it
/// before it tried a coarse grid first; false when the bound does not apply.
bool OutOfReachByFineGrid(const Problem& p, const BeliefMdp& mdp, std::size_t k) {
  const GkGraph& graph = mdp.graphs()[k];
  std::vector<int> modes;
  if (!RelaxedModes(graph, &modes)) return false;
  const BodyTreeResult tree = graph.BuildBodyTree(mdp.start(), modes);
  if (tree.error != TreeError::kNone) return false;
  const Eigen::Vector3d anchor = mdp.start()[mdp.goal_vertex()].translation();
  double dmin = 0.0;
  double dmax = 0.0;
  CalcChainReach(graph, tree.tree, mdp.start(), mdp.goal_vertex(), anchor, 1e-3, 200000, &dmin, &dmax);
  return dmax < p.goal.displacement - 1e-9 - 1e-6;
}

TEST(Heuristic, CoarseReachabilityGridFirstFindsTheFineGridsDeadEndsAndNoOthers) {
  // BeliefMdp settles reachable state-dependent candidates on a 1 cm grid
  // and runs the 1 mm grid only for the rest: the candidates it proves out of
  // reach must be exactly the fine grid's, on the latched door over a range
  // of goals and on random latches, locks and chains.
  int compared = 0;
  int out_of_reach = 0;
  std::vector<Problem> problems;
  for (const double goal : {0.1, 0.2, 0.24, 0.25, 0.26, 0.3, 0.5, 1.5}) {
    Scenario s = MakeScenario("latched-door", 0);
    s.problem.goal.displacement = goal;
    problems.push_back(s.problem);
  }
  for (std::uint64_t seed = 0; seed < 48; ++seed) {
    Kind kind{};
    Problem p = RandomStateDependentProblem(seed, &kind);
    if (p.goal.vertex != p.actions.vertex) continue;
    problems.push_back(p);
  }
  for (const Problem& p : problems) {
    const BeliefMdp mdp(p);
    for (std::size_t k = 0; k < mdp.num_candidates(); ++k) {
      const CandidateMask bit = CandidateMask{1} << k;
      if (!(mdp.without_closed_form() & bit) && !mdp.Hopeless(bit)) continue;  // closed form
      double travel = 0.0;
      double rate = 0.0;
      if (CalcMinTravel(mdp.graphs()[k], mdp.start(), mdp.goal_vertex(),
                        TravelGoal{true, mdp.start()[mdp.goal_vertex()].translation(), p.goal.displacement},
                        mdp.forces(), &travel, &rate)) {
        continue;  // decided by the closed form
      }
      const bool fine = OutOfReachByFineGrid(p, mdp, k);
      EXPECT_EQ(mdp.Hopeless(bit), fine) << "goal " << p.goal.displacement << " m, candidate " << k;
      ++compared;
      out_of_reach += fine ? 1 : 0;
    }
  }
  EXPECT_GT(compared, 30);
  EXPECT_GT(out_of_reach, 3);
}

/// CalcChainReach of `p`'s only candidate from its start at `resolution` [m]
/// with at most `max_points` grid points.
struct Reach {
  double dmin = 0.0, dmax = 0.0, attained_min = -1.0, attained_max = -1.0;
};
Reach ChainReachOf(const Problem& p, double resolution, std::size_t max_points) {
  // The graph alone: a BeliefMdp refuses forces on a chain of more than
  // eight joints.
  const VertexTable vertices(p.vertices);
  const GkGraph graph(vertices, p.candidates[0], "candidates[0]");
  const State start = vertices.start_state();
  const int goal = vertices.Find(p.goal.vertex);
  std::vector<int> modes;
  EXPECT_TRUE(RelaxedModes(graph, &modes));
  const BodyTreeResult tree = graph.BuildBodyTree(start, modes);
  EXPECT_EQ(tree.error, TreeError::kNone);
  const Eigen::Vector3d anchor = start[goal].translation();
  Reach r;
  CalcChainReach(graph, tree.tree, start, goal, anchor, resolution, max_points, &r.dmin, &r.dmax, &r.attained_min,
                 &r.attained_max);
  return r;
}

TEST(Heuristic, ReachabilityGridTooLargeForItsPointsAtAnySpacingKeepsTheOuterBounds) {
  // Twenty-four joints with a range each need 2^24 grid points at the least
  // (both ends of every coordinate), more than 200,000 (or the 8,695 a chain
  // with 23 leafward joints to move per point gets): the grid is skipped,
  // not run (it once was, for ever, on a fuzzed request), and the bounds are
  // the Lipschitz ones, which contain the start and every configuration.
  Problem p = LongChainProblem(24, 0.3, 0.0);
  const Reach outer = ChainReachOf(p, 0.0, 0);
  const Reach fine = ChainReachOf(p, 1e-3, 200000);
  EXPECT_EQ(fine.dmin, outer.dmin);
  EXPECT_EQ(fine.dmax, outer.dmax);
  EXPECT_EQ(fine.attained_min, 0.0);  // the start: every coordinate 0
  EXPECT_EQ(fine.attained_max, 0.0);
  EXPECT_GT(outer.dmax, 0.3);
  // The chain is planned for (a budget-capped search), not declared hopeless,
  // with forces on its first link (forces on its tip, 24 joints out, are
  // refused: Heuristic.ChainsOfUpToEightJointsMoveAndLongerOnesAreRefused).
  p.actions.vertex = "v1";
  const BeliefMdp mdp(p);
  EXPECT_FALSE(mdp.Hopeless(CandidateMask{1}));
  const PlanResult plan = Plan(p);
  EXPECT_GT(plan.stats.expansions, 0u);
  // Twelve joints still fit (2^12 = 4,096 of 200,000 / 11, coarser than 1 mm) and
  // their grid attains distances beyond the start.
  const Reach twelve = ChainReachOf(LongChainProblem(12, 0.3, 0.0), 1e-3, 200000);
  EXPECT_GT(twelve.attained_max, 0.1);
  EXPECT_LE(twelve.attained_max, twelve.dmax);
  EXPECT_GE(twelve.attained_min, twelve.dmin);
}

TEST(Heuristic, ChainsOfUpToEightJointsMoveAndLongerOnesAreRefused) {
  // The SIM's Jacobian has room for eight joints; a ninth once wrote past its
  // buffer (AddressSanitizer, the 24-joint chain of the test above), then was
  // left unmoved without a word (docs/reliability.md, finding 9). Now the
  // problem is refused; the SIM called directly still leaves it where it is.
  const auto kinematic = MakeKinematicSimulator(0.05);
  for (const int n : {8, 9, 24}) {
    const Problem p = LongChainProblem(n, 0.3, 0.0);
    const VertexTable vertices(p.vertices);
    const GkGraph graph(vertices, p.candidates[0], "candidates[0]");
    const State start = vertices.start_state();
    const int tip = vertices.Find(p.actions.vertex);
    const State y = kinematic->Step(graph, start, tip, Eigen::Vector3d::UnitY());
    const double moved = (y[tip].translation() - start[tip].translation()).norm();
    if (n <= 8) {
      EXPECT_GT(moved, 0.01) << n << " joints";
      EXPECT_GT((Simulate(p, 0, Eigen::Vector3d::UnitY())[tip].translation() - start[tip].translation()).norm(),
                0.01);
      EXPECT_GT(Plan(p).stats.expansions, 0u);
    } else {
      EXPECT_EQ(moved, 0.0) << n << " joints";
      const std::string expected = Format(
          "candidates[0] ('chain'): the action vertex 'v{}' can hang on a chain of {} joints from the fixed body "
          "(expected at most 8)",
          n, n);
      EXPECT_EQ(ErrorOf([&] { Simulate(p, 0, Eigen::Vector3d::UnitY()); }), expected);
      EXPECT_EQ(ErrorOf([&] { Plan(p); }), expected);
      EXPECT_EQ(ErrorOf([&] { ValidateProblem(p); }), expected);
    }
  }
}

TEST(Heuristic, ReachabilityGridOfCoordinatesBeyondDoubleRangeKeepsTheOuterBounds) {
  // Axes 1.7e308 m from the vertex: the root joint's Lipschitz constant (its
  // radius plus what the leafward joint can move the vertex) overflows, and
  // an infinite constant asks for a grid of zero spacing (once 10^12 points,
  // a fuzzed request). The bounds are the outer ones.
  const Problem p = LongChainProblem(2, 0.3, -1.7e308);
  const Reach outer = ChainReachOf(p, 0.0, 0);
  const Reach coarse = ChainReachOf(p, 1e-2, 2000);
  EXPECT_EQ(coarse.dmin, outer.dmin);
  EXPECT_EQ(coarse.dmax, outer.dmax);
  EXPECT_EQ(coarse.attained_min, coarse.attained_max);
}

}  // namespace
}  // namespace gkplan
