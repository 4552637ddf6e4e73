// SPDX-License-Identifier: Apache-2.0
// Every recorded request/response pair of tests/integration/recorded, replayed
// with `gkplan replay` against a freshly started gkplan-server.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/integration/server_process.h"

namespace gkplan::testing {
namespace {

TEST(Replay, RecordedPairsGetTheRecordedAnswers) {
  int pairs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(GKPLAN_RECORDED_DIR)) {
    if (entry.path().string().ends_with(".request.json")) ++pairs;
  }
  EXPECT_GE(pairs, 25);
  ServerProcess server;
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
