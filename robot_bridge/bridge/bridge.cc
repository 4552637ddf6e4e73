// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/bridge/bridge.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/gkgraph/types.h"
#include "proto/convert/convert.h"
#include "robot_bridge/bridge/dds_world.h"
#include "robot_bridge/dds/candidates.h"
#include "robot_bridge/dds/topics.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/render.h"
#include "robot_bridge/reach/arm_reachability.h"
#include "robot_bridge/reach/pr2.h"

namespace gkplan::bridge {
namespace {

using Clock = std::chrono::steady_clock;

bool Stopping(const std::atomic<bool>* stop) { return stop != nullptr && stop->load(); }

/// The executive's reachability question answered by the arm's IK: the
/// executive's hand pose is the grasp vertex's frame moved by the command, so
/// the arm is asked for the tool frame that grasps it (reach::HandPoseAtGrasp).
class ArmReach final : public reach::Reachability {
 public:
  ArmReach(reach::ArmModel model, reach::IkOptions options) : arm_(std::move(model), options) {}
  bool Check(const Eigen::Isometry3d& X_W_hand, std::string* why) override {
    return arm_.Check(reach::HandPoseAtGrasp(X_W_hand), why);
  }

 private:
  reach::ArmReachability arm_;  ///< Check seeds the next query with its answer
};

/// rt/gkplan/episode/status and the matching stderr line.
class StatusPublisher {
 public:
  StatusPublisher(const dds::Participant& participant, std::string robot)
      : writer_(participant), robot_(std::move(robot)) {}

  void set_candidates(std::vector<std::string> names) { names_ = std::move(names); }

  /// Publishes the current state with `message`; the belief is the last one set.
  void Publish(dds::EpisodeState state, const std::string& message, bool done = false) {
    dds::EpisodeStatus status;
    status.header = {dds::Time::Now(), "base"};
    status.state = state;
    status.step = step;
    status.replans = replans;
    status.candidate_names = names_;
    status.belief = belief;
    if (status.belief.size() != status.candidate_names.size()) {
      status.belief.clear();
      status.candidate_names.clear();
    }
    status.last_action = last_action;
    status.last_force = last_force;
    status.message = message;
    status.done = done;
    if (auto bad = dds::Validate(status)) {  // a belief off by rounding: drop it rather than the status
      status.candidate_names.clear();
      status.belief.clear();
    }
    try {
      writer_.Write(status);
    } catch (const dds::DdsError& e) {
      std::fprintf(stderr, "gkplan-bridge[%s]: cannot publish the status: %s\n", robot_.c_str(), e.what());
    }
    std::fprintf(stderr, "gkplan-bridge[%s]: %s: %s\n", robot_.c_str(), dds::EpisodeStateName(state),
                 message.c_str());
    std::fflush(stderr);
  }

  /// Waits (at most `timeout`) for the status readers to match, so that the
  /// last status is not lost when the process exits right after it.
  void Flush(std::chrono::milliseconds timeout) { writer_.WaitForReaders(1, timeout); }

  std::uint32_t step = 0;
  std::uint32_t replans = 0;
  std::vector<double> belief;
  std::int32_t last_action = -1;
  Eigen::Vector3d last_force = Eigen::Vector3d::Zero();

 private:
  dds::Writer<dds::EpisodeStatusTopic> writer_;
  std::string robot_;
  std::vector<std::string> names_;
};

std::string BeliefText(const std::vector<std::string>& names, const std::vector<double>& belief) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < belief.size(); ++i) {
    if (belief[i] < 0.005) continue;
    out += fmt::format("{}{} {:.2f}", out.empty() ? "" : ", ", names[i], belief[i]);
  }
  return out.empty() ? "(empty)" : out;
}

/// The planner as the executive calls it, publishing a status around every
/// plan and after every belief update (= after every executed step).
class StatusPlanner final : public executive::Planner {
 public:
  StatusPlanner(std::unique_ptr<executive::Planner> inner, StatusPublisher& status, std::vector<std::string> names,
                std::vector<Eigen::Vector3d> forces, const std::atomic<bool>* stop, std::string report_dir)
      : inner_(std::move(inner)), status_(status), names_(std::move(names)), forces_(std::move(forces)),
        stop_(stop), report_dir_(std::move(report_dir)) {}

  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    if (Stopping(stop_)) return {grpc::StatusCode::CANCELLED, "stopped (SIGTERM)"};
    NamesFrom(request.problem());
    const bool first = plans_ == 0;
    status_.replans = first ? 0 : static_cast<std::uint32_t>(plans_);
    status_.Publish(first ? dds::EpisodeState::kPlanning : dds::EpisodeState::kReplanning,
                    fmt::format("plan {}: planning from step {} with belief {}", plans_, status_.step,
                                BeliefText(names_, {request.problem().belief().begin(),
                                                    request.problem().belief().end()})));
    if (!report_dir_.empty()) {
      // Each request as sent, so that a slow or failed plan can be replayed
      // with `gkplan plan --request` (docs/episode.md "The report").
      std::filesystem::create_directories(report_dir_);
      std::ofstream(fmt::format("{}/plan-{}.request.json", report_dir_, plans_)) << convert::ToJson(request) << "\n";
    }
    const grpc::Status result = inner_->Plan(request, response);
    if (result.ok()) {
      status_.Publish(dds::EpisodeState::kExecuting,
                      fmt::format("plan {}: {}, {} nodes, expected cost {:.3f}, {:.0f} ms", plans_,
                                  v1::PlanStatus_Name(response->status()), response->stats().solution_size(),
                                  response->expected_cost(), response->stats().planning_ms()));
    } else {
      status_.Publish(dds::EpisodeState::kPlanning,
                      fmt::format("plan {}: the planning service failed: {}: {}", plans_,
                                  convert::StatusCodeName(result.error_code()), result.error_message()));
    }
    ++plans_;
    return result;
  }

  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    if (Stopping(stop_)) return {grpc::StatusCode::CANCELLED, "stopped (SIGTERM)"};
    NamesFrom(request.problem());
    const grpc::Status result = inner_->UpdateBelief(request, response);
    ++status_.step;
    if (request.has_force()) {
      status_.last_force = convert::VecFromProto(request.force());
      status_.last_action = -1;
      for (std::size_t i = 0; i < forces_.size(); ++i) {
        if ((forces_[i] - status_.last_force).norm() < 1e-9) status_.last_action = static_cast<std::int32_t>(i);
      }
    } else {
      status_.last_action = static_cast<std::int32_t>(request.action());
      if (request.action() < forces_.size()) status_.last_force = forces_[request.action()];
    }
    if (result.ok()) {
      status_.belief.assign(response->belief().begin(), response->belief().end());
      double sum = 0.0;
      for (double p : status_.belief) sum += p;
      if (sum > 0.0) {
        for (double& p : status_.belief) p /= sum;
      }
    }
    const Eigen::Vector3d& f = status_.last_force;
    status_.Publish(dds::EpisodeState::kExecuting,
                    fmt::format("step {}: action {} force ({:.2f}, {:.2f}, {:.2f}); belief {}", status_.step,
                                status_.last_action, f.x(), f.y(), f.z(), BeliefText(names_, status_.belief)));
    return result;
  }

 private:
  /// The candidate names of the request: the executive appends fitted
  /// candidates (docs/fit.md), and the belief is printed and published with them.
  void NamesFrom(const v1::PlanningProblem& problem) {
    if (problem.candidates_size() == 0 || problem.candidates_size() == static_cast<int>(names_.size())) return;
    names_.clear();
    for (const v1::Mechanism& m : problem.candidates()) names_.push_back(m.name());
    status_.set_candidates(names_);
  }

  std::unique_ptr<executive::Planner> inner_;
  StatusPublisher& status_;
  std::vector<std::string> names_;
  std::vector<Eigen::Vector3d> forces_;
  const std::atomic<bool>* stop_;
  std::string report_dir_;
  int plans_ = 0;
};

void WriteReport(const std::string& dir, const executive::EpisodeResult& result, const Problem& problem) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("--report {}: cannot create the directory: {}", dir, ec.message()));
  const std::string json_path = dir + "/episode.json";
  std::FILE* f = std::fopen(json_path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(fmt::format("--report: {}: cannot write", json_path));
  const std::string json = executive::EpisodeToJson(result);
  std::fwrite(json.data(), 1, json.size(), f);
  std::fclose(f);
  executive::WriteSvgAndPng(executive::RenderBeliefSvg(result), dir + "/belief.svg", dir + "/belief.png");
  executive::WriteSvgAndPng(
      executive::RenderPathSvg(result, std::nullopt, executive::BelievedAxes(result, problem)),
      dir + "/path.svg", dir + "/path.png");
}

}  // namespace

std::string RigidCandidate(const Problem& problem) {
  for (const Mechanism& m : problem.candidates) {
    bool rigid = true;
    for (const Edge& e : m.edges) {
      for (const EdgeMode& mode : e.modes) rigid = rigid && mode.joint.type == JointType::kRigid;
    }
    if (rigid) return m.name;
  }
  return "";
}

bool AddLockedCandidate(Problem& problem, double prior) {
  if (!(prior >= 0.0 && prior < 1.0)) {
    throw InvalidArgument(fmt::format("--locked-prior: {}: expected 0 <= p < 1", prior));
  }
  if (prior == 0.0 || problem.candidates.empty() || !RigidCandidate(problem).empty()) return false;
  Mechanism locked = problem.candidates.front();
  std::string name = "locked";
  for (int k = 2;; ++k) {
    bool taken = false;
    for (const Mechanism& m : problem.candidates) taken = taken || m.name == name;
    if (!taken) break;
    name = fmt::format("locked-{}", k);
  }
  locked.name = name;
  for (Edge& e : locked.edges) {
    e.modes = {EdgeMode{{}, Joint{}}};
  }
  const std::size_t n = problem.candidates.size();
  if (problem.belief.empty()) problem.belief.assign(n, 1.0 / static_cast<double>(n));
  for (double& p : problem.belief) p *= 1.0 - prior;
  problem.belief.push_back(prior);
  problem.candidates.push_back(std::move(locked));
  return true;
}

int RunBridge(const BridgeOptions& options) {
  if (options.max_actions <= 0) {
    throw InvalidArgument(fmt::format("--max-actions: {}: expected > 0", options.max_actions));
  }
  if (!(options.locked_prior >= 0.0 && options.locked_prior < 1.0)) {
    throw InvalidArgument(fmt::format("--locked-prior: {}: expected 0 <= p < 1", options.locked_prior));
  }
  if (!(options.step >= 0.0)) throw InvalidArgument(fmt::format("--step: {}: expected >= 0 [m]", options.step));
  std::unique_ptr<ArmReach> arm;
  if (!options.robot_urdf.empty()) {
    reach::IkOptions ik;
    ik.orientation = reach::ParseOrientationMode(options.orientation, "--orientation");
    reach::Pr2Stance stance;
    stance.X_W_footprint = Eigen::Translation3d(options.stance_x, options.stance_y, 0.0) *
                           Eigen::AngleAxisd(options.stance_yaw, Eigen::Vector3d::UnitZ());
    stance.torso_lift = options.torso_lift;
    Eigen::Isometry3d X_W_torso;
    try {
      X_W_torso = reach::CalcTorsoPose(stance);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("--stance: {}", e.what()));
    }
    try {
      arm = std::make_unique<ArmReach>(
          reach::ArmModel::Load(options.robot_urdf, reach::kPr2ArmBaseLink, reach::kPr2ArmTipLink, X_W_torso), ik);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("--robot-urdf: {}", e.what()));
    }
  }
  std::unique_ptr<executive::Planner> remote = executive::MakeRemotePlanner(options.planner);

  dds::Participant participant({options.domain_id, options.dds_config});
  StatusPublisher status(participant, options.robot);
  auto stopped = [&](const std::string& reason) {
    status.Publish(dds::EpisodeState::kStopped, reason, true);
    status.Flush(std::chrono::milliseconds(2000));
    return kExitStopped;
  };

  // The candidate set (transient-local: the last one published, whenever).
  status.Publish(dds::EpisodeState::kPlanning,
                 fmt::format("waiting for the candidate set on {}", dds::CandidatesTopic::kName));
  dds::Reader<dds::CandidatesTopic> candidates(participant);
  std::optional<dds::CandidateSet> set;
  const Clock::time_point deadline = Clock::now() + options.candidates_timeout;
  while (!set && Clock::now() < deadline) {
    if (Stopping(options.stop)) return stopped("stopped (SIGTERM) while waiting for the candidate set");
    set = candidates.Take(std::chrono::milliseconds(100));
  }
  if (!set) {
    return stopped(fmt::format("no candidate set on {} within {:.0f} s (is gkplan-perception running in DDS "
                               "domain {}?)",
                               dds::CandidatesTopic::kName,
                               std::chrono::duration<double>(options.candidates_timeout).count(), options.domain_id));
  }
  Problem problem = convert::FromProto(dds::UnpackProblem(*set), "candidates.problem");
  if (options.step > 0.0) problem.actions.step = options.step;
  if (options.max_expansions > 0 &&
      (problem.options.max_expansions == 0 || problem.options.max_expansions > options.max_expansions)) {
    problem.options.max_expansions = options.max_expansions;
  }
  const bool added_locked = AddLockedCandidate(problem, options.locked_prior);
  // Perception publishes its own "locked" candidate: say which one is there.
  const std::string rigid = RigidCandidate(problem);
  const std::string locked_note = added_locked     ? fmt::format(", '{}' added by the bridge", rigid)
                                  : rigid.empty() ? std::string()
                                                  : fmt::format(", '{}' (all rigid) in the set", rigid);
  std::vector<std::string> names;
  for (const Mechanism& m : problem.candidates) names.push_back(m.name);
  status.set_candidates(names);
  status.belief = problem.belief.empty() ? std::vector<double>(names.size(), 1.0 / static_cast<double>(names.size()))
                                         : problem.belief;
  status.Publish(dds::EpisodeState::kPlanning,
                 fmt::format("candidate set {}: {} candidates ({}){}, {} vertices, goal vertex {}", set->seq,
                             names.size(), BeliefText(names, status.belief),
                             locked_note,
                             problem.vertices.size(), problem.goal.vertex));

  DdsWorldOptions world_options;
  world_options.state_timeout = options.state_timeout;
  world_options.hand_vertex = problem.actions.vertex.empty() ? problem.goal.vertex : problem.actions.vertex;
  world_options.stop = options.stop;
  for (const Vertex& v : problem.vertices) {
    if (v.id == world_options.hand_vertex) world_options.X_W_hand_start = v.pose;
  }
  DdsWorld world(participant, world_options);
  // The grasp vertex takes the hand's orientation: perception cannot see how
  // the hand holds the handle (it writes the camera's), and a latched
  // candidate's lever coordinate is the grasp frame's turn from its start
  // relative to its marker (the reference the executive pins to these
  // vertices), so the start must be the hand's own frame.
  try {
    const Eigen::Matrix3d R_WE = world.Observe().X_WE.linear();  // the start pose without an ee_state
    for (Vertex& v : problem.vertices) {
      if (v.id == world_options.hand_vertex) v.pose.linear() = R_WE;
    }
  } catch (const executive::WorldError&) {
    // No observation yet: the episode's own first Observe reports it.
  }
  StatusPlanner planner(std::move(remote), status, names, ResolveForces(problem.actions), options.stop,
                        options.report_dir);

  executive::ExecutiveOptions exec;
  exec.max_actions = options.max_actions;
  exec.initial_goal_margin = options.initial_goal_margin;
  exec.reachability = arm.get();
  exec.request_id = options.robot;
  executive::EpisodeResult result;
  try {
    result = executive::RunEpisode(problem, world, planner, exec);
  } catch (const InvalidArgument& e) {
    return stopped(fmt::format("the candidate set's problem is unusable: {}", e.what()));
  }
  status.step = static_cast<std::uint32_t>(result.actions);
  status.replans = static_cast<std::uint32_t>(result.replans);
  if (!result.final_belief.empty()) {
    status.belief.clear();
    for (const auto& [name, p] : result.final_belief) status.belief.push_back(p);
  }
  if (!options.report_dir.empty()) {
    try {
      WriteReport(options.report_dir, result, problem);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gkplan-bridge[%s]: report: %s\n", options.robot.c_str(), e.what());
    }
  }
  const std::string outcome = fmt::format("{}: {} ({} actions, {} replans)", executive::ToString(result.stop),
                                          result.reason, result.actions, result.replans);
  if (result.success) {
    status.Publish(dds::EpisodeState::kSucceeded, outcome, true);
    status.Flush(std::chrono::milliseconds(2000));
    return kExitSuccess;
  }
  return stopped(outcome);
}

}  // namespace gkplan::bridge
