// SPDX-License-Identifier: Apache-2.0
// Which candidate of a problem is the world's truth, when the candidates are
// not built over the world's own vertices and edges (perception's vertex
// graph): by the axes of their joints. executive::TrueCandidate
// (executive.h) needs the same edges; executive::FirstAxis (render.h) reads a
// joint's axis in W.
#pragma once

#include <string>

#include "core/problem.h"
#include "core/scenarios/world.h"
#include "robot_bridge/executive/executive.h"

namespace gkplan::executive {

/// The candidate of `problem` whose first articulated joint (FirstAxis) is
/// the truth's: both none (locked), or the same kind, axes within
/// `tolerance.axis_angle` (either sense) and, for revolute joints, the
/// candidate's axis point within `tolerance.point_distance` of the true axis
/// line. The first such candidate; empty when none matches.
std::string TrueCandidateByAxis(const WorldSpec& world, const Problem& problem, const TruthTolerance& tolerance = {});

}  // namespace gkplan::executive
