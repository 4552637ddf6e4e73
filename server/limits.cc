// SPDX-License-Identifier: Apache-2.0
#include "server/limits.h"

#include <fmt/format.h>

#include <cstdint>

namespace gkplan::server {
namespace {

grpc::Status Exceeds(const std::string& path, std::uint64_t value, const char* what,
                     const char* flag, std::uint64_t limit) {
  return {grpc::StatusCode::RESOURCE_EXHAUSTED,
          fmt::format("{}: {} {} exceed the server limit --{} = {}", path, value, what, flag, limit)};
}

}  // namespace

grpc::Status CheckLimits(const v1::PlanningProblem& problem, const ServerLimits& limits,
                         const std::string& path) {
  const auto vertices = static_cast<std::uint64_t>(problem.vertices_size());
  if (vertices > limits.max_vertices) {
    return Exceeds(path + ".vertices", vertices, "vertices", "max-vertices", limits.max_vertices);
  }
  const auto candidates = static_cast<std::uint64_t>(problem.candidates_size());
  if (candidates > limits.max_candidates) {
    return Exceeds(path + ".candidates", candidates, "candidates", "max-candidates",
                   limits.max_candidates);
  }
  std::uint64_t edges = 0;
  for (const auto& candidate : problem.candidates()) {
    edges += static_cast<std::uint64_t>(candidate.edges_size());
  }
  if (edges > limits.max_edges) {
    return Exceeds(path + ".candidates", edges, "edges in total", "max-edges", limits.max_edges);
  }
  const auto& actions = problem.actions();
  if (actions.forces_size() > 0) {
    const auto forces = static_cast<std::uint64_t>(actions.forces_size());
    if (forces > limits.max_actions) {
      return Exceeds(path + ".actions.forces", forces, "actions", "max-actions", limits.max_actions);
    }
  } else if (actions.sphere_samples() > limits.max_actions) {
    return Exceeds(path + ".actions.sphere_samples", actions.sphere_samples(), "actions",
                   "max-actions", limits.max_actions);
  }
  return grpc::Status::OK;
}

grpc::Status CheckLimits(const v1::PlanRequest& request, const ServerLimits& limits) {
  if (auto status = CheckLimits(request.problem(), limits); !status.ok()) return status;
  const std::uint64_t expansions = request.problem().options().max_expansions();
  if (expansions > limits.max_expansions) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            fmt::format("problem.options.max_expansions: {} expansions exceed the server limit "
                        "--max-expansions = {}",
                        expansions, limits.max_expansions)};
  }
  return grpc::Status::OK;
}

grpc::Status CheckLimits(const v1::UpdateBeliefRequest& request, const ServerLimits& limits) {
  if (auto status = CheckLimits(request.problem(), limits); !status.ok()) return status;
  const auto observed = static_cast<std::uint64_t>(request.observed_size());
  if (observed > limits.max_vertices) {
    return Exceeds("observed", observed, "vertices", "max-vertices", limits.max_vertices);
  }
  return grpc::Status::OK;
}

grpc::Status CheckLimits(const v1::SimulateRequest& request, const ServerLimits& limits) {
  return CheckLimits(request.problem(), limits);
}

}  // namespace gkplan::server
