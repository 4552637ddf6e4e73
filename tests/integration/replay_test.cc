// SPDX-License-Identifier: Apache-2.0
// Every recorded request/response pair of tests/integration/recorded, replayed
// with `gkplan replay` against a freshly started gkplan-server.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "proto/convert/convert.h"
#include "proto/convert/policy_check.h"
#include "tests/integration/server_process.h"

namespace gkplan::testing {
namespace {

/// How many pairs tests/integration/record.sh writes: update it with the
/// script, so that a pair that goes missing fails the test.
constexpr int kRecordedPairs = 46;

/// The NAMEs of every NAME.request.json in the recorded directory, sorted.
std::vector<std::string> RecordedNames() {
  std::vector<std::string> names;
  const std::string suffix = ".request.json";
  for (const auto& entry : std::filesystem::directory_iterator(GKPLAN_RECORDED_DIR)) {
    const std::string file = entry.path().filename().string();
    if (file.ends_with(suffix)) names.push_back(file.substr(0, file.size() - suffix.size()));
  }
  std::sort(names.begin(), names.end());
  return names;
}

/// A recorded Plan pair that the server answered OK.
struct RecordedPlan {
  std::string name;
  v1::PlanRequest request;
  v1::PlanResponse response;
};

std::vector<RecordedPlan> RecordedPlans() {
  std::vector<RecordedPlan> plans;
  for (const std::string& name : RecordedNames()) {
    const std::string base = std::string(GKPLAN_RECORDED_DIR) + "/" + name;
    google::protobuf::Struct recorded;
    convert::ParseJson(ReadFile(base + ".response.json"), &recorded, name + ".response.json");
    const auto& fields = recorded.fields();
    if (fields.at("rpc").string_value() != "Plan" || fields.at("code").string_value() != "OK") continue;
    RecordedPlan plan{name, {}, {}};
    convert::ParseJson(ReadFile(base + ".request.json"), &plan.request, name + ".request.json");
    std::string response_json;
    EXPECT_TRUE(google::protobuf::util::MessageToJsonString(fields.at("response"), &response_json).ok());
    convert::ParseJson(response_json, &plan.response, name + ".response.json response");
    plans.push_back(std::move(plan));
  }
  return plans;
}

TEST(Replay, EveryRecordedPolicyIsWellFormed) {
  const std::vector<RecordedPlan> plans = RecordedPlans();
  EXPECT_GE(plans.size(), 20u);
  for (const RecordedPlan& plan : plans) {
    EXPECT_EQ(convert::CheckPolicy(plan.request.problem(), plan.response), "") << plan.name;
  }
}

TEST(Replay, EveryRecordedPlanIsBoundedByExpansionsNotByTheClock) {
  for (const RecordedPlan& plan : RecordedPlans()) {
    const std::uint64_t cap = plan.request.problem().options().max_expansions();
    EXPECT_GT(cap, 0u) << plan.name << ": problem.options.max_expansions unset";
    if (plan.response.status() == v1::BUDGET_EXHAUSTED) {
      EXPECT_EQ(plan.response.stats().expansions(), cap) << plan.name << ": cut before its expansion cap";
    }
  }
}

TEST(Replay, RecordedPairsGetTheRecordedAnswers) {
  const int pairs = static_cast<int>(RecordedNames().size());
  EXPECT_EQ(pairs, kRecordedPairs) << "pairs in " << GKPLAN_RECORDED_DIR
                                   << " (update kRecordedPairs along with record.sh)";
  // Every recorded plan is bounded by its expansion cap (the test above), so
  // the server's clock budget must not cut one: at a sanitizer's speed value
  // iteration on the fridge takes longer than the default 10 s.
  ServerProcess server({"--default-budget-ms", "600000"});
  const ProcessResult result =
      RunProcess({GKPLAN_CLI_BIN, "replay", GKPLAN_RECORDED_DIR, "--server", server.address()});
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("replayed " + std::to_string(pairs) + " pairs: 0 differ"),
            std::string::npos)
      << result.output;
  EXPECT_EQ(server.Stop(), 0);
}

TEST(Replay, ADifferenceIsReportedWithExitOne) {
  TempDir dir;
  const std::string recorded = GKPLAN_RECORDED_DIR;
  std::filesystem::copy_file(recorded + "/drawer-lao.request.json",
                             dir.File("drawer-lao.request.json"));
  std::string response = ReadFile(recorded + "/drawer-lao.response.json");
  const std::string cost = "\"expectedCost\": ";
  const auto at = response.find(cost);
  ASSERT_NE(at, std::string::npos);
  response.insert(at + cost.size(), "1");  // 3.0 -> 13.0, say
  WriteFile(dir.File("drawer-lao.response.json"), response);

  ServerProcess server;
  const ProcessResult result =
      RunProcess({GKPLAN_CLI_BIN, "replay", dir.path(), "--server", server.address()});
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find("DIFF drawer-lao"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("expected_cost: expected 1"), std::string::npos) << result.output;
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace gkplan::testing
