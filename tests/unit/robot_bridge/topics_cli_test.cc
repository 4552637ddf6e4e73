// SPDX-License-Identifier: Apache-2.0
// `gkplan topics` as a real process, reading what this test writes over
// Cyclone DDS on loopback.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <thread>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/topics.h"
#include "tests/unit/client/run_process.h"
#include "tests/unit/robot_bridge/dds_test_support.h"

namespace gkplan::dds {
namespace {

using gkplan::testing::DdsTest;
using gkplan::testing::kPatience;
using gkplan::testing::ProcessResult;
using gkplan::testing::ReadFile;
using gkplan::testing::TestDomainId;
using ::testing::HasSubstr;
namespace pb = google::protobuf;

/// `gkplan args...` started in the background, its output in `dir`. Killed
/// (SIGKILL, this one process) if the test ends before it does.
class Child : public gkplan::testing::BackgroundProcess {
 public:
  Child(const std::vector<std::string>& args, const std::string& dir) : BackgroundProcess(GKPLAN_CLI_PATH, args, dir) {}
};

std::vector<pb::Struct> JsonLines(const std::string& text) {
  std::vector<pb::Struct> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    pb::Struct s;
    const auto status = pb::util::JsonStringToMessage(line, &s);
    EXPECT_TRUE(status.ok()) << "not JSON: " << line;
    lines.push_back(s);
  }
  return lines;
}

const pb::Value& Field(const pb::Struct& s, const std::string& key) {
  static const pb::Value kMissing;
  const auto it = s.fields().find(key);
  if (it == s.fields().end()) {
    ADD_FAILURE() << "no field " << key;
    return kMissing;
  }
  return it->second;
}

class TopicsCliTest : public DdsTest {
 protected:
  void SetUp() override {
    DdsTest::SetUp();
    dir_ = ::testing::TempDir() + "gkplan-topics-" + std::to_string(getpid());
    std::filesystem::create_directories(dir_);
    participant_.emplace(Options());
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::vector<std::string> Echo(const std::string& topic, std::vector<std::string> extra) const {
    std::vector<std::string> args{"topics", "echo", topic, "--domain", std::to_string(TestDomainId())};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  std::string dir_;
  std::optional<Participant> participant_;
};

TEST_F(TopicsCliTest, ListNamesEveryTopicWithItsTypeAndQos) {
  const ProcessResult run = gkplan::testing::RunProcess(GKPLAN_CLI_PATH, {"topics", "list"}, dir_);
  ASSERT_EQ(run.code, 0) << run.err;
  int lines = 0;
  ForEachTopic([&](auto tag) {
    using T = typename decltype(tag)::type;
    ++lines;
    EXPECT_THAT(run.out, ::testing::ContainsRegex(std::string(T::kName) + " +" + T::kTypeName + " +" +
                                                  DescribeQos(T::kQos)));
  });
  EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), lines);
}

TEST_F(TopicsCliTest, EchoPrintsEachCommandAsOneJsonLineAndStopsAfterCount) {
  Child echo(Echo(EeCommandTopic::kName, {"--count", "3", "--timeout", "60"}), dir_);
  Writer<EeCommandTopic> writer(*participant_);
  ASSERT_TRUE(writer.WaitForReaders(1, kPatience));
  for (int i = 1; i <= 4; ++i) {
    EeCommand command;
    command.header = {Time{100, 5}, "base"};
    command.seq = static_cast<std::uint64_t>(i);
    command.force = {0.0, 0.5 * i, -1.0};
    command.step = 0.02;
    writer.Write(command);
  }
  const ProcessResult run = echo.Wait();
  ASSERT_EQ(run.code, 0) << run.err;
  // Keys sorted at every level, so that every line reads the same way.
  EXPECT_EQ(run.out.substr(0, run.out.find('\n')),
            R"({"force":{"x":0,"y":0.5,"z":-1},"frame_id":"base","seq":1,"stamp":{"nanosec":5,"sec":100},)"
            R"("step":0.02,"topic":"rt/gkplan/ee_command"})");
  const auto lines = JsonLines(run.out);
  ASSERT_EQ(lines.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const pb::Struct& line = lines[static_cast<std::size_t>(i)];
    EXPECT_EQ(Field(line, "topic").string_value(), "rt/gkplan/ee_command");
    EXPECT_EQ(Field(line, "seq").number_value(), i + 1);
    EXPECT_EQ(Field(line, "step").number_value(), 0.02);
    EXPECT_EQ(Field(line, "frame_id").string_value(), "base");
    EXPECT_EQ(Field(Field(line, "stamp").struct_value(), "sec").number_value(), 100);
    EXPECT_EQ(Field(Field(line, "force").struct_value(), "y").number_value(), 0.5 * (i + 1));
  }
}

TEST_F(TopicsCliTest, EchoSummarisesImagesInsteadOfPrintingPixels) {
  Child echo(Echo(ColorImageTopic::kName, {"--count", "1", "--timeout", "60"}), dir_);
  Writer<ColorImageTopic> writer(*participant_);
  ASSERT_TRUE(writer.WaitForReaders(1, kPatience));
  Image image;
  image.header = {Time{7, 8}, "camera_optical"};
  image.width = 64;
  image.height = 48;
  image.encoding = "rgb8";
  image.step = 192;
  image.data.assign(192 * 48, 200);
  // Best-effort: a sample sent before the echo has discovered this writer is
  // lost, so send until it has one.
  const auto deadline = std::chrono::steady_clock::now() + kPatience;
  while (!echo.Exited() && std::chrono::steady_clock::now() < deadline) {
    writer.Write(image);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const ProcessResult run = echo.Wait();
  ASSERT_EQ(run.code, 0) << run.err;
  const auto lines = JsonLines(run.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(Field(lines[0], "width").number_value(), 64);
  EXPECT_EQ(Field(lines[0], "height").number_value(), 48);
  EXPECT_EQ(Field(lines[0], "encoding").string_value(), "rgb8");
  EXPECT_EQ(Field(lines[0], "bytes").number_value(), 192 * 48);
  EXPECT_EQ(Field(lines[0], "frame_id").string_value(), "camera_optical");
  EXPECT_EQ(lines[0].fields().count("data"), 0u);
  EXPECT_LT(run.out.size(), 400u);
}

TEST_F(TopicsCliTest, EchoStartedLateGetsTheLastCandidateSetWithItsProblem) {
  const v1::PlanningProblem problem = convert::ToProto(MakeScenario("drawer").problem);
  Writer<CandidatesTopic> writer(*participant_);
  writer.Write(PackCandidateSet(problem, {Time{9, 0}, "base"}, 11));
  writer.Write(PackCandidateSet(problem, {Time{9, 1}, "base"}, 12));
  Child echo(Echo(CandidatesTopic::kName, {"--count", "1", "--timeout", "60"}), dir_);
  const ProcessResult run = echo.Wait();
  ASSERT_EQ(run.code, 0) << run.err;
  const auto lines = JsonLines(run.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(Field(lines[0], "seq").number_value(), 12);
  const auto& names = Field(lines[0], "candidate_names").list_value();
  ASSERT_EQ(names.values_size(), problem.candidates_size());
  EXPECT_EQ(names.values(0).string_value(), problem.candidates(0).name());
  EXPECT_EQ(Field(lines[0], "prior").list_value().values_size(), problem.candidates_size());
  const pb::Struct& echoed = Field(lines[0], "problem").struct_value();
  EXPECT_EQ(Field(echoed, "candidates").list_value().values_size(), problem.candidates_size());
  EXPECT_EQ(Field(echoed, "vertices").list_value().values_size(), problem.vertices_size());
}

TEST_F(TopicsCliTest, EchoSkipsMalformedSamplesAndSaysSoOnStderr) {
  Child echo(Echo(EeCommandTopic::kName, {"--count", "1", "--timeout", "60"}), dir_);
  Writer<EeCommandTopic> writer(*participant_);
  ASSERT_TRUE(writer.WaitForReaders(1, kPatience));
  EeCommand bad;
  bad.seq = 1;
  bad.step = -0.5;
  writer.Write(bad);
  EeCommand good;
  good.seq = 2;
  writer.Write(good);
  const ProcessResult run = echo.Wait();
  ASSERT_EQ(run.code, 0) << run.err;
  const auto lines = JsonLines(run.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(Field(lines[0], "seq").number_value(), 2);
  EXPECT_THAT(run.err, HasSubstr("rt/gkplan/ee_command: dropped a sample: step: -0.5: expected a finite number > 0"));
}

TEST_F(TopicsCliTest, EchoTimesOutCleanlyWhenNothingIsWritten) {
  Child echo(Echo(EeStateTopic::kName, {"--timeout", "0.3"}), dir_);
  const ProcessResult run = echo.Wait();
  EXPECT_TRUE(run.exited);
  EXPECT_EQ(run.code, 1);
  EXPECT_EQ(run.out, "");
  EXPECT_EQ(run.err, "no sample on rt/gkplan/ee_state within 0.3 s (0 received)\n");
}

TEST_F(TopicsCliTest, EchoOfAnUnknownTopicListsTheKnownOnes) {
  Child echo(Echo("rt/gkplan/nope", {}), dir_);
  const ProcessResult run = echo.Wait();
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("topic: \"rt/gkplan/nope\": not a gkplan topic; known: "));
  EXPECT_THAT(run.err, HasSubstr("rt/gkplan/camera/color/image_raw"));
  EXPECT_THAT(run.err, HasSubstr("rt/gkplan/episode/status"));
}

TEST_F(TopicsCliTest, EchoRejectsADomainAbove232) {
  const ProcessResult run = gkplan::testing::RunProcess(
      GKPLAN_CLI_PATH, {"topics", "echo", EeStateTopic::kName, "--domain", "300"}, dir_);
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("--domain"));
}

}  // namespace
}  // namespace gkplan::dds
