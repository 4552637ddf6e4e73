// SPDX-License-Identifier: Apache-2.0
#include "proto/convert/convert.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <exception>
#include <string_view>
#include <utility>

#include "core/sim/simulator.h"
#include "core/util/format.h"

namespace gkplan::convert {
namespace {

constexpr double kQuaternionNormTolerance = 1e-3;
constexpr double kPi = 3.14159265358979323846;

/// `path[index]`.
std::string Indexed(const std::string& path, std::size_t index) {
  return Format("{}[{}]", path, index);
}

/// `path.field`, or `field` alone when `path` is empty.
std::string Field(const std::string& path, const char* field) {
  return path.empty() ? std::string(field) : Format("{}.{}", path, field);
}

/// Throws InvalidArgument `path: ` followed by `fmt` formatted with `args`.
template <typename... Args>
[[noreturn]] void Fail(const std::string& path, std::string_view fmt, const Args&... args) {
  throw InvalidArgument(Format("{}: {}", path, Format(fmt, args...)));
}

/// Re-throws an InvalidArgument from the core with `path.` in front of its
/// (relative) field path.
template <typename F>
auto WithPrefix(const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    if (path.empty()) throw;
    throw InvalidArgument(Format("{}.{}", path, e.what()));
  } catch (const Unimplemented& e) {
    if (path.empty()) throw;
    throw Unimplemented(Format("{}.{}", path, e.what()));
  }
}

}  // namespace

Eigen::Vector3d VecFromProto(const v1::Vec3& msg) { return {msg.x(), msg.y(), msg.z()}; }

v1::Vec3 VecToProto(const Eigen::Vector3d& v) {
  v1::Vec3 msg;
  msg.set_x(v.x());
  msg.set_y(v.y());
  msg.set_z(v.z());
  return msg;
}

namespace {

const char* JointTypeName(int type) {
  switch (type) {
    case v1::JOINT_TYPE_UNSPECIFIED: return "JOINT_TYPE_UNSPECIFIED";
    case v1::RIGID: return "RIGID";
    case v1::PRISMATIC: return "PRISMATIC";
    case v1::REVOLUTE: return "REVOLUTE";
    default: return nullptr;
  }
}

/// The enum's name, or its number when it has none (an open proto3 enum can
/// carry any number, e.g. from JSON `"type": 7`).
std::string EnumText(const char* name, int value) {
  return name != nullptr ? std::string(name) : std::to_string(value);
}

Joint JointFromProto(const v1::Joint& msg, const std::string& path) {
  Joint joint;
  switch (msg.type()) {
    case v1::RIGID: joint.type = JointType::kRigid; break;
    case v1::PRISMATIC: joint.type = JointType::kPrismatic; break;
    case v1::REVOLUTE: joint.type = JointType::kRevolute; break;
    default:
      Fail(Field(path, "type"), "{} (expected RIGID, PRISMATIC or REVOLUTE)",
           EnumText(JointTypeName(msg.type()), msg.type()));
  }
  // A rigid joint needs no axis; an articulated joint without one gets the
  // zero vector so that ValidateProblem reports `not a unit vector (|axis| = 0)`.
  if (msg.has_axis()) {
    joint.axis = VecFromProto(msg.axis());
  } else if (joint.type != JointType::kRigid) {
    joint.axis = Eigen::Vector3d::Zero();
  }
  if (msg.has_point()) joint.point = VecFromProto(msg.point());
  joint.lower = msg.lower();
  joint.upper = msg.upper();
  return joint;
}

v1::Joint JointToProto(const Joint& joint) {
  v1::Joint msg;
  switch (joint.type) {
    case JointType::kRigid: msg.set_type(v1::RIGID); break;
    case JointType::kPrismatic: msg.set_type(v1::PRISMATIC); break;
    case JointType::kRevolute: msg.set_type(v1::REVOLUTE); break;
  }
  *msg.mutable_axis() = VecToProto(joint.axis);
  *msg.mutable_point() = VecToProto(joint.point);
  msg.set_lower(joint.lower);
  msg.set_upper(joint.upper);
  return msg;
}

}  // namespace

Vertex VertexFromProto(const v1::Vertex& msg, const std::string& path) {
  Vertex vertex;
  vertex.id = msg.id();
  if (msg.has_pose()) vertex.pose = PoseFromProto(msg.pose(), Field(path, "pose"));
  vertex.fixed = msg.fixed();
  return vertex;
}

v1::Vertex VertexToProto(const std::string& id, const Eigen::Isometry3d& pose, bool fixed) {
  v1::Vertex msg;
  msg.set_id(id);
  *msg.mutable_pose() = PoseToProto(pose);
  msg.set_fixed(fixed);
  return msg;
}

Mechanism MechanismFromProto(const v1::Mechanism& msg, const std::string& path) {
  Mechanism mechanism;
  mechanism.name = msg.name();
  mechanism.edges.reserve(static_cast<std::size_t>(msg.edges_size()));
  for (int e = 0; e < msg.edges_size(); ++e) {
    const v1::Edge& edge_msg = msg.edges(e);
    const std::string edge_path = Indexed(Field(path, "edges"), static_cast<std::size_t>(e));
    Edge edge;
    edge.id = edge_msg.id();
    edge.from = edge_msg.from();
    edge.to = edge_msg.to();
    for (int m = 0; m < edge_msg.modes_size(); ++m) {
      const v1::EdgeMode& mode_msg = edge_msg.modes(m);
      const std::string mode_path =
          Indexed(Field(edge_path, "modes"), static_cast<std::size_t>(m));
      EdgeMode mode;
      for (const v1::Condition& condition : mode_msg.when()) {
        mode.when.push_back({condition.edge(), condition.lower(), condition.upper()});
      }
      mode.joint = JointFromProto(mode_msg.joint(), Field(mode_path, "joint"));
      edge.modes.push_back(std::move(mode));
    }
    if (edge_msg.has_reference()) {
      edge.reference = PoseFromProto(edge_msg.reference(), Field(edge_path, "reference"));
    }
    mechanism.edges.push_back(std::move(edge));
  }
  return mechanism;
}

v1::Mechanism MechanismToProto(const Mechanism& mechanism) {
  v1::Mechanism msg;
  msg.set_name(mechanism.name);
  for (const Edge& edge : mechanism.edges) {
    v1::Edge* edge_msg = msg.add_edges();
    edge_msg->set_id(edge.id);
    edge_msg->set_from(edge.from);
    edge_msg->set_to(edge.to);
    for (const EdgeMode& mode : edge.modes) {
      v1::EdgeMode* mode_msg = edge_msg->add_modes();
      for (const Condition& condition : mode.when) {
        v1::Condition* condition_msg = mode_msg->add_when();
        condition_msg->set_edge(condition.edge);
        condition_msg->set_lower(condition.lower);
        condition_msg->set_upper(condition.upper);
      }
      *mode_msg->mutable_joint() = JointToProto(mode.joint);
    }
    if (edge.reference.has_value()) *edge_msg->mutable_reference() = PoseToProto(*edge.reference);
  }
  return msg;
}

Goal GoalFromProto(const v1::Goal& msg, const std::string& path) {
  Goal goal;
  goal.vertex = msg.vertex();
  switch (msg.kind_case()) {
    case v1::Goal::kDisplacement:
      goal.kind = Goal::Kind::kDisplacement;
      goal.displacement = msg.displacement();
      if (msg.has_origin()) goal.origin = VecFromProto(msg.origin());
      break;
    case v1::Goal::kTarget:
      goal.kind = Goal::Kind::kTarget;
      goal.target = PoseFromProto(msg.target(), Field(path, "target"));
      break;
    case v1::Goal::KIND_NOT_SET:
      Fail(path, "neither displacement nor target set (expected one)");
  }
  if (msg.has_position_tolerance()) goal.position_tolerance = msg.position_tolerance();
  if (msg.has_orientation_tolerance()) goal.orientation_tolerance = msg.orientation_tolerance();
  return goal;
}

v1::Goal GoalToProto(const Goal& goal) {
  v1::Goal msg;
  msg.set_vertex(goal.vertex);
  switch (goal.kind) {
    case Goal::Kind::kDisplacement:
      msg.set_displacement(goal.displacement);
      if (goal.origin) *msg.mutable_origin() = VecToProto(*goal.origin);
      break;
    case Goal::Kind::kTarget: *msg.mutable_target() = PoseToProto(goal.target); break;
  }
  msg.set_position_tolerance(goal.position_tolerance);
  // Absent means "any orientation", which the core spells as a value above π.
  if (goal.orientation_tolerance <= kPi) msg.set_orientation_tolerance(goal.orientation_tolerance);
  return msg;
}

namespace {

ActionSet ActionsFromProto(const v1::ActionSet& msg, const std::string& path) {
  ActionSet actions;
  actions.vertex = msg.vertex();
  if (msg.sphere_samples() != 0 && msg.forces_size() != 0) {
    Fail(path, "both sphere_samples ({}) and forces ({}) set (expected one)", msg.sphere_samples(),
         msg.forces_size());
  }
  if (msg.sphere_samples() != 0) actions.sphere_samples = msg.sphere_samples();
  actions.forces.reserve(static_cast<std::size_t>(msg.forces_size()));
  for (const v1::Vec3& force : msg.forces()) actions.forces.push_back(VecFromProto(force));
  if (msg.has_step()) actions.step = msg.step();
  return actions;
}

v1::ActionSet ActionsToProto(const ActionSet& actions) {
  v1::ActionSet msg;
  msg.set_vertex(actions.vertex);
  if (actions.forces.empty()) {
    msg.set_sphere_samples(actions.sphere_samples);
  } else {
    for (const Eigen::Vector3d& force : actions.forces) *msg.add_forces() = VecToProto(force);
  }
  msg.set_step(actions.step);
  return msg;
}

PlannerOptions OptionsFromProto(const v1::PlannerOptions& msg, const std::string& path) {
  PlannerOptions options;
  switch (msg.solver()) {
    case v1::SOLVER_UNSPECIFIED:
    case v1::LAO_STAR: options.solver = SolverKind::kLaoStar; break;
    case v1::VALUE_ITERATION: options.solver = SolverKind::kValueIteration; break;
    default:
      Fail(Field(path, "solver"), "{} (expected LAO_STAR or VALUE_ITERATION)",
           static_cast<int>(msg.solver()));
  }
  switch (msg.sim()) {
    case v1::SIM_BACKEND_UNSPECIFIED:
    case v1::KINEMATIC: options.sim = SimBackend::kKinematic; break;
    case v1::BULLET: options.sim = SimBackend::kBullet; break;
    default:
      Fail(Field(path, "sim"), "{} (expected KINEMATIC or BULLET)", static_cast<int>(msg.sim()));
  }
  if (msg.has_epsilon()) options.epsilon = msg.epsilon();
  options.max_expansions = msg.max_expansions();
  if (msg.has_dead_end_cost()) options.dead_end_cost = msg.dead_end_cost();
  if (msg.has_state_tolerance()) options.state_tolerance = msg.state_tolerance();
  return options;
}

v1::PlannerOptions OptionsToProto(const PlannerOptions& options) {
  v1::PlannerOptions msg;
  msg.set_solver(options.solver == SolverKind::kValueIteration ? v1::VALUE_ITERATION
                                                               : v1::LAO_STAR);
  msg.set_sim(options.sim == SimBackend::kBullet ? v1::BULLET : v1::KINEMATIC);
  msg.set_epsilon(options.epsilon);
  msg.set_max_expansions(options.max_expansions);
  msg.set_dead_end_cost(options.dead_end_cost);
  msg.set_state_tolerance(options.state_tolerance);
  return msg;
}

v1::PlanStatus StatusToProto(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOptimal: return v1::OPTIMAL;
    case PlanStatus::kBudgetExhausted: return v1::BUDGET_EXHAUSTED;
    case PlanStatus::kInfeasible: return v1::INFEASIBLE;
    // The API has no CANCELLED plan status (HandlePlan answers with the gRPC
    // status instead); a cancelled solve is a best-so-far policy.
    case PlanStatus::kCancelled: return v1::BUDGET_EXHAUSTED;
  }
  return v1::PLAN_STATUS_UNSPECIFIED;
}

/// The force of the request's `act` oneof.
template <typename Request>
Eigen::Vector3d ActForce(const Request& request, const Problem& problem) {
  switch (request.act_case()) {
    case Request::kAction: return ActionForce(problem, request.action());
    case Request::kForce: return VecFromProto(request.force());
    case Request::ACT_NOT_SET: break;
  }
  throw InvalidArgument("act: set action or force");
}

/// Runs `f`, mapping exceptions to gRPC statuses so that nothing escapes a
/// handler.
template <typename F>
grpc::Status Guarded(F&& f) {
  try {
    return f();
  } catch (const InvalidArgument& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const Unimplemented& e) {
    return {grpc::StatusCode::UNIMPLEMENTED, e.what()};
  } catch (const std::exception& e) {
    return {grpc::StatusCode::INTERNAL, e.what()};
  } catch (...) {
    return {grpc::StatusCode::INTERNAL, "unknown error"};
  }
}

/// Vertices with the ids and `fixed` flags of `table` and the poses of `x`;
/// ids stay empty when the sizes disagree.
void StateToProto(const State& x, const std::vector<Vertex>& table,
                  google::protobuf::RepeatedPtrField<v1::Vertex>* out) {
  const bool named = table.size() == x.size();
  for (std::size_t k = 0; k < x.size(); ++k) {
    *out->Add() = VertexToProto(named ? table[k].id : std::string(), x[k],
                                named && table[k].fixed);
  }
}

}  // namespace

Eigen::Isometry3d PoseFromProto(const v1::Pose& msg, const std::string& path) {
  const Eigen::Vector3d p = VecFromProto(msg.position());
  if (!p.allFinite()) {
    Fail(Field(path, "position"), "not finite ({}, {}, {}) (expected finite coordinates in metres)",
         FormatDouble(p.x()), FormatDouble(p.y()), FormatDouble(p.z()));
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p;
  if (msg.has_orientation()) {
    const v1::Quaternion& q_msg = msg.orientation();
    const std::string q_path = Field(path, "orientation");
    const Eigen::Quaterniond q(q_msg.w(), q_msg.x(), q_msg.y(), q_msg.z());
    if (!q.coeffs().allFinite()) {
      Fail(q_path, "not finite (w = {}, x = {}, y = {}, z = {}) (expected a unit quaternion)",
           FormatDouble(q.w()), FormatDouble(q.x()), FormatDouble(q.y()), FormatDouble(q.z()));
    }
    const double norm = q.coeffs().stableNorm();  // no overflow for huge components
    if (norm == 0.0) Fail(q_path, "all-zero quaternion (expected a unit quaternion)");
    if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
      Fail(q_path, "|q| = {} (expected a unit quaternion, |q| within {} of 1)", FormatDouble(norm),
           FormatDouble(kQuaternionNormTolerance));
    }
    X.linear() = q.normalized().toRotationMatrix();
  }
  return X;
}

v1::Pose PoseToProto(const Eigen::Isometry3d& X) {
  v1::Pose msg;
  *msg.mutable_position() = VecToProto(X.translation());
  const Eigen::Quaterniond q(X.rotation());
  v1::Quaternion* q_msg = msg.mutable_orientation();
  q_msg->set_w(q.w());
  q_msg->set_x(q.x());
  q_msg->set_y(q.y());
  q_msg->set_z(q.z());
  return msg;
}

Problem FromProto(const v1::PlanningProblem& msg, const std::string& path) {
  Problem problem;
  problem.vertices.reserve(static_cast<std::size_t>(msg.vertices_size()));
  for (int k = 0; k < msg.vertices_size(); ++k) {
    problem.vertices.push_back(VertexFromProto(
        msg.vertices(k), Indexed(Field(path, "vertices"), static_cast<std::size_t>(k))));
  }
  problem.candidates.reserve(static_cast<std::size_t>(msg.candidates_size()));
  for (int c = 0; c < msg.candidates_size(); ++c) {
    problem.candidates.push_back(MechanismFromProto(
        msg.candidates(c), Indexed(Field(path, "candidates"), static_cast<std::size_t>(c))));
  }
  problem.belief.assign(msg.belief().begin(), msg.belief().end());
  problem.goal = GoalFromProto(msg.goal(), Field(path, "goal"));
  problem.actions = ActionsFromProto(msg.actions(), Field(path, "actions"));
  if (msg.cost().has_per_action()) problem.cost.per_action = msg.cost().per_action();
  if (msg.cost().has_per_meter()) problem.cost.per_meter = msg.cost().per_meter();
  problem.options = OptionsFromProto(msg.options(), Field(path, "options"));
  WithPrefix(path, [&] { ValidateProblem(problem); });
  return problem;
}

v1::PlanningProblem ToProto(const Problem& problem) {
  v1::PlanningProblem msg;
  for (const Vertex& vertex : problem.vertices) {
    *msg.add_vertices() = VertexToProto(vertex.id, vertex.pose, vertex.fixed);
  }
  for (const Mechanism& mechanism : problem.candidates) {
    *msg.add_candidates() = MechanismToProto(mechanism);
  }
  for (double b : problem.belief) msg.add_belief(b);
  *msg.mutable_goal() = GoalToProto(problem.goal);
  *msg.mutable_actions() = ActionsToProto(problem.actions);
  msg.mutable_cost()->set_per_action(problem.cost.per_action);
  msg.mutable_cost()->set_per_meter(problem.cost.per_meter);
  *msg.mutable_options() = OptionsToProto(problem.options);
  return msg;
}

v1::PlanResponse ToProto(const PlanResult& result, const std::string& request_id,
                         const std::vector<Vertex>& vertices) {
  v1::PlanResponse msg;
  msg.set_request_id(request_id);
  msg.set_status(StatusToProto(result.status));
  msg.set_expected_cost(result.expected_cost);
  v1::Policy* policy = msg.mutable_policy();
  for (const PolicyNode& node : result.policy.nodes) {
    v1::PolicyNode* node_msg = policy->add_nodes();
    node_msg->set_id(node.id);
    StateToProto(node.vertices, vertices, node_msg->mutable_vertices());
    for (double b : node.belief) node_msg->add_belief(b);
    node_msg->set_goal(node.goal);
    node_msg->set_dead_end(node.dead_end);
    node_msg->set_frontier(node.frontier);
    node_msg->set_value(node.value);
    node_msg->set_action(node.action);
    *node_msg->mutable_force() = VecToProto(node.force);
    for (const Outcome& outcome : node.outcomes) {
      v1::Outcome* outcome_msg = node_msg->add_outcomes();
      outcome_msg->set_node(outcome.node);
      outcome_msg->set_probability(outcome.probability);
      for (std::uint32_t c : outcome.candidates) outcome_msg->add_candidates(c);
    }
  }
  v1::PlanStats* stats = msg.mutable_stats();
  stats->set_expansions(result.stats.expansions);
  stats->set_sim_calls(result.stats.sim_calls);
  stats->set_backups(result.stats.backups);
  stats->set_iterations(result.stats.iterations);
  stats->set_states_generated(result.stats.states_generated);
  stats->set_solution_size(result.stats.solution_size);
  stats->set_planning_ms(result.stats.planning_ms);
  return msg;
}

grpc::Status HandlePlan(const v1::PlanRequest& request, const Termination& termination,
                        v1::PlanResponse* response) {
  return Guarded([&]() -> grpc::Status {
    const Problem problem = FromProto(request.problem(), "problem");
    const PlanResult result = WithPrefix("problem", [&] { return Plan(problem, termination); });
    if (result.status == PlanStatus::kCancelled) {
      return {grpc::StatusCode::CANCELLED, "planning cancelled"};
    }
    *response = ToProto(result, request.request_id(), problem.vertices);
    return grpc::Status::OK;
  });
}

grpc::Status HandleUpdateBelief(const v1::UpdateBeliefRequest& request,
                                v1::UpdateBeliefResponse* response) {
  return Guarded([&]() -> grpc::Status {
    const Problem problem = FromProto(request.problem(), "problem");
    const Eigen::Vector3d force = ActForce(request, problem);
    std::vector<Observation> observed;
    observed.reserve(static_cast<std::size_t>(request.observed_size()));
    for (int k = 0; k < request.observed_size(); ++k) {
      const v1::Vertex& vertex = request.observed(k);
      const std::string path = Field(Indexed("observed", static_cast<std::size_t>(k)), "pose");
      if (!vertex.has_pose()) Fail(path, "missing (expected the observed pose)");
      observed.push_back({vertex.id(), PoseFromProto(vertex.pose(), path)});
    }
    const double position_sigma =
        request.has_position_sigma() ? request.position_sigma() : 0.01;
    const double orientation_sigma =
        request.has_orientation_sigma() ? request.orientation_sigma() : 0.05;
    const BeliefUpdate update =
        UpdateBelief(problem, force, observed, position_sigma, orientation_sigma);
    response->Clear();
    for (double b : update.belief) response->add_belief(b);
    for (double l : update.log_likelihood) response->add_log_likelihood(l);
    response->set_explained(update.explained);
    response->set_worst_vertex(update.worst_vertex);
    return grpc::Status::OK;
  });
}

grpc::Status HandleSimulate(const v1::SimulateRequest& request, v1::SimulateResponse* response) {
  return Guarded([&]() -> grpc::Status {
    const Problem problem = FromProto(request.problem(), "problem");
    const Eigen::Vector3d force = ActForce(request, problem);
    const State x = Simulate(problem, request.candidate(), force);
    response->Clear();
    StateToProto(x, problem.vertices, response->mutable_vertices());
    return grpc::Status::OK;
  });
}

void ParseJson(const std::string& json, google::protobuf::Message* msg, const std::string& what) {
  google::protobuf::util::JsonParseOptions options;
  const auto status = google::protobuf::util::JsonStringToMessage(json, msg, options);
  if (!status.ok()) {
    std::string message(status.message());
    // The parser quotes the offending input, which may be binary or span
    // lines: keep one line of printable ASCII.
    for (char& c : message) {
      const auto byte = static_cast<unsigned char>(c);
      if (byte < 0x20 || byte > 0x7e) c = c == '\n' ? ' ' : '?';
    }
    throw InvalidArgument(Format("{}: invalid {} JSON ({})", what, msg->GetTypeName(), message));
  }
}

std::string ToJson(const google::protobuf::Message& msg) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = false;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(msg, &json, options);
  if (!status.ok()) {
    throw std::runtime_error(
        Format("cannot print {} as JSON: {}", msg.GetTypeName(), status.message()));
  }
  return json;
}

const char* StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    default: return "UNKNOWN";
  }
}

}  // namespace gkplan::convert
