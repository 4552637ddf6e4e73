// SPDX-License-Identifier: Apache-2.0
// The gkplan topics over real Cyclone DDS participants on loopback: every
// type round-trips, the registered type names are ROS 2's, the QoS behaves as
// documented, malformed samples are dropped and the next good one arrives.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <thread>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/topics.h"
#include "tests/unit/robot_bridge/dds_test_support.h"

namespace gkplan::dds {
namespace {

using gkplan::testing::DdsTest;
using gkplan::testing::DropsReach;
using gkplan::testing::kPatience;
using gkplan::testing::Matched;
using ::testing::HasSubstr;

Header MakeHeader(const std::string& frame) { return {Time{1765800000, 123456789}, frame}; }

Pose MakePose(double x) {
  Pose pose;
  pose.position = {x, -0.25, 1.5};
  pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  return pose;
}

Image MakeColorImage() {
  Image image;
  image.header = MakeHeader("camera_optical");
  image.width = 4;
  image.height = 3;
  image.encoding = "bgr8";
  image.step = 16;  // 12 bytes of pixels and 4 of padding per row
  image.data.resize(48);
  for (std::size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<std::uint8_t>(7 * i + 1);
  return image;
}

Observation MakeObservation(const std::string& frame) {
  Observation obs;
  obs.header = MakeHeader(frame);
  for (int i = 0; i < 2; ++i) {
    MarkerObservation m;
    m.vertex_id = "tag" + std::to_string(i + 3);
    m.marker_id = i + 3;
    m.pose = MakePose(0.1 * i);
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) a(r, c) = 0.001 * (r + 1) + 0.0001 * c;
    }
    m.covariance = a * a.transpose();  // symmetric, PSD, off-diagonal entries distinct
    m.covariance(0, 1) = m.covariance(1, 0) = 1e-4 * (i + 1);
    m.visible = i == 0;
    obs.markers.push_back(m);
  }
  return obs;
}

CandidateSet MakeCandidateSet(std::uint64_t seq) {
  return PackCandidateSet(convert::ToProto(MakeScenario("cabinet").problem), MakeHeader("base"), seq);
}

EeCommand MakeCommand(std::uint64_t seq) {
  EeCommand command;
  command.header = MakeHeader("base");
  command.seq = seq;
  command.force = {0.6, -0.8, 0.0};
  command.step = 0.05;
  return command;
}

/// Writes `sent` on T and takes what arrives.
template <class T>
std::optional<typename T::Message> RoundTrip(const Participant& participant, const typename T::Message& sent) {
  Writer<T> writer(participant);
  Reader<T> reader(participant);
  EXPECT_TRUE(Matched(writer, reader));
  writer.Write(sent);
  auto got = reader.Take(kPatience);
  EXPECT_EQ(reader.dropped(), 0u);
  return got;
}

class DdsTopicsTest : public DdsTest {
 protected:
  void SetUp() override {
    DdsTest::SetUp();
    participant_.emplace(Options());
  }
  std::optional<Participant> participant_;
};

TEST_F(DdsTopicsTest, RegisteredTypeNamesAreTheRos2Ones) {
  const Participant& p = *participant_;
  EXPECT_EQ(Topic<ColorImageTopic>(p).type_name(), "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(Topic<DepthImageTopic>(p).type_name(), "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(Topic<CameraInfoTopic>(p).type_name(), "sensor_msgs::msg::dds_::CameraInfo_");
  EXPECT_EQ(Topic<CameraPoseTopic>(p).type_name(), "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_EQ(Topic<ObservationTopic>(p).type_name(), "gkplan_msgs::msg::dds_::Observation_");
  EXPECT_EQ(Topic<CandidatesTopic>(p).type_name(), "gkplan_msgs::msg::dds_::CandidateSet_");
  EXPECT_EQ(Topic<EeCommandTopic>(p).type_name(), "gkplan_msgs::msg::dds_::EeCommand_");
  EXPECT_EQ(Topic<EeStateTopic>(p).type_name(), "gkplan_msgs::msg::dds_::EeState_");
  EXPECT_EQ(Topic<EpisodeStatusTopic>(p).type_name(), "gkplan_msgs::msg::dds_::EpisodeStatus_");
  // The listing's names are the registered ones.
  ForEachTopic([&](auto tag) {
    using T = typename decltype(tag)::type;
    EXPECT_EQ(Topic<T>(p).type_name(), T::kTypeName) << T::kName;
  });
}

TEST_F(DdsTopicsTest, TopicNamesFollowTheRos2Mapping) {
  ForEachTopic([](auto tag) {
    using T = typename decltype(tag)::type;
    EXPECT_THAT(std::string(T::kName), ::testing::StartsWith("rt/gkplan/"));
  });
  EXPECT_STREQ(ColorImageTopic::kName, "rt/gkplan/camera/color/image_raw");
  EXPECT_STREQ(DepthImageTopic::kName, "rt/gkplan/camera/depth/image_raw");
  EXPECT_STREQ(CameraInfoTopic::kName, "rt/gkplan/camera/color/camera_info");
}

TEST_F(DdsTopicsTest, ColorImageRoundTrips) {
  const Image sent = MakeColorImage();
  EXPECT_EQ(RoundTrip<ColorImageTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, DepthImageRoundTrips) {
  Image sent;
  sent.header = MakeHeader("camera_optical");
  sent.width = 2;
  sent.height = 2;
  sent.encoding = "16UC1";
  sent.step = 4;
  sent.data = {0xe8, 0x03, 0x00, 0x00, 0xff, 0xff, 0x34, 0x12};  // 1000 mm, none, 65535 mm, 4660 mm
  EXPECT_EQ(RoundTrip<DepthImageTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, CameraInfoRoundTrips) {
  CameraInfo sent;
  sent.header = MakeHeader("camera_optical");
  sent.width = 640;
  sent.height = 480;
  sent.d = {0.1, -0.2, 0.001, 0.002, 0.03};
  sent.k = {525, 0, 319.5, 0, 526, 239.5, 0, 0, 1};
  sent.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  sent.p = {525, 0, 319.5, 0, 0, 526, 239.5, 0, 0, 0, 1, 0};
  sent.binning_x = 2;
  sent.binning_y = 3;
  sent.roi = {10, 20, 100, 200, true};
  EXPECT_EQ(RoundTrip<CameraInfoTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, CameraPoseRoundTrips) {
  const PoseStamped sent{MakeHeader("base"), MakePose(0.7)};
  EXPECT_EQ(RoundTrip<CameraPoseTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, ObservationRoundTrips) {
  const Observation sent = MakeObservation("base");
  EXPECT_EQ(RoundTrip<ObservationTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, CandidateSetRoundTripsAndUnpacksToTheProblem) {
  const CandidateSet sent = MakeCandidateSet(7);
  const auto got = RoundTrip<CandidatesTopic>(*participant_, sent);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, sent);
  const v1::PlanningProblem want = convert::ToProto(MakeScenario("cabinet").problem);
  EXPECT_EQ(UnpackProblem(*got).SerializeAsString(), want.SerializeAsString());
}

TEST_F(DdsTopicsTest, EeCommandRoundTrips) {
  const EeCommand sent = MakeCommand(42);
  EXPECT_EQ(RoundTrip<EeCommandTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, EeStateRoundTrips) {
  EeState sent;
  sent.header = MakeHeader("base");
  sent.command_seq = 41;
  sent.hand_pose = MakePose(0.55);
  sent.grasped = true;
  sent.settled = true;
  EXPECT_EQ(RoundTrip<EeStateTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, EpisodeStatusRoundTrips) {
  EpisodeStatus sent;
  sent.header = MakeHeader("base");
  sent.state = EpisodeState::kReplanning;
  sent.step = 3;
  sent.replans = 1;
  sent.candidate_names = {"left-hinge", "right-hinge", "drawer"};
  sent.belief = {0.25, 0.75, 0.0};
  sent.last_action = 12;
  sent.last_force = {0, 0, -1};
  sent.message = "observation disagrees with the policy at tag3";
  sent.done = false;
  EXPECT_EQ(RoundTrip<EpisodeStatusTopic>(*participant_, sent), sent);
}

TEST_F(DdsTopicsTest, LateJoiningReaderGetsTheLastCandidateSet) {
  Writer<CandidatesTopic> writer(*participant_);
  writer.Write(MakeCandidateSet(1));
  writer.Write(MakeCandidateSet(2));
  // The reader joins after both were written (transient-local, keep-last 1).
  Reader<CandidatesTopic> reader(*participant_);
  const auto got = reader.Take(kPatience);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->seq, 2u);
  EXPECT_FALSE(reader.Take());
}

TEST_F(DdsTopicsTest, ReliableCommandsAllArriveInOrderWhenTheReaderIsSlow) {
  Writer<EeCommandTopic> writer(*participant_);
  Reader<EeCommandTopic> reader(*participant_);
  ASSERT_TRUE(Matched(writer, reader));
  constexpr int kCommands = 200;  // below kStreamDepth, far above keep-last 1
  static_assert(kCommands <= kStreamDepth);
  for (int i = 1; i <= kCommands; ++i) writer.Write(MakeCommand(static_cast<std::uint64_t>(i)));
  for (int i = 1; i <= kCommands; ++i) {
    const auto got = reader.Take(kPatience);
    ASSERT_TRUE(got) << "command " << i << " lost";
    EXPECT_EQ(got->seq, static_cast<std::uint64_t>(i));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));  // a slow reader
  }
  EXPECT_FALSE(reader.Take());
}

TEST_F(DdsTopicsTest, SensorStreamKeepsOnlyTheNewestSampleForASlowReader) {
  Writer<ObservationTopic> writer(*participant_);
  Reader<ObservationTopic> reader(*participant_);
  ASSERT_TRUE(Matched(writer, reader));
  for (int i = 1; i <= 20; ++i) writer.Write(MakeObservation("frame" + std::to_string(i)));
  const auto got = reader.Take(kPatience);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->header.frame_id, "frame20");
  EXPECT_FALSE(reader.Take());
}

TEST_F(DdsTopicsTest, MalformedImagesAreDroppedAndTheNextGoodOneArrives) {
  Writer<ColorImageTopic> writer(*participant_);
  Reader<ColorImageTopic> reader(*participant_);
  ASSERT_TRUE(Matched(writer, reader));
  Image truncated = MakeColorImage();
  truncated.data.resize(truncated.data.size() - 5);
  EXPECT_THAT(Validate(truncated).value_or(""), HasSubstr("data: 43 bytes: expected height × step = 3 × 16 = 48"));
  writer.Write(truncated);
  ASSERT_TRUE(DropsReach(reader, 1));
  Image unknown = MakeColorImage();
  unknown.encoding = "yuv422";
  writer.Write(unknown);
  ASSERT_TRUE(DropsReach(reader, 2));
  Image short_step = MakeColorImage();
  short_step.step = 11;
  short_step.data.resize(33);
  writer.Write(short_step);
  ASSERT_TRUE(DropsReach(reader, 3));
  const Image good = MakeColorImage();
  writer.Write(good);
  EXPECT_EQ(reader.Take(kPatience), good);
  EXPECT_EQ(reader.dropped(), 3u);
}

TEST_F(DdsTopicsTest, CandidateSetsWithGarbageOrDisagreeingFieldsAreDropped) {
  Writer<CandidatesTopic> writer(*participant_);
  Reader<CandidatesTopic> reader(*participant_);
  ASSERT_TRUE(Matched(writer, reader));
  CandidateSet garbage = MakeCandidateSet(1);
  garbage.problem = "\xff\xff\xff\xff\xff garbage";
  EXPECT_THAT(Validate(garbage).value_or(""), HasSubstr("not a gkplan.v1.PlanningProblem"));
  writer.Write(garbage);
  ASSERT_TRUE(DropsReach(reader, 1));
  CandidateSet renamed = MakeCandidateSet(2);
  renamed.candidate_names[0] = "not-the-problem's";
  writer.Write(renamed);
  ASSERT_TRUE(DropsReach(reader, 2));
  const CandidateSet good = MakeCandidateSet(3);
  writer.Write(good);
  EXPECT_EQ(reader.Take(kPatience), good);
}

TEST_F(DdsTopicsTest, ObservationsWithNanPosesOrRepeatedVerticesAreDropped) {
  Writer<ObservationTopic> writer(*participant_);
  Reader<ObservationTopic> reader(*participant_);
  ASSERT_TRUE(Matched(writer, reader));
  Observation nan = MakeObservation("base");
  nan.markers[1].pose.position.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(Validate(nan).value_or(""), HasSubstr("markers[1].pose.position.y: nan: expected a finite number"));
  writer.Write(nan);
  ASSERT_TRUE(DropsReach(reader, 1));
  Observation repeated = MakeObservation("base");
  repeated.markers[1].vertex_id = repeated.markers[0].vertex_id;
  writer.Write(repeated);
  ASSERT_TRUE(DropsReach(reader, 2));
  const Observation good = MakeObservation("base");
  writer.Write(good);
  EXPECT_EQ(reader.Take(kPatience), good);
}

TEST_F(DdsTopicsTest, CommandsAndStatusWithBadFieldsAreDroppedInOrder) {
  Writer<EeCommandTopic> commands(*participant_);
  Reader<EeCommandTopic> command_reader(*participant_);
  ASSERT_TRUE(Matched(commands, command_reader));
  EeCommand no_step = MakeCommand(1);
  no_step.step = 0.0;
  commands.Write(no_step);
  commands.Write(MakeCommand(2));
  const auto command = command_reader.Take(kPatience);
  ASSERT_TRUE(command);
  EXPECT_EQ(command->seq, 2u);
  EXPECT_EQ(command_reader.dropped(), 1u);

  Writer<EpisodeStatusTopic> status(*participant_);
  Reader<EpisodeStatusTopic> status_reader(*participant_);
  ASSERT_TRUE(Matched(status, status_reader));
  EpisodeStatus unknown_state;
  unknown_state.state = static_cast<EpisodeState>(9);  // as a foreign publisher might send
  status.Write(unknown_state);
  EpisodeStatus bad_belief;
  bad_belief.candidate_names = {"a", "b"};
  bad_belief.belief = {0.5};
  status.Write(bad_belief);
  EpisodeStatus good;
  good.state = EpisodeState::kSucceeded;
  good.done = true;
  status.Write(good);
  EXPECT_EQ(status_reader.Take(kPatience), good);
  EXPECT_EQ(status_reader.dropped(), 2u);
}

TEST_F(DdsTopicsTest, WaitForReadersSaysNoWhenNoneComes) {
  Writer<EeStateTopic> writer(*participant_);
  EXPECT_FALSE(writer.WaitForReaders(1, std::chrono::milliseconds(50)));
  EXPECT_EQ(writer.matched_readers(), 0);
}

}  // namespace
}  // namespace gkplan::dds
