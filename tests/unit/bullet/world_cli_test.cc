// SPDX-License-Identifier: Apache-2.0
// World files through the real gkplan binary (GKPLAN_CLI_PATH): every bundled
// scenario's world, JSON round trips, malformed worlds refused with the field
// path and exit code 2, and options.sim = BULLET planning in-process.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "proto/convert/convert.h"
#include "proto/convert/world.h"
#include "tests/unit/client/run_process.h"

namespace gkplan {
namespace {

using ::gkplan::testing::ProcessResult;
using ::gkplan::testing::ReadFile;
using ::gkplan::testing::RunProcess;
using ::gkplan::testing::WriteFile;
using ::google::protobuf::util::MessageDifferencer;

class WorldCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "gkplan_world_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }
  ProcessResult Gkplan(const std::vector<std::string>& args) { return RunProcess(GKPLAN_CLI_PATH, args, dir_); }

  /// `gkplan world FILE` on `msg` written as JSON.
  ProcessResult CheckWorld(const v1::World& msg) {
    WriteFile(Path("bad.json"), convert::ToJson(msg));
    return Gkplan({"world", Path("bad.json")});
  }

  std::string dir_;
};

void ExpectRefused(const ProcessResult& run, const std::string& message) {
  EXPECT_TRUE(run.exited);
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_TRUE(run.out.empty()) << run.out;
  EXPECT_NE(run.err.find(message), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
}

TEST_F(WorldCli, EveryBundledScenarioWritesItsWorldWhichRoundTripsThroughJson) {
  for (const std::string& name : ScenarioNames()) {
    const std::string file = Path(name + ".world.json");
    const ProcessResult run = Gkplan({"scenario", name, "--seed", "3", "--out", Path("request.json"), "--world-out", file});
    ASSERT_EQ(run.code, 0) << run.err;
    const WorldSpec world = convert::ParseWorldJson(ReadFile(file), file);
    // The truth is the scenario's true candidate for that seed.
    const Scenario scenario = MakeScenario(name, 3);
    EXPECT_EQ(world.truth.name, scenario.problem.candidates[scenario.truth].name) << name;
    EXPECT_EQ(world.vertices.size(), scenario.problem.vertices.size());
    EXPECT_EQ(world.markers.size(), scenario.markers.size());
    EXPECT_EQ(world.boxes.size(), scenario.boxes.size());
    const v1::World expected = convert::WorldToProto(MakeWorld(scenario));
    const v1::World again = convert::WorldToProto(world);
    EXPECT_TRUE(MessageDifferencer::ApproximatelyEquals(expected, again)) << name;
    // JSON -> proto -> JSON is a fixed point.
    v1::World reparsed;
    convert::ParseJson(convert::ToJson(again), &reparsed, "again");
    EXPECT_TRUE(MessageDifferencer::Equals(again, reparsed)) << name;

    const ProcessResult check = Gkplan({"world", file});
    EXPECT_EQ(check.code, 0) << check.err;
    EXPECT_NE(check.out.find("world '" + name + "'"), std::string::npos) << check.out;
  }
}

TEST_F(WorldCli, AMalformedWorldIsRefusedWithTheFieldPathAndExitCode2) {
  const v1::World good = convert::WorldToProto(MakeWorld(MakeScenario("drawer", 0)));
  ASSERT_EQ(Gkplan({"world", "-"}).code, 2);  // stdin is /dev/null: no JSON

  v1::World axis = good;
  v1::Joint* joint = axis.mutable_truth()->mutable_edges(1)->mutable_modes(0)->mutable_joint();
  joint->set_type(v1::PRISMATIC);
  joint->mutable_axis()->Clear();
  ExpectRefused(CheckWorld(axis), "world.truth.edges[1].modes[0].joint.axis: not a unit vector (|axis| = 0)");

  v1::World marker = good;
  marker.mutable_markers(2)->set_vertex("tag9");
  ExpectRefused(CheckWorld(marker), "world.markers[2].vertex: \"tag9\" is not a vertex");

  v1::World box = good;
  box.mutable_boxes(1)->mutable_size()->set_y(0.0);
  ExpectRefused(CheckWorld(box), "world.boxes[1].size: (");

  v1::World grasp = good;
  grasp.set_grasp_vertex("v1");  // on the cabinet: fixed
  ExpectRefused(CheckWorld(grasp), "world.grasp_vertex: \"v1\" is a fixed vertex");

  v1::World step = good;
  step.mutable_physics()->set_time_step(-0.001);
  ExpectRefused(CheckWorld(step), "world.physics.time_step: must be a finite number > 0 (got -0.001)");

  v1::World stiff = good;
  stiff.mutable_physics()->set_time_step(0.05);
  ExpectRefused(CheckWorld(stiff), "world.physics.time_step: 0.05 s is too long for the hand");

  v1::World camera = good;
  camera.mutable_camera()->clear_pose();
  ExpectRefused(CheckWorld(camera), "world.camera.pose: missing");

  v1::World quaternion = good;
  quaternion.mutable_boxes(0)->mutable_pose()->mutable_orientation()->set_w(0.0);
  quaternion.mutable_boxes(0)->mutable_pose()->mutable_orientation()->set_x(0.0);
  quaternion.mutable_boxes(0)->mutable_pose()->mutable_orientation()->set_y(0.0);
  quaternion.mutable_boxes(0)->mutable_pose()->mutable_orientation()->set_z(0.0);
  ExpectRefused(CheckWorld(quaternion), "world.boxes[0].pose.orientation: all-zero quaternion");

  WriteFile(Path("syntax.json"), "{\"name\": ");
  ExpectRefused(Gkplan({"world", Path("syntax.json")}), "syntax.json: invalid gkplan.v1.World JSON");
}

TEST(WorldJson, EveryBundledWorldRoundTripsForSeveralSeeds) {
  for (const std::string& name : ScenarioNames()) {
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const v1::World msg = convert::WorldToProto(MakeWorld(MakeScenario(name, seed)));
      const WorldSpec back = convert::ParseWorldJson(convert::ToJson(msg), name);
      EXPECT_TRUE(MessageDifferencer::ApproximatelyEquals(msg, convert::WorldToProto(back))) << name << " " << seed;
    }
  }
}

/// The error of WorldFromProto on `msg`, or "" when it is accepted.
std::string WorldError(const v1::World& msg) {
  try {
    convert::WorldFromProto(msg);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(WorldJson, EachBadFieldIsNamedWithItsValue) {
  const v1::World good = convert::WorldToProto(MakeWorld(MakeScenario("latched-door", 0)));
  EXPECT_EQ(WorldError(good), "");
  v1::World m = good;
  m.mutable_markers(1)->set_tag_id(600);
  EXPECT_EQ(WorldError(m), "world.markers[1].tag_id: 600 (expected 0..586 for tag36h11)");
  m = good;
  m.mutable_markers(0)->set_family("tag25h9");
  EXPECT_EQ(WorldError(m), "world.markers[0].family: \"tag25h9\" (expected \"tag36h11\")");
  m = good;
  m.mutable_camera()->mutable_noise()->set_dropout(1.5);
  EXPECT_EQ(WorldError(m), "world.camera.noise.dropout: 1.5 (expected a number in [0, 1])");
  m = good;
  m.mutable_camera()->mutable_intrinsics()->set_width(100000);
  EXPECT_EQ(WorldError(m), "world.camera.intrinsics.width: 100000 (expected 1..8192 px)");
  m = good;
  m.mutable_boxes(0)->set_attached_to("nowhere");
  EXPECT_EQ(WorldError(m), "world.boxes[0].attached_to: \"nowhere\" is not a vertex");
  m = good;
  m.set_grasp_vertex("");
  EXPECT_EQ(WorldError(m), "world.grasp_vertex: empty (expected a vertex id)");
  m = good;
  m.mutable_goal()->clear_kind();
  EXPECT_EQ(WorldError(m), "world.goal: neither displacement nor target set (expected one)");
  m = good;
  m.mutable_truth()->mutable_edges(0)->set_to("ghost");
  EXPECT_EQ(WorldError(m), "world.truth.edges[0].to: unknown vertex 'ghost' (expected the id of one of the problem's vertices)");
  m = good;
  m.mutable_physics()->mutable_revolute()->set_friction(-1);
  EXPECT_EQ(WorldError(m), "world.physics.revolute.friction: must be a finite number >= 0 (got -1)");
  m = good;
  m.mutable_vertices(3)->set_id("tag0");
  EXPECT_EQ(WorldError(m), "world.vertices[3].id: duplicate vertex id 'tag0' (expected unique ids; vertices[0] has it too)");
}

TEST_F(WorldCli, BulletPlansThroughTheCli) {
  Scenario s = MakeScenario("drawer", 0);
  s.problem.options.sim = SimBackend::kBullet;
  s.problem.candidates.resize(2);
  s.problem.belief = {0.5, 0.5};
  s.problem.actions.forces = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                              -Eigen::Vector3d::UnitY()};
  s.problem.actions.step = 0.1;
  s.problem.goal.displacement = 0.2;
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(s.problem);
  WriteFile(Path("bullet.json"), convert::ToJson(request));
  const ProcessResult run = Gkplan({"plan", "--request", Path("bullet.json")});
  ASSERT_EQ(run.code, 0) << run.err;
  v1::PlanResponse response;
  convert::ParseJson(run.out, &response, "response");
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  EXPECT_GT(response.policy().nodes(0).force().x(), 0.5);
}

}  // namespace
}  // namespace gkplan
