// SPDX-License-Identifier: Apache-2.0
// TrueCandidateByAxis (robot_bridge/executive/true_candidate.h): the true
// candidate by its door joint, latched as the truth is, on the bundled
// scenarios' worlds.
#include "robot_bridge/executive/true_candidate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>

#include "core/scenarios/scenarios.h"

namespace gkplan::executive {
namespace {

/// `latched` without its latch: every mode with a condition dropped, the
/// name without "latched-".
Mechanism Unlatched(const Mechanism& latched) {
  Mechanism m = latched;
  m.name = "plain-" + m.name;
  for (Edge& e : m.edges) {
    e.modes.erase(std::remove_if(e.modes.begin(), e.modes.end(), [](const EdgeMode& mode) { return !mode.when.empty(); }),
                  e.modes.end());
  }
  return m;
}

/// `plain` held by a latch on `handle` (an edge id of it): its articulated
/// edges rigid until the handle's coordinate passes 0.5 rad.
Mechanism Latched(const Mechanism& plain, const std::string& handle) {
  Mechanism m = plain;
  m.name = "latched-" + m.name;
  for (Edge& e : m.edges) {
    if (e.id == handle) continue;
    const bool articulated = std::any_of(e.modes.begin(), e.modes.end(),
                                         [](const EdgeMode& mode) { return mode.joint.type != JointType::kRigid; });
    if (articulated) e.modes.insert(e.modes.begin(), EdgeMode{{Condition{handle, -3.0, 0.5}}, Joint{}});
  }
  return m;
}

TEST(TrueCandidateByAxisTest, TheLatchedDoorsTruthIsItsLatchedCandidateNotThePlainOneOnTheSameHinge) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const Scenario s = MakeScenario("latched-door", seed);
    const WorldSpec world = MakeWorld(s);
    Problem p = s.problem;
    // The plain hinges first: a match by the hinge's axis alone would take them.
    std::vector<Mechanism> candidates;
    for (const Mechanism& m : s.problem.candidates) candidates.push_back(Unlatched(m));
    for (const Mechanism& m : s.problem.candidates) candidates.push_back(m);
    p.candidates = candidates;
    EXPECT_EQ(TrueCandidateByAxis(world, p), s.problem.candidates[s.truth].name) << "seed " << seed;
    EXPECT_TRUE(IsLatched(world.truth));

    p.candidates.resize(s.problem.candidates.size());  // the plain ones only
    EXPECT_EQ(TrueCandidateByAxis(world, p), "") << "seed " << seed << ": a plain hinge is not a latched truth";
  }
}

TEST(TrueCandidateByAxisTest, APlainCabinetsTruthIsThePlainCandidateNotItsLatchedVariant) {
  for (std::uint64_t seed : {1u, 2u}) {
    const Scenario s = MakeScenario("cabinet", seed);
    const WorldSpec world = MakeWorld(s);
    const Mechanism& truth = s.problem.candidates[s.truth];
    // A rigid edge of the candidates stands in for a handle the latch reads.
    const auto rigid = std::find_if(truth.edges.begin(), truth.edges.end(), [](const Edge& e) {
      return std::all_of(e.modes.begin(), e.modes.end(),
                         [](const EdgeMode& mode) { return mode.joint.type == JointType::kRigid; });
    });
    ASSERT_NE(rigid, truth.edges.end());
    Problem p = s.problem;
    std::vector<Mechanism> candidates;
    for (const Mechanism& m : s.problem.candidates) candidates.push_back(Latched(m, rigid->id));
    for (const Mechanism& m : s.problem.candidates) candidates.push_back(m);
    p.candidates = candidates;
    EXPECT_EQ(TrueCandidateByAxis(world, p), truth.name) << "seed " << seed;
    EXPECT_FALSE(IsLatched(world.truth));
  }
}

TEST(TrueCandidateByAxisTest, ALockedTruthIsTheAllRigidCandidateAndAnOpenableOneNeverIs) {
  int locked = 0, openable = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
    const WorldSpec world = MakeWorld(s);
    const std::string found = TrueCandidateByAxis(world, s.problem);
    EXPECT_EQ(found, s.problem.candidates[s.truth].name) << "seed " << seed;
    if (s.problem.candidates[s.truth].name == "locked") {
      ++locked;
      EXPECT_FALSE(DoorAxis(world.truth, world.vertices).has_value());
    } else {
      ++openable;
      EXPECT_NE(found, "locked");
    }
  }
  EXPECT_GT(locked, 0) << "no seed drew the locked truth";
  EXPECT_GT(openable, 0);
}

}  // namespace
}  // namespace gkplan::executive
