// SPDX-License-Identifier: Apache-2.0
// The one boundary between gkplan.v1 protobuf messages and core types, and the
// request handlers that the server and the in-process CLI share, so that both
// answer a request identically.
#pragma once

#include <grpcpp/support/status.h>

#include <string>
#include <vector>

#include "core/planner.h"
#include "core/scenarios/scenarios.h"
#include "gkplan/v1/gkplan.grpc.pb.h"

namespace gkplan::convert {

/// proto -> core. Validates everything protobuf-specific (all-zero quaternion,
/// unspecified joint type, both sphere_samples and forces set, ...) and then
/// runs ValidateProblem.
/// @param path prefix for error paths, e.g. "problem" gives
///   "problem.candidates[2].edges[0].modes[0].joint.axis: ...".
/// @throws InvalidArgument with that path, the value and what was expected;
///   Unimplemented (same path) for a valid problem naming a backend this build lacks.
Problem FromProto(const v1::PlanningProblem& msg, const std::string& path = "problem");

/// core -> proto (used by `gkplan scenario` and by perception). Every optional
/// field is written explicitly, so FromProto(ToProto(p)) == p.
v1::PlanningProblem ToProto(const Problem& problem);
/// core -> proto for a solve. `vertices` (the problem's) name the vertices of
/// each policy node's predicted state; without them the ids stay empty. A
/// kCancelled result (which HandlePlan never sends) maps to BUDGET_EXHAUSTED.
v1::PlanResponse ToProto(const PlanResult& result, const std::string& request_id,
                         const std::vector<Vertex>& vertices = {});

/// X_WV from a Pose: absent orientation = identity; a quaternion whose norm is
/// within 1e-3 of 1 is normalised.
/// @throws InvalidArgument (`path.orientation` / `path.position`) for an
///   all-zero, non-unit or non-finite quaternion, or a non-finite position.
Eigen::Isometry3d PoseFromProto(const v1::Pose& msg, const std::string& path);
v1::Pose PoseToProto(const Eigen::Isometry3d& X);

/// Pieces of a PlanningProblem, for messages that embed them (gkplan.v1.World).
/// They check what protobuf alone can get wrong (all-zero quaternion,
/// unspecified joint type, ...) with `path` in front of the field; the core
/// checks the rest.
/// @throws InvalidArgument naming the field path.
Eigen::Vector3d VecFromProto(const v1::Vec3& msg);
v1::Vec3 VecToProto(const Eigen::Vector3d& v);
Vertex VertexFromProto(const v1::Vertex& msg, const std::string& path);
v1::Vertex VertexToProto(const std::string& id, const Eigen::Isometry3d& pose, bool fixed);
Mechanism MechanismFromProto(const v1::Mechanism& msg, const std::string& path);
v1::Mechanism MechanismToProto(const Mechanism& mechanism);
Goal GoalFromProto(const v1::Goal& msg, const std::string& path);
v1::Goal GoalToProto(const Goal& goal);

/// Handlers shared by gkplan-server and the in-process CLI. Errors come back
/// as INVALID_ARGUMENT with the field path; a well-formed request for a SIM
/// backend this binary lacks (BULLET without gkplan_bullet registered) as
/// UNIMPLEMENTED; planning outcomes (budget,
/// infeasible) as OK with the status in the response; a set cancel flag as
/// CANCELLED; any other exception as INTERNAL. They never throw.
/// UpdateBelief and Simulate need `action` or `force` (else INVALID_ARGUMENT
/// `act: set action or force`); observed vertices are paths `observed[k]`.
grpc::Status HandlePlan(const v1::PlanRequest& request, const Termination& termination,
                        v1::PlanResponse* response);
grpc::Status HandleUpdateBelief(const v1::UpdateBeliefRequest& request,
                                v1::UpdateBeliefResponse* response);
grpc::Status HandleSimulate(const v1::SimulateRequest& request, v1::SimulateResponse* response);

/// JSON (protobuf's JsonStringToMessage / MessageToJsonString, lowerCamelCase).
/// @throws InvalidArgument naming `what` (e.g. the file name) and the parser's message.
void ParseJson(const std::string& json, google::protobuf::Message* msg, const std::string& what);
std::string ToJson(const google::protobuf::Message& msg);

/// The canonical name of a gRPC status code ("INVALID_ARGUMENT", ...), as
/// logs, recorded requests and the CLI print it.
const char* StatusCodeName(grpc::StatusCode code);

}  // namespace gkplan::convert
