// SPDX-License-Identifier: Apache-2.0
// Fuzz target: a world file (docs/worlds.md) as JSON (ParseWorldJson, what
// `gkplan world FILE` and the simulated world read) or a binary gkplan.v1.World;
// a valid world round-trips through WorldToProto and its truth problem is
// planned under a small expansion budget.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/gkgraph/types.h"
#include "core/planner.h"
#include "proto/convert/world.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/requests.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace gkplan;
  WorldSpec world;
  try {
    if (fuzz::LooksLikeJson(data, size)) {
      world = convert::ParseWorldJson(std::string(reinterpret_cast<const char*>(data), size), "fuzz.world.json");
    } else {
      v1::World msg;
      if (!msg.ParseFromArray(data, static_cast<int>(size))) return 0;
      world = convert::WorldFromProto(msg);
    }
  } catch (const InvalidArgument& e) {
    fuzz::Require(std::string(e.what()).size() > 0, "world: an error without a message");
    return 0;
  }
  try {
    convert::WorldFromProto(convert::WorldToProto(world));
  } catch (const InvalidArgument& e) {
    fuzz::Require(false, std::string("a valid world does not round-trip: ") + e.what());
  }
  const server::ServerLimits limits = fuzz::FuzzLimits();
  if (world.vertices.size() > limits.max_vertices || world.truth.edges.size() > limits.max_edges) return 0;
  Problem problem = TruthProblem(world);
  problem.options.max_expansions = fuzz::kFuzzExpansions;
  try {
    const PlanResult result = Plan(problem, Termination().WithMaxExpansions(fuzz::kFuzzExpansions));
    fuzz::Require(result.status != PlanStatus::kCancelled, "Plan: cancelled without a cancel flag");
  } catch (const InvalidArgument& e) {
    fuzz::Require(false, std::string("the truth problem of a valid world is invalid: ") + e.what());
  }
  return 0;
}
