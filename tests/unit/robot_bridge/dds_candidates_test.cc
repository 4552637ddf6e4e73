// SPDX-License-Identifier: Apache-2.0
// A planning problem in and out of a CandidateSet (no DDS needed).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/gkgraph/types.h"
#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"

namespace gkplan::dds {
namespace {

using ::testing::HasSubstr;

v1::PlanningProblem CabinetProblem() { return convert::ToProto(MakeScenario("cabinet").problem); }

std::string UnpackError(const CandidateSet& set) {
  try {
    UnpackProblem(set);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CandidateSetTest, PackCarriesNamesAndUniformPriorAndUnpacksToTheSameProblem) {
  v1::PlanningProblem problem = CabinetProblem();
  problem.clear_belief();
  const CandidateSet set = PackCandidateSet(problem, {Time{5, 6}, "base"}, 9);
  EXPECT_EQ(set.seq, 9u);
  EXPECT_EQ(set.header.frame_id, "base");
  ASSERT_EQ(set.candidate_names.size(), static_cast<std::size_t>(problem.candidates_size()));
  ASSERT_GT(problem.candidates_size(), 1);
  for (int i = 0; i < problem.candidates_size(); ++i) {
    EXPECT_EQ(set.candidate_names[static_cast<std::size_t>(i)], problem.candidates(i).name());
    EXPECT_DOUBLE_EQ(set.prior[static_cast<std::size_t>(i)], 1.0 / problem.candidates_size());
  }
  EXPECT_EQ(UnpackProblem(set).SerializeAsString(), problem.SerializeAsString());
  EXPECT_EQ(Validate(set), std::nullopt);
}

TEST(CandidateSetTest, PackCarriesAnExplicitBelief) {
  v1::PlanningProblem problem = CabinetProblem();
  problem.clear_belief();
  for (int i = 0; i < problem.candidates_size(); ++i) problem.add_belief(i == 0 ? 1.0 : 0.0);
  const CandidateSet set = PackCandidateSet(problem, {}, 1);
  EXPECT_EQ(set.prior[0], 1.0);
  EXPECT_EQ(set.prior[1], 0.0);
}

TEST(CandidateSetTest, PackRejectsAProblemConvertRejectsWithItsFieldPath) {
  v1::PlanningProblem problem = CabinetProblem();
  problem.mutable_candidates(1)->mutable_edges(0)->set_to("no-such-vertex");
  try {
    PackCandidateSet(problem, {}, 1);
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("problem.candidates[1].edges[0]"));
    EXPECT_THAT(e.what(), HasSubstr("no-such-vertex"));
  }
}

TEST(CandidateSetTest, GarbageBytesAreAClearErrorNotACrash) {
  CandidateSet set = PackCandidateSet(CabinetProblem(), {}, 1);
  set.problem = std::string("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff", 11);
  EXPECT_EQ(UnpackError(set), "problem: 11 bytes: not a gkplan.v1.PlanningProblem (protobuf decoding failed)");
  set.problem = set.problem.substr(0, 3);
  EXPECT_THAT(UnpackError(set), HasSubstr("problem: 3 bytes"));
}

TEST(CandidateSetTest, TruncatedProblemIsRejected) {
  CandidateSet set = PackCandidateSet(CabinetProblem(), {}, 1);
  set.problem.resize(set.problem.size() / 2);
  EXPECT_THAT(UnpackError(set), HasSubstr("problem"));
  EXPECT_NE(Validate(set), std::nullopt);
}

TEST(CandidateSetTest, NamesOrPriorThatDisagreeWithTheProblemAreNamed) {
  const v1::PlanningProblem problem = CabinetProblem();
  CandidateSet renamed = PackCandidateSet(problem, {}, 1);
  renamed.candidate_names[1] = "b";
  EXPECT_EQ(UnpackError(renamed), "candidate_names[1]: \"b\": expected \"" + problem.candidates(1).name() +
                                      "\" (problem.candidates[1].name)");
  CandidateSet missing = PackCandidateSet(problem, {}, 1);
  missing.candidate_names.pop_back();
  missing.prior.pop_back();
  EXPECT_THAT(UnpackError(missing), HasSubstr("candidate_names: "));
  CandidateSet skewed = PackCandidateSet(problem, {}, 1);
  skewed.prior[0] += 0.1;
  skewed.prior[1] -= 0.1;
  EXPECT_THAT(UnpackError(skewed), HasSubstr("prior[0]: "));
  EXPECT_THAT(UnpackError(skewed), HasSubstr("(the problem's belief)"));
  CandidateSet unnormalised = PackCandidateSet(problem, {}, 1);
  unnormalised.prior[0] += 0.5;
  EXPECT_THAT(Validate(unnormalised).value_or(""), HasSubstr("prior: sums to"));
}

}  // namespace
}  // namespace gkplan::dds
