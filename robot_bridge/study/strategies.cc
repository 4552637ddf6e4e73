// SPDX-License-Identifier: Apache-2.0
#include "robot_bridge/study/strategies.h"

#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "core/belief/belief.h"
#include "core/bmdp/belief_mdp.h"
#include "core/planner.h"
#include "core/util/format.h"
#include "proto/convert/convert.h"

namespace gkplan::study {
namespace {

constexpr std::array<Strategy, 5> kAll{Strategy::kGkplan, Strategy::kValueIteration, Strategy::kMostLikely,
                                       Strategy::kIdentifyFirst, Strategy::kOracle};

/// The request's belief, uniform when it is empty.
std::vector<double> BeliefOf(const v1::PlanningProblem& p) {
  std::vector<double> b(p.belief().begin(), p.belief().end());
  if (b.empty() && p.candidates_size() > 0) b.assign(p.candidates_size(), 1.0 / p.candidates_size());
  return b;
}

/// The first most likely candidate.
int MostLikely(const std::vector<double>& b) {
  return static_cast<int>(std::max_element(b.begin(), b.end()) - b.begin());
}

/// `request` with every candidate but `k` at belief 0.
v1::PlanRequest Believing(const v1::PlanRequest& request, int k) {
  v1::PlanRequest out = request;
  v1::PlanningProblem* p = out.mutable_problem();
  p->clear_belief();
  for (int i = 0; i < p->candidates_size(); ++i) p->add_belief(i == k ? 1.0 : 0.0);
  return out;
}

v1::PlanRequest WithBudget(v1::PlanRequest request, std::uint64_t max_expansions) {
  if (max_expansions > 0) request.mutable_problem()->mutable_options()->set_max_expansions(max_expansions);
  return request;
}

/// Plans with `inner`, timed in the calling thread's CPU time.
class ThreadCpuTimedPlanner final : public executive::Planner {
 public:
  explicit ThreadCpuTimedPlanner(executive::Planner& inner) : inner_(inner) {}
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    const double start = ThreadCpuMs();
    const grpc::Status status = inner_.Plan(request, response);
    response->mutable_stats()->set_planning_ms(ThreadCpuMs() - start);
    return status;
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner_.UpdateBelief(request, response);
  }

 private:
  executive::Planner& inner_;
};

/// LAO* or value iteration on the request's own belief MDP.
class SolverPlanner final : public executive::Planner {
 public:
  SolverPlanner(executive::Planner& inner, v1::Solver solver, std::uint64_t max_expansions)
      : inner_(inner), solver_(solver), max_expansions_(max_expansions) {}
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    v1::PlanRequest r = WithBudget(request, max_expansions_);
    r.mutable_problem()->mutable_options()->set_solver(solver_);
    return inner_.Plan(r, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner_.UpdateBelief(request, response);
  }

 private:
  executive::Planner& inner_;
  v1::Solver solver_;
  std::uint64_t max_expansions_;
};

/// Plans for one candidate as if it were certain: the most likely one of
/// each request (most-likely), or a fixed one (oracle).
class OneCandidatePlanner final : public executive::Planner {
 public:
  /// `fixed` < 0: the most likely candidate of each request.
  OneCandidatePlanner(executive::Planner& inner, int fixed, std::uint64_t max_expansions)
      : inner_(inner), fixed_(fixed), max_expansions_(max_expansions) {}
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    if (fixed_ >= 0) {
      if (fixed_ >= request.problem().candidates_size()) {
        return {grpc::StatusCode::INVALID_ARGUMENT,
                Format("oracle_candidate: {} (expected an index below {}, the number of candidates)", fixed_,
                       request.problem().candidates_size())};
      }
      return inner_.Plan(WithBudget(Believing(request, fixed_), max_expansions_), response);
    }
    // The most likely candidate first; when the goal cannot be reached under
    // it (a hinge through the handle, a lock), the next most likely, as a
    // user would, rather than giving up on a tie of the uniform prior.
    const std::vector<double> b = BeliefOf(request.problem());
    std::vector<int> order;
    for (int i = 0; i < static_cast<int>(b.size()); ++i) {
      if (b[i] > 0.0) order.push_back(i);
    }
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return b[x] > b[y]; });
    double ms = 0.0;
    std::uint64_t expansions = 0, sim_calls = 0;
    grpc::Status status = grpc::Status::OK;
    for (int k : order) {
      status = inner_.Plan(WithBudget(Believing(request, k), max_expansions_), response);
      if (!status.ok()) return status;
      ms += response->stats().planning_ms();
      expansions += response->stats().expansions();
      sim_calls += response->stats().sim_calls();
      bool stuck = response->status() == v1::INFEASIBLE;
      for (const v1::PolicyNode& n : response->policy().nodes()) stuck = stuck || (n.id() == 0 && n.dead_end());
      if (!stuck) break;
    }
    response->mutable_stats()->set_planning_ms(ms);
    response->mutable_stats()->set_expansions(expansions);
    response->mutable_stats()->set_sim_calls(sim_calls);
    return status;
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner_.UpdateBelief(request, response);
  }

 private:
  executive::Planner& inner_;
  int fixed_;
  std::uint64_t max_expansions_;
};

/// Entropy-minimising actions until one candidate reaches the threshold,
/// then LAO* for that candidate alone.
class IdentifyFirstPlanner final : public executive::Planner {
 public:
  IdentifyFirstPlanner(executive::Planner& inner, const StrategyOptions& options) : inner_(inner), options_(options) {}

  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    const double start = ThreadCpuMs();
    const std::vector<double> belief = BeliefOf(request.problem());
    if (belief.empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "problem.candidates: empty"};
    const int best = MostLikely(belief);
    if (belief[best] >= options_.identify_threshold) return PlanFor(request, best, response, 0, 0.0);

    Problem problem;
    EntropyTable table;
    try {
      problem = convert::FromProto(request.problem(), "problem");
      table = CalcExpectedEntropies(problem, options_.position_sigma, options_.orientation_sigma);
    } catch (const InvalidArgument& e) {
      return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
    }
    // The least expected entropy; among equals the action expected to carry
    // the goal vertex farthest (an identifying push may as well open).
    std::size_t a = 0;
    for (std::size_t i = 1; i < table.actions.size(); ++i) {
      const ActionEntropy& c = table.actions[i];
      const ActionEntropy& b = table.actions[a];
      if (c.expected_entropy < b.expected_entropy - 1e-9 ||
          (c.expected_entropy <= b.expected_entropy + 1e-9 && c.expected_travel > b.expected_travel + 1e-9)) {
        a = i;
      }
    }
    const ActionEntropy& chosen = table.actions[a];
    if (!(chosen.expected_entropy < Entropy(belief) - 1e-9)) {
      // No action tells the candidates left apart: plan for the most likely.
      return PlanFor(request, best, response, table.sim_calls, ThreadCpuMs() - start);
    }

    response->Clear();
    response->set_request_id(request.request_id());
    // A one-step policy whose outcomes are all frontier nodes: the executive
    // replans after the action whatever it sees.
    response->set_status(v1::BUDGET_EXHAUSTED);
    v1::PolicyNode* root = response->mutable_policy()->add_nodes();
    root->set_id(0);
    for (const Vertex& v : problem.vertices) *root->add_vertices() = convert::VertexToProto(v.id, v.pose, v.fixed);
    for (double b : belief) root->add_belief(b);
    root->set_value(chosen.expected_entropy);
    root->set_action(static_cast<int>(a));
    *root->mutable_force() = convert::VecToProto(ActionForce(problem, static_cast<std::uint32_t>(a)));
    for (std::size_t g = 0; g < chosen.outcomes.size(); ++g) {
      const auto id = static_cast<std::uint32_t>(g + 1);
      v1::Outcome* o = root->add_outcomes();
      o->set_node(id);
      o->set_probability(chosen.probability[g]);
      for (std::uint32_t c : chosen.candidates[g]) o->add_candidates(c);
    }
    for (std::size_t g = 0; g < chosen.outcomes.size(); ++g) {
      v1::PolicyNode* n = response->mutable_policy()->add_nodes();
      n->set_id(static_cast<std::uint32_t>(g + 1));
      for (std::size_t k = 0; k < problem.vertices.size(); ++k) {
        const Vertex& v = problem.vertices[k];
        *n->add_vertices() = convert::VertexToProto(v.id, chosen.outcomes[g][k], v.fixed);
      }
      for (double b : chosen.posterior[g]) n->add_belief(b);
      n->set_value(Entropy(chosen.posterior[g]));
      n->set_action(-1);
      n->set_frontier(true);
    }
    v1::PlanStats* stats = response->mutable_stats();
    stats->set_expansions(1);  // one belief state, every action tried
    stats->set_sim_calls(table.sim_calls);
    stats->set_solution_size(static_cast<std::uint32_t>(1 + chosen.outcomes.size()));
    stats->set_planning_ms(ThreadCpuMs() - start);
    return grpc::Status::OK;
  }

  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner_.UpdateBelief(request, response);
  }

 private:
  /// LAO* for candidate `k` alone, its stats with the entropy step's added.
  grpc::Status PlanFor(const v1::PlanRequest& request, int k, v1::PlanResponse* response, std::uint64_t sim_calls,
                       double ms) {
    const grpc::Status status = inner_.Plan(WithBudget(Believing(request, k), options_.max_expansions), response);
    if (status.ok()) {
      v1::PlanStats* stats = response->mutable_stats();
      stats->set_sim_calls(stats->sim_calls() + sim_calls);
      stats->set_planning_ms(stats->planning_ms() + ms);
    }
    return status;
  }

  executive::Planner& inner_;
  StrategyOptions options_;
};

}  // namespace

const char* ToString(Strategy strategy) {
  switch (strategy) {
    case Strategy::kGkplan: return "gkplan";
    case Strategy::kValueIteration: return "value-iteration";
    case Strategy::kMostLikely: return "most-likely";
    case Strategy::kIdentifyFirst: return "identify-first";
    case Strategy::kOracle: return "oracle";
  }
  return "unknown";
}

std::vector<Strategy> AllStrategies() { return {kAll.begin(), kAll.end()}; }

Strategy ParseStrategy(std::string_view name, std::string_view path) {
  std::string known;
  for (Strategy s : kAll) {
    if (name == ToString(s)) return s;
    known += (known.empty() ? "" : ", ") + std::string(ToString(s));
  }
  throw InvalidArgument(Format("{}: unknown strategy '{}' (expected one of {})", path, name, known));
}

std::unique_ptr<executive::Planner> MakeStrategyPlanner(Strategy strategy, executive::Planner& inner,
                                                        const StrategyOptions& options) {
  switch (strategy) {
    case Strategy::kGkplan: return std::make_unique<SolverPlanner>(inner, v1::LAO_STAR, options.max_expansions);
    case Strategy::kValueIteration:
      return std::make_unique<SolverPlanner>(inner, v1::VALUE_ITERATION, options.max_expansions);
    case Strategy::kMostLikely: return std::make_unique<OneCandidatePlanner>(inner, -1, options.max_expansions);
    case Strategy::kIdentifyFirst:
      if (!(options.identify_threshold > 0.0 && options.identify_threshold <= 1.0)) {
        throw InvalidArgument(
            Format("identify_threshold: {} (expected a probability in (0, 1])", options.identify_threshold));
      }
      return std::make_unique<IdentifyFirstPlanner>(inner, options);
    case Strategy::kOracle:
      if (options.oracle_candidate < 0) {
        throw InvalidArgument(Format("oracle_candidate: {} (expected the index of the true candidate, >= 0)",
                                     options.oracle_candidate));
      }
      return std::make_unique<OneCandidatePlanner>(inner, options.oracle_candidate, options.max_expansions);
  }
  throw InvalidArgument("strategy: unknown");
}

double ThreadCpuMs() {
  timespec t{};
  // The calling thread's own clock exists on Linux; failing is a broken invariant.
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) != 0) std::abort();
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

std::unique_ptr<executive::Planner> MakeThreadCpuTimedPlanner(executive::Planner& inner) {
  return std::make_unique<ThreadCpuTimedPlanner>(inner);
}

double Entropy(const std::vector<double>& belief) {
  double h = 0.0;
  for (double b : belief) {
    if (b > 0.0) h -= b * std::log(b);
  }
  return h;
}

EntropyTable CalcExpectedEntropies(const Problem& problem, double position_sigma, double orientation_sigma) {
  const BeliefMdp mdp(problem);
  const std::size_t n = mdp.num_candidates();
  std::vector<double> b = problem.belief;
  if (b.empty()) b.assign(n, 1.0 / static_cast<double>(n));
  double total = 0.0;
  for (double p : b) total += p;
  for (double& p : b) p /= total;
  std::uint64_t live = 0;
  for (double p : b) live += p > 0.0 ? 1 : 0;

  const int goal = mdp.goal_vertex();
  const Eigen::Vector3d origin =
      problem.goal.origin ? *problem.goal.origin : Eigen::Vector3d(mdp.start()[goal].translation());
  EntropyTable table;
  for (const Eigen::Vector3d& force : mdp.forces()) {
    ActionEntropy a;
    for (std::size_t i = 0; i < n; ++i) {
      if (!(b[i] > 0.0)) continue;
      const State y = mdp.simulator().Step(mdp.graphs()[i], mdp.start(), mdp.action_vertex(), force);
      ++table.sim_calls;
      a.expected_travel += b[i] * (y[goal].translation() - origin).norm();
      std::size_t g = 0;
      while (g < a.outcomes.size() && !mdp.SameMovable(a.outcomes[g], y)) ++g;
      if (g == a.outcomes.size()) {
        a.outcomes.push_back(y);
        a.candidates.emplace_back();
        a.probability.push_back(0.0);
      }
      a.candidates[g].push_back(static_cast<std::uint32_t>(i));
      a.probability[g] += b[i];
    }
    for (const State& y : a.outcomes) {
      // The outcome seen exactly as predicted: every movable vertex.
      std::vector<Observation> seen;
      for (std::size_t k = 0; k < problem.vertices.size(); ++k) {
        if (!problem.vertices[k].fixed) seen.push_back({problem.vertices[k].id, y[k]});
      }
      const BeliefUpdate u = UpdateBelief(problem, force, seen, position_sigma, orientation_sigma);
      table.sim_calls += live;
      a.posterior.push_back(u.belief);
    }
    for (std::size_t g = 0; g < a.outcomes.size(); ++g) a.expected_entropy += a.probability[g] * Entropy(a.posterior[g]);
    table.actions.push_back(std::move(a));
  }
  return table;
}

}  // namespace gkplan::study
