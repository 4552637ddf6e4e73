// SPDX-License-Identifier: Apache-2.0
// Parametric builders for the bundled objects: each with its true mechanism,
// the candidate set perception would propose, and the scene geometry the
// synthetic camera renders.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/problem.h"

namespace gkplan {

/// A box of the scene, for rendering. It moves with vertex `attached_to`
/// (empty = fixed to the world).
struct SceneBox {
  std::string name;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  ///< centre and orientation
  Eigen::Vector3d size = Eigen::Vector3d::Ones();          ///< full extents in B [m]
  std::string attached_to;
};

/// A tag36h11 fiducial drawn at a vertex: centred at the vertex, in the
/// vertex's xy-plane, facing along the vertex's +z (out of the surface).
struct SceneMarker {
  std::string vertex;  ///< "tag<id>"
  int tag_id = 0;
  double size = 0.05;  ///< edge of the black square [m]
  std::string family = "tag36h11";  ///< the tag family (the camera renders tag36h11)
};

struct Scenario {
  std::string name;
  std::string description;
  Problem problem;            ///< uniform belief over `problem.candidates`
  std::uint32_t truth = 0;    ///< index of the true mechanism in `problem.candidates`
  std::vector<SceneBox> boxes;
  std::vector<SceneMarker> markers;
};

/// The names MakeScenario accepts: drawer, cabinet, latched-door, fridge,
/// locked-cabinet, maybe-locked-cabinet.
std::vector<std::string> ScenarioNames();

/// Builds scenario `name`; `seed` places the markers (and, where a scenario
/// has a choice, picks the true mechanism, e.g. the cabinet's hinge side).
/// The same name and seed always give the same scenario.
/// @throws InvalidArgument for an unknown name, listing the known ones.
Scenario MakeScenario(std::string_view name, std::uint64_t seed = 0);

}  // namespace gkplan
