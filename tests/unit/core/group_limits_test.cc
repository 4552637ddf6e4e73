// SPDX-License-Identifier: Apache-2.0
// The heuristic of new states bounds a joint group's range by its
// representative's limits alone (GroupLimits::kRepresentative): on random
// doors held by two parallel edges with different limits, that travel never
// exceeds the whole group's, the heuristic never exceeds value iteration's
// values, and LAO* still finds value iteration's expected cost. Also: the
// cells and hash of BeliefMdp::QuantiseInto against a plain llround reference.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/bmdp/belief_mdp.h"
#include "core/planner.h"
#include "core/solvers/solvers.h"
#include "checked_plan.h"
#include "test_problems.h"

namespace gkplan {
namespace {

using testing::At;
using testing::RandomUnit;
using testing::RigidEdge;

/// Fixed vertices "w1" and "w2" (0.1 m apart, W-aligned), a body with the
/// vertex "a" and the grasp "g". Each candidate joins the fixed body to the
/// body by two edges, w1→a and w2→a, along one world axis (and, for a hinge,
/// one world line), so they form one joint group; each edge has its own
/// limits, drawn independently, so either may be the tighter one. The second
/// edge's axis is reversed in half the candidates (member sign -1).
Problem RandomTwoMemberProblem(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Problem p;
  const Eigen::Vector3d w2(0.0, 0.1, 0.0);  // [m]
  p.vertices.push_back(Vertex{"w1", At(0, 0, 0), true});
  p.vertices.push_back(Vertex{"w2", At(w2.x(), w2.y(), w2.z()), true});
  p.vertices.push_back(Vertex{"a", At(0.15 + 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), false});
  p.vertices.push_back(Vertex{"g", At(0.3 + 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), false});
  const int n = 1 + static_cast<int>(u(rng) * 3);
  for (int c = 0; c < n; ++c) {
    Joint j1;
    j1.type = u(rng) < 0.5 ? JointType::kPrismatic : JointType::kRevolute;
    j1.axis = RandomUnit(rng);
    const bool prismatic = j1.type == JointType::kPrismatic;
    if (!prismatic) j1.point = Eigen::Vector3d(0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1, 0.2 * u(rng) - 0.1);
    auto draw_limits = [&](Joint* j) {
      const double scale = prismatic ? 0.2 : 1.0;  // [m] or [rad]
      j->upper = scale * (0.1 + 0.9 * u(rng));
      j->lower = -scale * 0.5 * u(rng);
    };
    draw_limits(&j1);
    Joint j2 = j1;
    j2.point = j1.point - w2;  // the same world line, in w2's frame
    draw_limits(&j2);
    if (u(rng) < 0.5) {  // the same joint, its coordinate counted the other way
      j2.axis = -j2.axis;
      const double lower = j2.lower;
      j2.lower = -j2.upper;
      j2.upper = -lower;
    }
    Mechanism m;
    m.name = "m" + std::to_string(c);
    m.edges.push_back(Edge{"w1a", "w1", "a", {EdgeMode{{}, j1}}, std::nullopt});
    m.edges.push_back(Edge{"w2a", "w2", "a", {EdgeMode{{}, j2}}, std::nullopt});
    m.edges.push_back(RigidEdge("ag", "a", "g"));
    p.candidates.push_back(m);
  }
  p.actions.sphere_samples = 6 + 2 * static_cast<std::uint32_t>(u(rng) * 3);
  p.actions.step = 0.05;
  p.options.epsilon = 1e-10;
  p.options.dead_end_cost = 30.0;
  p.goal.vertex = "g";
  p.goal.displacement = 0.05 + 0.15 * u(rng);
  return p;
}

TEST(GroupLimits, TheRepresentativesRangeNeverGivesMoreTravelThanTheWholeGroups) {
  int compared = 0;
  int shorter = 0;   // the representative's range let the vertex travel less
  int only_rep = 0;  // reachable over the representative's range, not the group's
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    const Problem p = RandomTwoMemberProblem(seed);
    const BeliefMdp mdp(p);
    const TravelGoal goal{true, mdp.start()[mdp.goal_vertex()].translation(), p.goal.displacement};
    std::mt19937_64 rng(seed + 1000);
    for (std::size_t k = 0; k < mdp.num_candidates(); ++k) {
      const GkGraph& graph = mdp.graphs()[k];
      ASSERT_NE(graph.static_tree(), nullptr);
      ASSERT_EQ(graph.static_tree()->groups[0].members.size(), 2u) << "seed " << seed << ": one group of two edges";
      // States along a random walk of SIM calls (the joint at its limits too).
      State x = mdp.start();
      for (int step = 0; step < 12; ++step) {
        double travel_all = 0.0;
        double travel_rep = 0.0;
        double rate_all = 0.0;
        double rate_rep = 0.0;
        ASSERT_TRUE(CalcMinTravel(graph, x, mdp.goal_vertex(), goal, mdp.forces(), &travel_all, &rate_all,
                                  GroupLimits::kEveryMember));
        ASSERT_TRUE(CalcMinTravel(graph, x, mdp.goal_vertex(), goal, mdp.forces(), &travel_rep, &rate_rep,
                                  GroupLimits::kRepresentative));
        EXPECT_LE(travel_rep, travel_all) << "seed " << seed << ", candidate " << k << ", step " << step;
        EXPECT_EQ(rate_rep, rate_all);
        ++compared;
        if (travel_rep < travel_all - 1e-9) ++shorter;
        if (std::isinf(travel_all) && !std::isinf(travel_rep)) ++only_rep;
        const Eigen::Vector3d& f = mdp.forces()[rng() % mdp.forces().size()];
        x = mdp.simulator().Step(graph, x, mdp.action_vertex(), 3.0 * f);
      }
    }
  }
  EXPECT_GT(compared, 500);
  // The two ranges must differ often enough for the comparison to mean something.
  EXPECT_GT(shorter, 20);
  EXPECT_GT(only_rep, 0);
}

TEST(GroupLimits, HeuristicNeverExceedsValueIterationWhenParallelEdgesHaveDifferentLimits) {
  int checked = 0;
  int solved_problems = 0;
  int reached_goal = 0;
  int looser = 0;  // (state, candidate) pairs whose travel the representative's range shortened
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    const Problem p = RandomTwoMemberProblem(seed);
    const BeliefMdp mdp(p);
    SearchGraph graph(mdp);
    const PlanResult vi = SolveValueIteration(graph, Termination().WithMaxExpansions(20000));
    if (vi.status == PlanStatus::kBudgetExhausted) continue;  // too large for the reference
    ++solved_problems;
    const TravelGoal goal{true, mdp.start()[mdp.goal_vertex()].translation(), p.goal.displacement};
    for (std::uint32_t n = 0; n < graph.nodes().size(); ++n) {
      const SearchNode& node = graph.nodes()[n];
      EXPECT_LE(mdp.EvalHeuristic(graph.state(n), node.mask), node.value + 1e-6)
          << "seed " << seed << ", node " << n << ", mask " << node.mask;
      ++checked;
      for (std::size_t k = 0; k < mdp.num_candidates(); ++k) {
        if (!(node.mask & (CandidateMask{1} << k))) continue;
        double travel_all = 0.0;
        double travel_rep = 0.0;
        double rate = 0.0;
        CalcMinTravel(mdp.graphs()[k], graph.state(n), mdp.goal_vertex(), goal, mdp.forces(), &travel_all, &rate);
        CalcMinTravel(mdp.graphs()[k], graph.state(n), mdp.goal_vertex(), goal, mdp.forces(), &travel_rep, &rate,
                      GroupLimits::kRepresentative);
        if (travel_rep < travel_all - 1e-9) ++looser;
      }
    }
    graph.ForgetExpansions();
    const PlanResult lao = SolveLaoStar(graph, Termination());
    EXPECT_EQ(convert::CheckPolicy(p, lao), "") << "seed " << seed;
    EXPECT_NEAR(lao.expected_cost, vi.expected_cost, 1e-6) << "seed " << seed;
    EXPECT_EQ(lao.status, vi.status) << "seed " << seed;
    if (vi.status == PlanStatus::kOptimal) ++reached_goal;
  }
  EXPECT_GE(solved_problems, 45);
  EXPECT_GT(checked, 1000);
  EXPECT_GE(reached_goal, 15);
  EXPECT_GT(looser, 100) << "the representative's range must matter on these problems";
}

TEST(QuantiseInto, CellsAreLlroundOfTheScaledPoseAndEqualCellsHashAlike) {
  // QuantiseInto rounds without llround and reuses a body's quaternion cells
  // across its vertices: the cells must still be llround's, for every vertex,
  // including halves (x.5 cells) and vertices of one body whose rotations
  // differ in the last bit.
  Problem p = testing::SlideProblem(0.0, 0.5);
  p.vertices.push_back(Vertex{"d2", At(0.3, 0, 0), false});
  p.vertices.push_back(Vertex{"d3", At(0.4, 0, 0), false});
  p.candidates[0].edges.push_back(RigidEdge("dd2", "d", "d2"));
  p.candidates[0].edges.push_back(RigidEdge("dd3", "d", "d3"));
  const BeliefMdp mdp(p);
  const double pos_cell = p.options.state_tolerance;
  const double quat_cell = 0.5 * p.options.orientation_tolerance;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::int64_t> cells(mdp.key_size());
  std::vector<std::int64_t> again(mdp.key_size());
  int halves = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    State x = mdp.start();
    Eigen::Matrix3d R = Eigen::AngleAxisd(3.0 * u(rng), RandomUnit(rng)).toRotationMatrix();
    for (std::size_t v = 1; v < x.size(); ++v) {
      x[v].linear() = R;
      for (int i = 0; i < 3; ++i) {
        // Every fourth coordinate exactly half-way between two cells.
        const double c = std::round(200.0 * u(rng)) + (trial % 4 == 0 ? 0.5 : 0.37 * u(rng));
        x[v].translation()[i] = c * pos_cell;
        if (trial % 4 == 0) ++halves;
      }
    }
    // The last vertex's rotation one ulp off in one entry: its own cells.
    if (trial % 2 == 1) x.back().linear()(0, 1) = std::nextafter(R(0, 1), 2.0);
    const std::uint64_t hash = mdp.QuantiseInto(x, cells.data());
    std::size_t at = 0;
    for (std::size_t v = 1; v < x.size(); ++v) {
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(cells[at++], std::llround(x[v].translation()[i] / pos_cell)) << "trial " << trial << ", vertex " << v;
      }
      Eigen::Quaterniond q(x[v].linear());
      if (q.w() < 0.0) q.coeffs() = -q.coeffs();
      for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(cells[at++], std::llround(q.coeffs()[i] / quat_cell)) << "trial " << trial << ", vertex " << v;
      }
    }
    ASSERT_EQ(at, mdp.key_size());
    // A copy of the state (other addresses, the same bits) hashes alike.
    const State copy = x;
    EXPECT_EQ(mdp.QuantiseInto(copy, again.data()), hash);
    EXPECT_EQ(again, cells);
  }
  EXPECT_GT(halves, 1000);
}

}  // namespace
}  // namespace gkplan
