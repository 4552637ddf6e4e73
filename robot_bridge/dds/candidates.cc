// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/dds/candidates.h"

#include <fmt/format.h>

#include <cmath>

#include "core/gkgraph/types.h"
#include "proto/convert/convert.h"
#include "robot_bridge/dds/internal.h"

namespace gkplan::dds {
namespace {

/// The problem's belief, or uniform when it has none.
std::vector<double> PriorOf(const v1::PlanningProblem& problem) {
  if (problem.belief_size() > 0) return {problem.belief().begin(), problem.belief().end()};
  const int n = problem.candidates_size();
  return std::vector<double>(static_cast<std::size_t>(n), n > 0 ? 1.0 / n : 0.0);
}

}  // namespace

CandidateSet PackCandidateSet(const v1::PlanningProblem& problem, const Header& header, std::uint64_t seq) {
  convert::FromProto(problem, "problem");
  CandidateSet set;
  set.header = header;
  set.seq = seq;
  for (const v1::Mechanism& candidate : problem.candidates()) set.candidate_names.push_back(candidate.name());
  set.prior = PriorOf(problem);
  if (!problem.SerializeToString(&set.problem)) {
    throw InvalidArgument("problem: cannot be encoded (protobuf serialization failed)");
  }
  return set;
}

v1::PlanningProblem UnpackProblem(const CandidateSet& set) {
  v1::PlanningProblem problem;
  if (!problem.ParseFromString(set.problem)) {
    throw InvalidArgument(fmt::format(
        "problem: {} bytes: not a gkplan.v1.PlanningProblem (protobuf decoding failed)", set.problem.size()));
  }
  convert::FromProto(problem, "problem");
  if (set.candidate_names.size() != static_cast<std::size_t>(problem.candidates_size())) {
    throw InvalidArgument(fmt::format("candidate_names: {} names: expected {} (problem.candidates)",
                                      set.candidate_names.size(), problem.candidates_size()));
  }
  for (int i = 0; i < problem.candidates_size(); ++i) {
    const std::string& name = set.candidate_names[static_cast<std::size_t>(i)];
    if (name != problem.candidates(i).name()) {
      throw InvalidArgument(fmt::format("candidate_names[{}]: \"{}\": expected \"{}\" (problem.candidates[{}].name)",
                                        i, name, problem.candidates(i).name(), i));
    }
  }
  const std::vector<double> prior = PriorOf(problem);
  if (set.prior.size() != prior.size()) {
    throw InvalidArgument(fmt::format("prior: {} entries: expected {} (the problem's belief)", set.prior.size(),
                                      prior.size()));
  }
  for (std::size_t i = 0; i < prior.size(); ++i) {
    if (!(std::abs(set.prior[i] - prior[i]) <= 1e-9)) {
      throw InvalidArgument(
          fmt::format("prior[{}]: {}: expected {} (the problem's belief)", i, set.prior[i], prior[i]));
    }
  }
  return problem;
}

std::optional<std::string> Validate(const CandidateSet& msg) {
  if (auto error = internal::CheckCandidateFields(msg)) return error;
  try {
    UnpackProblem(msg);
  } catch (const InvalidArgument& e) {
    return std::string(e.what());
  }
  return std::nullopt;
}

}  // namespace gkplan::dds
