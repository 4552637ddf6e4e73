// SPDX-License-Identifier: Apache-2.0
#include "core/problem.h"

#include <cmath>
#include <numbers>

#include "core/util/format.h"

namespace gkplan {

std::vector<Eigen::Vector3d> SphereForces(std::uint32_t n) {
  std::vector<Eigen::Vector3d> forces;
  forces.reserve(n);
  // Spherical Fibonacci: equal-area latitude bands, longitudes advanced by the
  // golden angle, so any n gives a near-uniform, deterministic set.
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (std::uint32_t i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    forces.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return forces;
}

std::vector<Eigen::Vector3d> ResolveForces(const ActionSet& actions) {
  if (!actions.forces.empty()) return actions.forces;
  return SphereForces(actions.sphere_samples);
}

void CheckActionForce(const Eigen::Vector3d& force, double step, const std::string& path) {
  if (!force.allFinite()) {
    throw InvalidArgument(Format("{}: not finite ({}, {}, {}) (expected finite components)", path,
                                 FormatDouble(force.x()), FormatDouble(force.y()), FormatDouble(force.z())));
  }
  const double travel = step * force.stableNorm();  // no overflow for |f| past 1e154
  if (!(travel <= kMaxActionTravel)) {
    throw InvalidArgument(Format("{}: ({}, {}, {}) moves its vertex {} m per action at actions.step {} m (expected "
                                 "step x |force| at most {} m)",
                                 path, FormatDouble(force.x()), FormatDouble(force.y()), FormatDouble(force.z()),
                                 FormatDouble(travel), FormatDouble(step), FormatDouble(kMaxActionTravel)));
  }
}

}  // namespace gkplan
