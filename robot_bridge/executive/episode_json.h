// SPDX-License-Identifier: Apache-2.0
// episode.json: an EpisodeResult as gkplan.v1.Episode (proto/gkplan/v1/
// episode.proto) in protobuf's JSON mapping (lowerCamelCase field names).
#pragma once

#include <string>

#include "gkplan/v1/episode.pb.h"
#include "robot_bridge/executive/executive.h"

namespace gkplan::executive {

v1::Episode EpisodeToProto(const EpisodeResult& result);
/// Pretty-printed JSON of EpisodeToProto(result), ending in a newline.
std::string EpisodeToJson(const EpisodeResult& result);

/// The inverse of EpisodeToProto: the EpisodeResult an episode.json describes
/// (e.g. to re-render its pictures once the truth is known). `path` names the
/// message in errors.
/// @throws InvalidArgument naming the field path, e.g. `episode.json.stop:
///   "DONE": expected GOAL_REACHED, CANNOT_OPEN, ...`, or a bad pose.
EpisodeResult EpisodeFromProto(const v1::Episode& msg, const std::string& path);

}  // namespace gkplan::executive
