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

}  // namespace gkplan::executive
