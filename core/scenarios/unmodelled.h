// SPDX-License-Identifier: Apache-2.0
// Worlds whose true mechanism is none of the candidates perception proposes
// (docs/worlds.md, "Unmodelled worlds"): the bundled cabinet and drawer
// worlds (MakeWorld) with the truth's joint changed. The executive opens them
// by fitting the mechanism from the observed motion (docs/fit.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/scenarios/world.h"

namespace gkplan {

/// "cabinet-hinge-inset" (the cabinet's hinge axis 6 cm in from the door's
/// edge), "cabinet-slides-sideways" (the cabinet door slides in its own
/// plane, away from its handle, up to 0.5 m), "drawer-tilted-runner" (the
/// drawer's runner pitched 15 degrees down as it comes out).
std::vector<std::string> UnmodelledWorldNames();

/// The world `name` built from scenario seed `seed` (the hinge side of the
/// cabinet and the tag layout come from the seed, as in MakeScenario), its
/// camera noise drawn from `seed` too.
/// @throws InvalidArgument for an unknown name (the known ones listed).
WorldSpec MakeUnmodelledWorld(const std::string& name, std::uint64_t seed);

}  // namespace gkplan
