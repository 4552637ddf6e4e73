// SPDX-License-Identifier: Apache-2.0
// gkplan.v1.World <-> WorldSpec (core/scenarios/world.h), and world files.
#pragma once

#include <string>

#include "core/scenarios/world.h"
#include "gkplan/v1/world.pb.h"

namespace gkplan::convert {

/// proto -> core. Validates what protobuf alone can get wrong (all-zero
/// quaternion, unspecified joint type, a goal without kind, ...) and then runs
/// ValidateWorld; unset optional fields take the defaults of docs/worlds.md.
/// @param path prefix for error paths: "world" gives
///   `world.truth.edges[1].modes[0].joint.axis: not a unit vector (|axis| = 0)`.
/// @throws InvalidArgument with that path, the value and what was expected.
WorldSpec WorldFromProto(const v1::World& msg, const std::string& path = "world");

/// core -> proto, every field written explicitly, so that
/// WorldFromProto(WorldToProto(w)) == w.
v1::World WorldToProto(const WorldSpec& world);

/// Parses and validates the JSON text of a world; `what` (the file name)
/// prefixes a JSON syntax error, "world" every field path.
/// @throws InvalidArgument.
WorldSpec ParseWorldJson(const std::string& json, const std::string& what);

}  // namespace gkplan::convert
