// SPDX-License-Identifier: Apache-2.0
// Which candidate of a problem is the world's truth, when the candidates are
// not built over the world's own vertices and edges (perception's vertex
// graph): by the axes of their joints. executive::TrueCandidate
// (executive.h) needs the same edges; executive::FirstAxis (render.h) reads a
// joint's axis in W.
#pragma once

#include <optional>
#include <string>

#include "core/problem.h"
#include "core/scenarios/world.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/render.h"

namespace gkplan::executive {

/// The axis of a mechanism's door joint, in W from `vertices`: the first
/// non-rigid mode of the first edge that has one and that no mode's
/// condition names (so a latch's handle, the edge the door's conditions
/// read, is passed over). Empty when there is no such joint (locked).
std::optional<AxisLine> DoorAxis(const Mechanism& mechanism, const std::vector<Vertex>& vertices);

/// True when some mode of `mechanism` has a condition (a latch holds a
/// joint until another edge's coordinate is in range).
bool IsLatched(const Mechanism& mechanism);

/// The candidate of `problem` that is the world's truth by its door joint
/// (DoorAxis): both none (locked, the all-rigid candidate), or latched as
/// the truth is (IsLatched: the latched door's truth matches only a
/// "latched-..." candidate, a plain door's only a plain one), the same kind
/// of joint, axes within `tolerance.axis_angle` (either sense) and, for
/// revolute joints, the candidate's axis point within
/// `tolerance.point_distance` of the true axis line. The lever's own axis is
/// not compared. The first such candidate; empty when none matches.
std::string TrueCandidateByAxis(const WorldSpec& world, const Problem& problem, const TruthTolerance& tolerance = {});

}  // namespace gkplan::executive
