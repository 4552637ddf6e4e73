// SPDX-License-Identifier: Apache-2.0
// A gkplan.v1.PlanningProblem in and out of a CandidateSet (rt/gkplan/candidates),
// through proto/convert, the project's one protobuf <-> core boundary.
#pragma once

#include <cstdint>

#include "gkplan/v1/gkplan.pb.h"
#include "robot_bridge/dds/messages.h"

namespace gkplan::dds {

/// A candidate set that carries `problem`: candidate_names are its
/// candidates' names, prior its belief (uniform when the belief is empty),
/// problem its protobuf encoding.
/// @param header stamp and frame (the frame of the problem's poses)
/// @param seq the publisher's sequence number of this set
/// @throws InvalidArgument naming the field (`problem.candidates[1].edges[0]...`)
///   when proto/convert rejects the problem.
CandidateSet PackCandidateSet(const v1::PlanningProblem& problem, const Header& header, std::uint64_t seq);

/// The planning problem `set` carries, checked by proto/convert.
/// @throws InvalidArgument
///   `problem: 12 bytes: not a gkplan.v1.PlanningProblem (protobuf decoding failed)`,
///   proto/convert's error (`problem.vertices[0].pose.orientation: ...`), or
///   `candidate_names[1]: "b": expected "hinge" (problem.candidates[1].name)` /
///   `prior[0]: 0.7: expected 0.5 (the problem's belief)` when the typed
///   fields disagree with the problem.
v1::PlanningProblem UnpackProblem(const CandidateSet& set);

}  // namespace gkplan::dds
