// SPDX-License-Identifier: Apache-2.0
// Perception's intermediate results as JSON, for users and tests
// (`gkplan-perception scene`; the format is in docs/perception.md).
#pragma once

#include <string>

#include "perception/pipeline.h"

namespace gkplan::perception {

/// The scene as a JSON object, everything in the camera frame C [m]:
/// `markers` [{id, pose: {position [x,y,z], orientation [w,x,y,z]}}] (X_CM),
/// `planes` [{normal, offset, inliers}] one per segment, n·p + offset = 0 with
/// |n| = 1 toward the camera, inliers = the segment's pixels;
/// `rectangles` [{plane, corners [4 × [x,y,z]]}] (plane indexes `planes`);
/// `axes` [{type "REVOLUTE"|"PRISMATIC", name, direction, point, rectangle}].
/// The schema is perception/scene.proto (gkplan.perception.v1.Scene), printed
/// by protobuf's JSON printer.
std::string SceneToJson(const Scene& scene);

/// SceneToJson of the result's scene plus what the grasp made of it:
/// `grasp`: {point [x,y,z] (C [m]), candidates [{name, axis}] (axis indexes
/// `axes`), warnings [string] (why there are no candidates, if there are none)}.
std::string SceneToJson(const PerceptionResult& result);

}  // namespace gkplan::perception
