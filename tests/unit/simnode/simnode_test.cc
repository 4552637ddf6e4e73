// SPDX-License-Identifier: Apache-2.0
// gkplan-simworld as a real process on real Cyclone DDS (loopback, a domain of
// this test process's own): what it publishes, how commands move the object
// against the kinematic model of the true mechanism, bad commands and input,
// domains, and shutdown.
#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <thread>

#include "core/gkgraph/gkgraph.h"
#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "core/sim/simulator.h"
#include "proto/convert/convert.h"
#include "proto/convert/world.h"
#include "robot_bridge/dds/image.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/simworld/node.h"
#include "robot_bridge/simworld/world.h"
#include "tests/unit/client/run_process.h"
#include "tests/unit/robot_bridge/dds_test_support.h"

namespace gkplan::simworld {
namespace {

using gkplan::testing::DdsTest;
using gkplan::testing::kPatience;
using gkplan::testing::ProcessResult;
using gkplan::testing::ReadFile;
using gkplan::testing::RunProcess;
using gkplan::testing::TestDomainId;
using ::testing::HasSubstr;
namespace pb = google::protobuf;
using Clock = std::chrono::steady_clock;

constexpr double kSmallStep = 0.02;  // [m]
constexpr double kPerStep = 0.005;   // [m] agreement with the kinematic SIM per small step

/// A second domain for this process, never TestDomainId().
std::uint32_t OtherDomainId() {
  static const std::uint32_t id = gkplan::dds::ReserveDomainId(10);
  return id;
}

/// gkplan-simworld running in the background (killed if a test ends first).
class Node : public gkplan::testing::BackgroundProcess {
 public:
  Node(std::vector<std::string> args, const std::string& dir)
      : BackgroundProcess(GKPLAN_SIMWORLD_PATH, std::move(args), dir) {}
  /// SIGTERM, then the exit (SIGKILL after kPatience); `*seconds` it took.
  ProcessResult Terminate(double* seconds = nullptr) { return Stop(SIGTERM, kPatience, seconds); }
};

/// One line of a truth log.
struct TruthLine {
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0;
  State x;
  std::vector<std::string> ids;
};

std::vector<TruthLine> ReadTruthLog(const std::string& path) {
  std::vector<TruthLine> lines;
  std::istringstream in(ReadFile(path));
  for (std::string text; std::getline(in, text);) {
    pb::Struct s;
    EXPECT_TRUE(pb::util::JsonStringToMessage(text, &s).ok()) << "not JSON: " << text;
    TruthLine line;
    line.seq = static_cast<std::uint64_t>(s.fields().at("seq").number_value());
    const auto& stamp = s.fields().at("stamp").struct_value().fields();
    line.stamp_ns = dds::Time{static_cast<std::int32_t>(stamp.at("sec").number_value()),
                              static_cast<std::uint32_t>(stamp.at("nanosec").number_value())}
                        .nanoseconds();
    for (const pb::Value& v : s.fields().at("vertices").list_value().values()) {
      const auto& f = v.struct_value().fields();
      const auto& p = f.at("position").list_value().values();
      const auto& q = f.at("orientation").list_value().values();
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = Eigen::Vector3d(p[0].number_value(), p[1].number_value(), p[2].number_value());
      X.linear() =
          Eigen::Quaterniond(q[0].number_value(), q[1].number_value(), q[2].number_value(), q[3].number_value())
              .normalized()
              .toRotationMatrix();
      line.x.push_back(X);
      line.ids.push_back(f.at("id").string_value());
    }
    lines.push_back(std::move(line));
  }
  return lines;
}

double MaxGap(const State& a, const State& b) {
  double worst = 0.0;
  for (std::size_t v = 0; v < a.size(); ++v) worst = std::max(worst, (a[v].translation() - b[v].translation()).norm());
  return worst;
}

/// The next ee_state answering a command (seq > 0), or nullopt after kPatience.
std::optional<dds::EeState> NextAnswer(dds::Reader<dds::EeStateTopic>& states) {
  const auto deadline = Clock::now() + kPatience;
  while (Clock::now() < deadline) {
    if (auto s = states.Take(std::chrono::milliseconds(100)); s && s->command_seq > 0) return s;
  }
  return std::nullopt;
}

class SimNodeTest : public DdsTest {
 protected:
  void SetUp() override {
    DdsTest::SetUp();
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() / ("gkplan_simnode_" + std::to_string(getpid()) + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  /// Flags every node of these tests takes.
  std::vector<std::string> Flags(std::uint32_t domain, std::vector<std::string> more) const {
    std::vector<std::string> flags{"--domain", std::to_string(domain), "--dds-config", GKPLAN_DDS_LOOPBACK_CONFIG};
    flags.insert(flags.end(), more.begin(), more.end());
    return flags;
  }
  std::string Dir(const std::string& name) const {
    const std::filesystem::path d = dir_ / name;
    std::filesystem::create_directories(d);
    return d.string();
  }
  std::filesystem::path dir_;
};

TEST_F(SimNodeTest, PublishesTheCameraOfItsWorldAndStopsOnSigterm) {
  WorldSpec world = MakeWorld(MakeScenario("cabinet", 0));
  world.camera.noise.enabled = false;
  const SimWorld reference(world);
  const RgbdFrame expected = reference.Render(0);

  dds::Participant participant(Options());
  dds::Reader<dds::ColorImageTopic> color(participant);
  dds::Reader<dds::DepthImageTopic> depth(participant);
  dds::Reader<dds::CameraInfoTopic> info(participant);
  dds::Reader<dds::CameraPoseTopic> pose(participant);
  Node node(Flags(TestDomainId(), {"--scenario", "cabinet", "--seed", "0", "--no-noise"}), Dir("node"));

  // Colour and depth of one frame: the same stamp; stamps increase.
  std::vector<dds::Image> colors;
  std::vector<dds::Image> depths;
  std::optional<std::pair<dds::Image, dds::Image>> pair;
  const auto deadline = Clock::now() + kPatience;
  while (!pair && Clock::now() < deadline) {
    if (auto c = color.Take(std::chrono::milliseconds(20))) colors.push_back(*c);
    if (auto d = depth.Take(std::chrono::milliseconds(20))) depths.push_back(*d);
    for (const dds::Image& c : colors) {
      for (const dds::Image& d : depths) {
        if (c.header.stamp == d.header.stamp) pair.emplace(c, d);
      }
    }
  }
  ASSERT_TRUE(pair) << colors.size() << " colour and " << depths.size() << " depth frames, no stamp shared";
  const auto& [c, d] = *pair;
  EXPECT_EQ(c.width, 640u);
  EXPECT_EQ(c.height, 480u);
  EXPECT_EQ(c.encoding, "bgr8");
  EXPECT_EQ(c.header.frame_id, kCameraFrame);
  EXPECT_EQ(d.width, 640u);
  EXPECT_EQ(d.height, 480u);
  EXPECT_EQ(d.encoding, "16UC1");
  EXPECT_EQ(d.header.frame_id, kCameraFrame);
  for (std::size_t k = 1; k < colors.size(); ++k) {
    EXPECT_GT(colors[k].header.stamp.nanoseconds(), colors[k - 1].header.stamp.nanoseconds());
  }
  // The noise-free frames are the world's own rendering, pixel for pixel.
  EXPECT_EQ(cv::countNonZero(dds::ToDepthMat(d) != expected.depth), 0);
  cv::Mat diff;
  cv::absdiff(dds::ToBgrMat(c), expected.color, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(expected.depth), 640 * 480 / 10);

  // Camera info: the world's intrinsics.
  std::optional<dds::CameraInfo> k;
  for (auto until = Clock::now() + kPatience; !k && Clock::now() < until;)
    k = info.Take(std::chrono::milliseconds(100));
  ASSERT_TRUE(k);
  EXPECT_EQ(k->width, 640u);
  EXPECT_EQ(k->height, 480u);
  EXPECT_EQ(k->header.frame_id, kCameraFrame);
  EXPECT_DOUBLE_EQ(k->k[0], world.camera.fx);
  EXPECT_DOUBLE_EQ(k->k[2], world.camera.cx);
  EXPECT_DOUBLE_EQ(k->k[4], world.camera.fy);
  EXPECT_DOUBLE_EQ(k->k[5], world.camera.cy);
  EXPECT_DOUBLE_EQ(k->k[8], 1.0);

  // Camera pose: X_BC of the world, in the base frame.
  std::optional<dds::PoseStamped> X;
  for (auto until = Clock::now() + kPatience; !X && Clock::now() < until;)
    X = pose.Take(std::chrono::milliseconds(100));
  ASSERT_TRUE(X);
  EXPECT_EQ(X->header.frame_id, kBaseFrame);
  EXPECT_TRUE(X->pose.isometry().isApprox(world.camera.X_WC, 1e-9)) << X->pose.isometry().matrix() << "\nexpected\n"
                                                                    << world.camera.X_WC.matrix();

  // A state reader that joins late still gets the start state.
  dds::Reader<dds::EeStateTopic> states(participant);
  std::optional<dds::EeState> start;
  for (auto until = Clock::now() + kPatience; !start && Clock::now() < until;) {
    start = states.Take(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(start);
  EXPECT_EQ(start->command_seq, 0u);
  const auto grasp = static_cast<std::size_t>(VertexTable(world.vertices).Find(world.grasp_vertex));
  EXPECT_LT((start->hand_pose.position - world.vertices[grasp].pose.translation()).norm(), 1e-12);

  double seconds = 0.0;
  const ProcessResult result = node.Terminate(&seconds);
  EXPECT_TRUE(result.exited) << "signal " << result.signal;
  EXPECT_EQ(result.code, 0) << result.err;
  EXPECT_LT(seconds, 2.0);
  EXPECT_THAT(result.err, HasSubstr("ready"));
  EXPECT_THAT(result.err, HasSubstr("domain " + std::to_string(TestDomainId())));
  EXPECT_THAT(result.err, HasSubstr(dds::ColorImageTopic::kName));
  EXPECT_THAT(result.err, HasSubstr(dds::EeCommandTopic::kName));
  // Its participant was deleted, not abandoned: the writer leaves at once
  // rather than when its lease (10 s) expires.
  const auto gone_by = Clock::now() + std::chrono::seconds(5);
  while (color.matched_writers() > 0 && Clock::now() < gone_by)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(color.matched_writers(), 0);
}

/// Pulls `scenario`'s object with the action that moves the grasp most under
/// the true mechanism from the current true state, N small steps, and checks
/// each step against the kinematic SIM of the truth.
void PullAlongTheMechanism(dds::Participant& participant, const std::string& scenario, std::uint64_t seed,
                           const std::string& dir, int steps, bool expect_motion) {
  const Scenario s = MakeScenario(scenario, seed);
  const WorldSpec world = MakeWorld(s);
  const VertexTable table(world.vertices);
  const GkGraph truth(table, world.truth, "truth");
  const int grasp = table.Find(world.grasp_vertex);
  const auto kinematic = MakeKinematicSimulator(kSmallStep);
  const std::vector<Eigen::Vector3d> forces = ResolveForces(s.problem.actions);
  const std::string log = dir + "/truth.jsonl";

  dds::Writer<dds::EeCommandTopic> commands(participant);
  dds::Reader<dds::EeStateTopic> states(participant);
  Node node({"--domain", std::to_string(participant.domain_id()), "--dds-config", GKPLAN_DDS_LOOPBACK_CONFIG,
             "--scenario", scenario, "--seed", std::to_string(seed), "--rate", "1", "--truth-log", log},
            dir);
  ASSERT_TRUE(commands.WaitForReaders(1, kPatience)) << node.err();
  ASSERT_TRUE(states.WaitForWriters(1, kPatience)) << node.err();

  // The start state comes to a reader that joined before any command.
  std::optional<dds::EeState> start_state;
  for (auto until = Clock::now() + kPatience; !start_state && Clock::now() < until;) {
    start_state = states.Take(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(start_state) << scenario << ": no start state\n" << node.err();
  EXPECT_EQ(start_state->command_seq, 0u);
  EXPECT_LT((start_state->hand_pose.position - table.start_state()[grasp].translation()).norm(), 1e-12);

  std::vector<TruthLine> lines = ReadTruthLog(log);
  ASSERT_GE(lines.size(), 1u);
  EXPECT_EQ(lines[0].seq, 0u);
  EXPECT_LT(MaxGap(lines[0].x, table.start_state()), 1e-12);
  State x = lines[0].x;
  double predicted_travel = 0.0;  // [m] of the grasp, summed over the steps
  const Eigen::Vector3d start = x[grasp].translation();
  for (int k = 1; k <= steps; ++k) {
    // The pull: the action that takes the grasp farthest from its start.
    Eigen::Vector3d best = forces[0];
    double farthest = -1.0;
    for (const Eigen::Vector3d& f : forces) {
      const double d = (kinematic->Step(truth, x, grasp, f)[grasp].translation() - start).norm();
      if (d > farthest) farthest = d, best = f;
    }
    const State predicted = kinematic->Step(truth, x, grasp, best);
    predicted_travel += (predicted[grasp].translation() - x[grasp].translation()).norm();
    const auto seq = static_cast<std::uint64_t>(k);
    commands.Write({.header = {dds::Time::Now(), "base"}, .seq = seq, .force = best, .step = kSmallStep});
    const auto state = NextAnswer(states);
    ASSERT_TRUE(state) << scenario << ": no answer to seq " << seq << "\n" << node.err();
    EXPECT_EQ(state->command_seq, seq) << scenario;
    EXPECT_EQ(state->header.frame_id, kBaseFrame);
    EXPECT_TRUE(state->grasped);
    EXPECT_TRUE(state->settled);
    lines = ReadTruthLog(log);
    ASSERT_EQ(lines.size(), static_cast<std::size_t>(k + 1)) << scenario;
    const TruthLine& line = lines.back();
    EXPECT_EQ(line.seq, seq);
    EXPECT_EQ(line.stamp_ns, state->header.stamp.nanoseconds());
    EXPECT_LT(MaxGap(line.x, predicted), kPerStep) << scenario << " step " << k << " force " << best.transpose();
    // The hand is where the true grasp vertex is.
    EXPECT_LT((state->hand_pose.position - line.x[grasp].translation()).norm(), 1e-12);
    x = line.x;
  }
  const double moved = (x[grasp].translation() - start).norm();
  if (expect_motion) {
    EXPECT_GT(predicted_travel, 0.01) << scenario;
    EXPECT_GT(moved, 0.5 * predicted_travel) << scenario;
  } else {
    EXPECT_EQ(predicted_travel, 0.0) << scenario;
    EXPECT_LT(moved, 1e-9) << scenario;
  }
  const ProcessResult result = node.Terminate();
  EXPECT_EQ(result.code, 0) << result.err;
}

TEST_F(SimNodeTest, CommandsMoveTheDrawerAsItsTrueMechanismSays) {
  dds::Participant participant(Options());
  PullAlongTheMechanism(participant, "drawer", 1, Dir("drawer"), 8, true);
}

TEST_F(SimNodeTest, CommandsSwingTheCabinetDoorAsItsTrueHingeSays) {
  dds::Participant participant(Options());
  PullAlongTheMechanism(participant, "cabinet", 0, Dir("cabinet0"), 8, true);
  PullAlongTheMechanism(participant, "cabinet", 1, Dir("cabinet1"), 8, true);
}

TEST_F(SimNodeTest, ALockedCabinetDoesNotMove) {
  dds::Participant participant(Options());
  PullAlongTheMechanism(participant, "locked-cabinet", 0, Dir("locked"), 5, false);
}

TEST_F(SimNodeTest, AFrameOfTheNewStateFollowsEachAnswer) {
  WorldSpec world = MakeWorld(MakeScenario("drawer", 2));
  world.camera.noise.enabled = false;
  SimWorld reference(world);
  const Eigen::Vector3d pull = Eigen::Vector3d::UnitX();

  dds::Participant participant(Options());
  dds::Writer<dds::EeCommandTopic> commands(participant);
  dds::Reader<dds::EeStateTopic> states(participant);
  dds::Reader<dds::DepthImageTopic> depth(participant);
  // One frame per 100 s: any frame within kPatience after an answer is the
  // one the answer brings.
  Node node(Flags(TestDomainId(), {"--scenario", "drawer", "--seed", "2", "--no-noise", "--rate", "0.01"}),
            Dir("node"));
  ASSERT_TRUE(commands.WaitForReaders(1, kPatience)) << node.err();
  ASSERT_TRUE(depth.WaitForWriters(1, kPatience)) << node.err();
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    commands.Write({.header = {dds::Time::Now(), "base"}, .seq = seq, .force = pull, .step = 0.05});
    reference.Execute({seq, pull, 0.05});
    const auto state = NextAnswer(states);
    ASSERT_TRUE(state) << node.err();
    ASSERT_EQ(state->command_seq, seq);
    std::optional<dds::Image> frame;
    for (auto until = Clock::now() + kPatience; Clock::now() < until;) {
      frame = depth.Take(std::chrono::milliseconds(100));
      if (frame && frame->header.stamp.nanoseconds() > state->header.stamp.nanoseconds()) break;
      frame.reset();
    }
    ASSERT_TRUE(frame) << "no frame after the answer to seq " << seq;
    EXPECT_EQ(cv::countNonZero(dds::ToDepthMat(*frame) != reference.Render(seq).depth), 0) << "seq " << seq;
  }
  // The drawer did move between the first and the last frame.
  EXPECT_GT(cv::countNonZero(reference.Render(0).depth != SimWorld(world).Render(0).depth), 100);
  EXPECT_EQ(node.Terminate().code, 0);
}

TEST_F(SimNodeTest, BadDuplicateAndOldCommandsAreNotExecuted) {
  dds::Participant participant(Options());
  dds::Writer<dds::EeCommandTopic> commands(participant);
  dds::Reader<dds::EeStateTopic> states(participant);
  Node node(Flags(TestDomainId(), {"--scenario", "drawer", "--seed", "0", "--rate", "1", "-v"}), Dir("node"));
  ASSERT_TRUE(commands.WaitForReaders(1, kPatience)) << node.err();
  ASSERT_TRUE(states.WaitForWriters(1, kPatience)) << node.err();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto send = [&](std::uint64_t seq, Eigen::Vector3d force, double step) {
    commands.Write({.header = {dds::Time::Now(), "base"}, .seq = seq, .force = force, .step = step});
  };
  send(1, Eigen::Vector3d(nan, 0, 0), 0.02);      // NaN force
  send(2, Eigen::Vector3d::UnitX(), -0.02);       // negative step
  send(3, Eigen::Vector3d::UnitX(), 0.0);         // zero step
  send(4, Eigen::Vector3d(1e300, 0, 0), 1e300);   // travel overflows
  send(5, Eigen::Vector3d::UnitX(), kSmallStep);  // good
  send(5, Eigen::Vector3d::UnitX(), kSmallStep);  // duplicate
  send(2, Eigen::Vector3d::UnitX(), kSmallStep);  // old (now a valid command)
  send(0, Eigen::Vector3d::UnitX(), kSmallStep);  // never a command
  send(6, Eigen::Vector3d::UnitX(), kSmallStep);  // good
  std::vector<std::uint64_t> answered;
  for (int k = 0; k < 2; ++k) {
    const auto state = NextAnswer(states);
    ASSERT_TRUE(state) << node.err();
    answered.push_back(state->command_seq);
  }
  EXPECT_EQ(answered, (std::vector<std::uint64_t>{5, 6}));
  // Nothing else was answered in between or after: the stream is in order,
  // so the next answer is the next new command's.
  send(7, -Eigen::Vector3d::UnitX(), kSmallStep);
  const auto state = NextAnswer(states);
  ASSERT_TRUE(state) << node.err();
  EXPECT_EQ(state->command_seq, 7u);
  EXPECT_TRUE(node.Running());
  const ProcessResult result = node.Terminate();
  EXPECT_EQ(result.code, 0) << result.err;
  EXPECT_THAT(result.err, HasSubstr("ee_command seq 4: dropped: step × force is not finite"));
  EXPECT_THAT(result.err, HasSubstr("rt/gkplan/ee_command: dropped a sample"));
  EXPECT_THAT(result.err, HasSubstr("ee_command seq 5: ignored (seq 5 already answered)"));
  EXPECT_THAT(result.err, HasSubstr("ee_command seq 2: ignored (seq 5 already answered)"));
}

TEST_F(SimNodeTest, AHandThatLetsGoSaysSoAndMovesAlone) {
  // A locked cabinet pulled 0.1 m: the hand's spring (1000 N/m) pulls 100 N,
  // above a 20 N grasp break force.
  WorldSpec world = MakeWorld(MakeScenario("locked-cabinet", 0));
  world.physics.grasp_break_force = 20.0;
  const std::string file = (dir_ / "weak-grip.json").string();
  gkplan::testing::WriteFile(file, convert::ToJson(convert::WorldToProto(world)));
  const VertexTable table(world.vertices);
  const Eigen::Vector3d grasp0 = table.start_state()[table.Find(world.grasp_vertex)].translation();

  dds::Participant participant(Options());
  dds::Writer<dds::EeCommandTopic> commands(participant);
  dds::Reader<dds::EeStateTopic> states(participant);
  Node node(Flags(TestDomainId(), {"--world", file, "--rate", "1"}), Dir("node"));
  ASSERT_TRUE(commands.WaitForReaders(1, kPatience)) << node.err();
  const Eigen::Vector3d pull(1, 0, 0);
  commands.Write({.header = {dds::Time::Now(), "base"}, .seq = 1, .force = pull, .step = 0.1});
  auto state = NextAnswer(states);
  ASSERT_TRUE(state) << node.err();
  EXPECT_FALSE(state->grasped);
  EXPECT_LT((state->hand_pose.position - (grasp0 + 0.1 * pull)).norm(), 1e-9);
  // Let go, the hand moves by itself.
  commands.Write({.header = {dds::Time::Now(), "base"}, .seq = 2, .force = Eigen::Vector3d(0, 0, 1), .step = 0.05});
  state = NextAnswer(states);
  ASSERT_TRUE(state) << node.err();
  EXPECT_EQ(state->command_seq, 2u);
  EXPECT_FALSE(state->grasped);
  EXPECT_TRUE(state->settled);
  EXPECT_LT((state->hand_pose.position - (grasp0 + 0.1 * pull + Eigen::Vector3d(0, 0, 0.05))).norm(), 1e-9);
  EXPECT_EQ(node.Terminate().code, 0);
}

TEST_F(SimNodeTest, NodesInTwoDomainsDoNotSeeEachOthersCommands) {
  const std::uint32_t domain_a = TestDomainId();
  const std::uint32_t domain_b = OtherDomainId();
  ASSERT_NE(domain_a, domain_b);
  dds::Participant a(Options());
  dds::Participant b({domain_b, ""});
  dds::Writer<dds::EeCommandTopic> commands_a(a);
  dds::Reader<dds::EeStateTopic> states_a(a);
  dds::Writer<dds::EeCommandTopic> commands_b(b);
  dds::Reader<dds::EeStateTopic> states_b(b);
  const std::string log_a = Dir("a") + "/truth.jsonl";
  const std::string log_b = Dir("b") + "/truth.jsonl";
  Node node_a(Flags(domain_a, {"--scenario", "drawer", "--seed", "0", "--rate", "1", "--truth-log", log_a}), Dir("a"));
  Node node_b(Flags(domain_b, {"--scenario", "drawer", "--seed", "0", "--rate", "1", "--truth-log", log_b}), Dir("b"));
  ASSERT_TRUE(commands_a.WaitForReaders(1, kPatience)) << node_a.err();
  ASSERT_TRUE(commands_b.WaitForReaders(1, kPatience)) << node_b.err();
  ASSERT_TRUE(states_b.WaitForWriters(1, kPatience)) << node_b.err();
  EXPECT_EQ(commands_a.matched_readers(), 1);
  EXPECT_EQ(commands_b.matched_readers(), 1);

  // A pulls its drawer out; B is pushed sideways (a drawer does not move so).
  commands_a.Write({.header = {dds::Time::Now(), "base"}, .seq = 1, .force = Eigen::Vector3d::UnitX(), .step = 0.05});
  const auto answer_a = NextAnswer(states_a);
  ASSERT_TRUE(answer_a) << node_a.err();
  commands_b.Write({.header = {dds::Time::Now(), "base"}, .seq = 1, .force = Eigen::Vector3d::UnitY(), .step = 0.05});
  const auto answer_b = NextAnswer(states_b);
  ASSERT_TRUE(answer_b) << node_b.err();
  EXPECT_EQ(answer_a->command_seq, 1u);
  EXPECT_EQ(answer_b->command_seq, 1u);

  const std::vector<TruthLine> truth_a = ReadTruthLog(log_a);
  const std::vector<TruthLine> truth_b = ReadTruthLog(log_b);
  ASSERT_EQ(truth_a.size(), 2u);
  ASSERT_EQ(truth_b.size(), 2u);
  EXPECT_GT(MaxGap(truth_a[1].x, truth_a[0].x), 0.03);  // pulled
  EXPECT_LT(MaxGap(truth_b[1].x, truth_b[0].x), 1e-3);  // only B's own sideways push
  const WorldSpec world = MakeWorld(MakeScenario("drawer", 0));
  const auto grasp = static_cast<std::size_t>(VertexTable(world.vertices).Find(world.grasp_vertex));
  EXPECT_GT((answer_a->hand_pose.position - truth_a[0].x[grasp].translation()).norm(), 0.03);
  EXPECT_EQ(node_a.Terminate().code, 0);
  EXPECT_EQ(node_b.Terminate().code, 0);
}

TEST_F(SimNodeTest, AMalformedWorldFileExitsTwoNamingTheField) {
  const std::string good_file = dir_ / "good.json";
  const std::string bad_file = dir_ / "bad.json";
  // A valid world file as gkplan writes it, then one field broken.
  const ProcessResult write = RunProcess(
      GKPLAN_CLI_PATH,
      {"scenario", "drawer", "--seed", "0", "--out", (dir_ / "request.json").string(), "--world-out", good_file},
      Dir("write"));
  ASSERT_EQ(write.code, 0) << write.err;
  std::string text = ReadFile(good_file);
  const auto at = text.find("\"graspVertex\"");
  ASSERT_NE(at, std::string::npos);
  const auto value = text.find('"', text.find(':', at));
  const auto end = text.find('"', value + 1);
  text.replace(value, end - value + 1, "\"no-such-vertex\"");
  gkplan::testing::WriteFile(bad_file, text);

  const ProcessResult bad = RunProcess(GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--world", bad_file}), Dir("bad"));
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_THAT(bad.err, HasSubstr(bad_file + ": world.grasp_vertex: \"no-such-vertex\" is not a vertex"));

  gkplan::testing::WriteFile(bad_file, "{\"name\": 3");
  const ProcessResult syntax =
      RunProcess(GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--world", bad_file}), Dir("syntax"));
  EXPECT_EQ(syntax.code, 2) << syntax.err;
  EXPECT_THAT(syntax.err, HasSubstr(bad_file + ": invalid"));

  const ProcessResult missing = RunProcess(
      GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--world", (dir_ / "none.json").string()}), Dir("missing"));
  EXPECT_EQ(missing.code, 2) << missing.err;
  EXPECT_THAT(missing.err, HasSubstr("none.json: cannot read"));

  // The valid file serves: SIGTERM ends it with 0.
  Node node(Flags(TestDomainId(), {"--world", good_file, "--rate", "1"}), Dir("good"));
  dds::Participant participant(Options());
  dds::Reader<dds::EeStateTopic> states(participant);
  ASSERT_TRUE(states.WaitForWriters(1, kPatience)) << node.err();
  EXPECT_EQ(node.Terminate().code, 0);
}

TEST_F(SimNodeTest, AnUnknownScenarioOrBadFlagExitsTwo) {
  const ProcessResult unknown =
      RunProcess(GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--scenario", "wardrobe"}), Dir("unknown"));
  EXPECT_EQ(unknown.code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--scenario: unknown scenario 'wardrobe' (known: "));
  for (const std::string& name : ScenarioNames()) EXPECT_THAT(unknown.err, HasSubstr(name));

  const ProcessResult rate =
      RunProcess(GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--scenario", "drawer", "--rate", "-1"}), Dir("rate"));
  EXPECT_EQ(rate.code, 2);
  EXPECT_THAT(rate.err, HasSubstr("--rate: -1: expected a finite rate > 0 Hz"));

  const ProcessResult neither = RunProcess(GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {}), Dir("neither"));
  EXPECT_EQ(neither.code, 2);
  EXPECT_THAT(neither.err, HasSubstr("--world / --scenario"));

  const ProcessResult both = RunProcess(
      GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--scenario", "drawer", "--world", "w.json"}), Dir("both"));
  EXPECT_EQ(both.code, 2);
  EXPECT_THAT(both.err, HasSubstr("excludes"));

  const ProcessResult seed =
      RunProcess(GKPLAN_SIMWORLD_PATH, Flags(TestDomainId(), {"--world", "w.json", "--seed", "3"}), Dir("seed"));
  EXPECT_EQ(seed.code, 2);
  EXPECT_THAT(seed.err, HasSubstr("--seed requires --scenario"));

  const ProcessResult domain =
      RunProcess(GKPLAN_SIMWORLD_PATH, {"--scenario", "drawer", "--domain", "300"}, Dir("domain"));
  EXPECT_EQ(domain.code, 2);
  EXPECT_THAT(domain.err, HasSubstr("domain_id: 300"));

  const ProcessResult log = RunProcess(
      GKPLAN_SIMWORLD_PATH,
      Flags(TestDomainId(), {"--scenario", "drawer", "--truth-log", (dir_ / "no" / "dir" / "t.jsonl").string()}),
      Dir("log"));
  EXPECT_EQ(log.code, 2);
  EXPECT_THAT(log.err, HasSubstr("--truth-log: "));
}

TEST(TruthLog, ALineIsJsonWithEveryVertexPose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.1, -2.5, 1e-17);
  X.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::string line =
      TruthLogLine(1.25, 7, {1797368820, 181891906}, {"a", "b\"q"}, {Eigen::Isometry3d::Identity(), X});
  EXPECT_EQ(line.find('\n'), std::string::npos);
  pb::Struct s;
  ASSERT_TRUE(pb::util::JsonStringToMessage(line, &s).ok()) << line;
  const auto& f = s.fields();
  EXPECT_EQ(f.at("time").number_value(), 1.25);
  EXPECT_EQ(f.at("seq").number_value(), 7);
  EXPECT_EQ(f.at("stamp").struct_value().fields().at("sec").number_value(), 1797368820);
  EXPECT_EQ(f.at("stamp").struct_value().fields().at("nanosec").number_value(), 181891906);
  const auto& vertices = f.at("vertices").list_value().values();
  ASSERT_EQ(vertices.size(), 2);
  EXPECT_EQ(vertices[1].struct_value().fields().at("id").string_value(), "b\"q");
  const auto& p = vertices[1].struct_value().fields().at("position").list_value().values();
  const auto& q = vertices[1].struct_value().fields().at("orientation").list_value().values();
  // Numbers round-trip exactly.
  EXPECT_EQ(p[0].number_value(), 0.1);
  EXPECT_EQ(p[1].number_value(), -2.5);
  EXPECT_EQ(p[2].number_value(), 1e-17);
  const Eigen::Quaterniond expected(X.linear());
  EXPECT_EQ(q[0].number_value(), expected.w());
  EXPECT_EQ(q[1].number_value(), 0.0);
  EXPECT_EQ(q[2].number_value(), 0.0);
  EXPECT_EQ(q[3].number_value(), expected.z());
}

}  // namespace
}  // namespace gkplan::simworld
