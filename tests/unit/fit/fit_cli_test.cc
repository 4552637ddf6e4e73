// SPDX-License-Identifier: Apache-2.0
// `gkplan fit-model`, run as a real process on the real TUM tracks and on bad files.
#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "tests/unit/client/run_process.h"

namespace gkplan {
namespace {

using ::testing::HasSubstr;
using testing::ReadFile;
using testing::RunProcess;
using testing::WriteFile;

const std::string kData = GKPLAN_TEST_DATA;

class FitCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "gkplan_fit_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  testing::ProcessResult Fit(const std::vector<std::string>& args) {
    return RunProcess(GKPLAN_CLI_PATH, args, dir_);
  }
  std::string dir_;
};

google::protobuf::Struct Parse(const std::string& json) {
  google::protobuf::Struct s;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &s).ok()) << json;
  return s;
}

TEST_F(FitCliTest, TheDoorTrackPrintsARevoluteAxisAndEveryModelsBic) {
  const auto run = Fit({"fit-model", "--track", kData + "/articulation/tracking-1.log"});
  ASSERT_EQ(run.code, 0) << run.err;
  const google::protobuf::Struct out = Parse(run.out);
  EXPECT_EQ(out.fields().at("model").string_value(), "REVOLUTE");
  const auto& axis = out.fields().at("axis").struct_value().fields();
  ASSERT_EQ(axis.at("direction").list_value().values_size(), 3);
  ASSERT_EQ(axis.at("point").list_value().values_size(), 3);
  const auto& range = out.fields().at("range").list_value();
  ASSERT_EQ(range.values_size(), 2);
  EXPECT_LT(range.values(0).number_value(), range.values(1).number_value());
  EXPECT_GT(out.fields().at("inliers").number_value(), 0.5);
  const auto& models = out.fields().at("models").list_value();
  ASSERT_EQ(models.values_size(), 3);
  double best = 1e300;
  std::string best_name;
  for (const auto& m : models.values()) {
    const auto& f = m.struct_value().fields();
    EXPECT_TRUE(f.contains("log_likelihood"));
    EXPECT_TRUE(f.contains("noise"));
    if (f.at("bic").number_value() < best) {
      best = f.at("bic").number_value();
      best_name = f.at("model").string_value();
    }
  }
  EXPECT_EQ(best_name, "REVOLUTE") << "the model printed is the lowest BIC";
}

TEST_F(FitCliTest, TheDrawerTrackIsPrismaticAndGoesToOut) {
  const std::string out = dir_ + "/fit.json";
  const auto run = Fit({"fit-model", "--track", kData + "/articulation/drawer.txt", "--format", "xyzq", "--out", out});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(Parse(ReadFile(out)).fields().at("model").string_value(), "PRISMATIC");
}

TEST_F(FitCliTest, BadFilesExitTwoNamingTheLine) {
  const std::string bad = dir_ + "/bad.txt";
  WriteFile(bad, "0.1 0.2 0.3\n0.1 0.2\n");
  auto run = Fit({"fit-model", "--track", bad});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("bad.txt: line 2: 2 columns, the first row has 3"));

  WriteFile(bad, "0.1 0.2 0.3\n0.1 nan 0.3\n");
  run = Fit({"fit-model", "--track", bad});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("bad.txt: line 2: \"nan\" is not a finite number"));

  WriteFile(bad, "");
  run = Fit({"fit-model", "--track", bad});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("bad.txt: no rows"));

  WriteFile(bad, "0 0 0\n\n0.1 0 0\n");
  run = Fit({"fit-model", "--track", bad});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("bad.txt: line 3: track: 2 rows (expected at least 3"));

  run = Fit({"fit-model", "--track", dir_ + "/missing.txt"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("missing.txt"));
}

}  // namespace
}  // namespace gkplan
