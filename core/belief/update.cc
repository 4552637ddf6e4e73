// SPDX-License-Identifier: Apache-2.0
// Eq. 4 of the paper (docs/design.md §6): b'(θ) ∝ N(z | SIM(x, θ, a), Σ) b(θ).
//
// Σ is isotropic per vertex: σp² on each position coordinate and σo² on the
// rotation angle between the predicted and the observed orientation. The
// Gaussian's normalising constant is the same for every candidate, so it is
// left out of the log-likelihood: only differences between candidates matter.
//
// SIM is the problem's backend (options.sim) with the problem's step, the one
// the planner uses, so a surprise here means the same thing as a surprise
// against the policy's predictions.
//
// Candidates with zero prior are not simulated: their posterior stays 0 and
// their log_likelihood is -infinity (no evidence can revive them, so their
// likelihood is never needed).
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>

#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "core/sim/simulator.h"
#include "core/util/format.h"

namespace gkplan {
namespace {

/// The squared, sigma-scaled error of one observed vertex.
double ScaledError(const Eigen::Isometry3d& predicted, const Eigen::Isometry3d& observed, double position_sigma,
                   double orientation_sigma) {
  const double dp = (observed.translation() - predicted.translation()).norm() / position_sigma;
  const double angle =
      Eigen::Quaterniond(predicted.rotation()).angularDistance(Eigen::Quaterniond(observed.rotation()));
  const double dq = angle / orientation_sigma;
  return dp * dp + dq * dq;
}

}  // namespace

BeliefUpdate UpdateBelief(const Problem& problem, const Eigen::Vector3d& force,
                          const std::vector<Observation>& observed, double position_sigma,
                          double orientation_sigma) {
  // `!(x > 0)` also rejects NaN.
  if (!(position_sigma > 0.0)) {
    throw InvalidArgument(Format("position_sigma: must be > 0 (got {})", FormatDouble(position_sigma)));
  }
  if (!(orientation_sigma > 0.0)) {
    throw InvalidArgument(Format("orientation_sigma: must be > 0 (got {})", FormatDouble(orientation_sigma)));
  }
  ValidateProblem(problem);
  CheckActionForce(force, problem.actions.step, "force");

  const VertexTable table(problem.vertices);
  std::vector<int> observed_index(observed.size());
  for (std::size_t k = 0; k < observed.size(); ++k) {
    observed_index[k] = table.Find(observed[k].vertex);
    if (observed_index[k] < 0) {
      throw InvalidArgument(Format("observed[{}].id: unknown vertex '{}' (expected the id of one of the problem's "
                                   "vertices)",
                                   k, observed[k].vertex));
    }
    const Eigen::Isometry3d& X = observed[k].pose;
    if (!X.matrix().allFinite()) {
      throw InvalidArgument(
          Format("observed[{}].pose: not finite ({}) (expected finite numbers)", k, DescribeNonFinite(X)));
    }
  }
  const std::string& action_vertex = problem.actions.vertex.empty() ? problem.goal.vertex : problem.actions.vertex;
  const int vertex = table.Find(action_vertex);

  const std::size_t n = problem.candidates.size();
  std::vector<double> prior = problem.belief;
  if (prior.empty()) prior.assign(n, 1.0 / static_cast<double>(n));

  BeliefUpdate out;
  out.log_likelihood.assign(n, -std::numeric_limits<double>::infinity());
  const State x = table.start_state();
  const std::unique_ptr<Simulator> sim = MakeSimulator(problem.options.sim, {problem.actions.step});
  // Per-vertex scaled errors of each simulated candidate, for worst_vertex.
  std::vector<std::vector<double>> errors(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(prior[i] > 0.0)) continue;
    const GkGraph graph(table, problem.candidates[i], Format("candidates[{}]", i));
    const State y = sim->Step(graph, x, vertex, force);
    double sum = 0.0;
    errors[i].resize(observed.size());
    for (std::size_t k = 0; k < observed.size(); ++k) {
      errors[i][k] = ScaledError(y[observed_index[k]], observed[k].pose, position_sigma, orientation_sigma);
      sum += errors[i][k];
    }
    out.log_likelihood[i] = -0.5 * sum;
  }

  // The most likely candidate among those with positive prior (ties: lowest index).
  int best = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(prior[i] > 0.0)) continue;
    if (best < 0 || out.log_likelihood[i] > out.log_likelihood[best]) best = static_cast<int>(i);
  }
  if (best >= 0 && !observed.empty()) {
    const std::vector<double>& e = errors[best];
    const auto worst = std::max_element(e.begin(), e.end()) - e.begin();
    out.worst_vertex = observed[worst].vertex;
  }

  // Every likelihood would underflow to 0 in linear space: no candidate
  // explains the observation, and dividing by the evidence would be 0/0.
  const double max_ll = best >= 0 ? out.log_likelihood[best] : -std::numeric_limits<double>::infinity();
  if (!(max_ll >= std::log(DBL_MIN))) {
    out.explained = false;
    out.belief = prior;
    return out;
  }

  // Log-sum-exp, shifted by the best log-posterior so the largest term is 1.
  std::vector<double> log_post(n, -std::numeric_limits<double>::infinity());
  double shift = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(prior[i] > 0.0)) continue;
    log_post[i] = std::log(prior[i]) + out.log_likelihood[i];
    shift = std::max(shift, log_post[i]);
  }
  double total = 0.0;
  out.belief.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(prior[i] > 0.0)) continue;
    out.belief[i] = std::exp(log_post[i] - shift);
    total += out.belief[i];
  }
  for (double& b : out.belief) b /= total;
  return out;
}

}  // namespace gkplan
