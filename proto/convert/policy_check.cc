// SPDX-License-Identifier: Apache-2.0
#include "proto/convert/policy_check.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <vector>

#include "core/util/format.h"
#include "proto/convert/convert.h"

namespace gkplan::convert {
namespace {

constexpr double kProbabilityTolerance = 1e-9;
constexpr double kPoseTolerance = 1e-9;  // [m] and rotation-matrix entries

/// Shortest text that reads back as the same double.
std::string Num(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string Vec(const Eigen::Vector3d& v) { return Format("({}, {}, {})", Num(v.x()), Num(v.y()), Num(v.z())); }

/// Equal within `tolerance`, relative to the larger magnitude when above 1.
bool Near(double a, double b, double tolerance) {
  return std::abs(a - b) <= tolerance * std::max({1.0, std::abs(a), std::abs(b)});
}

std::string CandidateList(const std::vector<bool>& in) {
  std::string text;
  for (std::size_t k = 0; k < in.size(); ++k) {
    if (!in[k]) continue;
    text += (text.empty() ? "" : ", ") + std::to_string(k);
  }
  return "{" + text + "}";
}

bool Terminal(const v1::PolicyNode& node) { return node.goal() || node.dead_end() || node.frontier(); }

class PolicyChecker {
 public:
  PolicyChecker(const v1::PlanningProblem& msg, const v1::PlanResponse& response)
      : problem_(FromProto(msg, "problem")), response_(response), nodes_(response.policy().nodes()) {
    const std::size_t n = problem_.candidates.size();
    std::vector<double> prior = problem_.belief.empty() ? std::vector<double>(n, 1.0 / static_cast<double>(n))
                                                        : problem_.belief;
    double total = 0.0;
    for (double b : prior) total += b > 0.0 ? b : 0.0;
    start_belief_.assign(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      if (prior[k] > 0.0) start_belief_[k] = prior[k] / total;
    }
    forces_ = ResolveForces(problem_.actions);
    const std::string& action_vertex = problem_.actions.vertex.empty() ? problem_.goal.vertex : problem_.actions.vertex;
    for (std::size_t v = 0; v < problem_.vertices.size(); ++v) {
      if (problem_.vertices[v].id == action_vertex) action_vertex_ = static_cast<int>(v);
    }
  }

  std::string Check() {
    const v1::PlanStatus status = response_.status();
    if (status != v1::OPTIMAL && status != v1::BUDGET_EXHAUSTED && status != v1::INFEASIBLE) {
      return Format("status: {} (expected OPTIMAL, BUDGET_EXHAUSTED or INFEASIBLE)",
                    v1::PlanStatus_IsValid(status) ? v1::PlanStatus_Name(status) : std::to_string(status));
    }
    converged_ = status != v1::BUDGET_EXHAUSTED;
    if (nodes_.empty()) return "policy: no nodes (expected at least the start node 0)";
    for (int i = 0; i < nodes_.size(); ++i) {
      if (auto v = CheckNode(i)) return *v;
    }
    if (auto v = CheckStart()) return *v;
    for (int i = 0; i < nodes_.size(); ++i) {
      if (auto v = CheckOutcomes(i)) return *v;
    }
    if (auto v = CheckReachability()) return *v;
    if (!Near(response_.expected_cost(), nodes_[0].value(), kProbabilityTolerance)) {
      return Format("expected_cost: {}, expected node 0's value {}", Num(response_.expected_cost()),
                    Num(nodes_[0].value()));
    }
    if (converged_) {
      if (auto v = CheckConverged()) return *v;
    }
    return {};
  }

 private:
  std::string Node(int i) const { return Format("node {}", i); }

  /// The node's candidates: those with non-zero belief.
  std::vector<bool> Candidates(int i) const {
    std::vector<bool> in(static_cast<std::size_t>(nodes_[i].belief_size()));
    for (int k = 0; k < nodes_[i].belief_size(); ++k) in[k] = nodes_[i].belief(k) > 0.0;
    return in;
  }

  /// What a node must satisfy on its own.
  std::optional<std::string> CheckNode(int i) {
    const v1::PolicyNode& node = nodes_[i];
    if (node.id() != static_cast<std::uint32_t>(i)) {
      return Format("policy.nodes[{}]: id {}, expected {} (node k has id k)", i, node.id(), i);
    }
    if (node.vertices_size() != static_cast<int>(problem_.vertices.size())) {
      return Format("{}: {} vertices, expected {} (one per request vertex)", Node(i), node.vertices_size(),
                    problem_.vertices.size());
    }
    State x;
    for (int v = 0; v < node.vertices_size(); ++v) {
      const v1::Vertex& vertex = node.vertices(v);
      if (vertex.id() != problem_.vertices[v].id) {
        return Format("{}: vertices[{}].id '{}', expected '{}' (the request's vertices in order)", Node(i), v,
                      vertex.id(), problem_.vertices[v].id);
      }
      try {
        x.push_back(PoseFromProto(vertex.pose(), Format("vertices[{}].pose", v)));
      } catch (const InvalidArgument& e) {
        return Format("{}: {}", Node(i), e.what());
      }
    }
    states_.push_back(std::move(x));
    const std::size_t n = problem_.candidates.size();
    if (node.belief_size() != static_cast<int>(n)) {
      return Format("{}: {} belief values, expected {} (one per candidate)", Node(i), node.belief_size(), n);
    }
    double sum = 0.0;
    for (int k = 0; k < node.belief_size(); ++k) {
      const double b = node.belief(k);
      if (!std::isfinite(b) || b < 0.0 || b > 1.0) {
        return Format("{}: belief[{}] is {}, expected a probability in [0, 1]", Node(i), k, Num(b));
      }
      sum += b;
    }
    if (!(std::abs(sum - 1.0) <= kProbabilityTolerance)) {
      return Format("{}: belief sums to {}, expected 1 within {}", Node(i), Num(sum), Num(kProbabilityTolerance));
    }
    if (!std::isfinite(node.value())) return Format("{}: value {} is not finite", Node(i), Num(node.value()));
    const int flags = int{node.goal()} + int{node.dead_end()} + int{node.frontier()};
    if (flags > 1) {
      const auto text = [](bool b) { return b ? "true" : "false"; };
      return Format("{}: goal {}, dead_end {}, frontier {} (expected at most one set)", Node(i), text(node.goal()),
                    text(node.dead_end()), text(node.frontier()));
    }
    if (flags == 1) {
      const char* kind = node.goal() ? "goal" : node.dead_end() ? "dead-end" : "frontier";
      if (node.action() != -1) {
        return Format("{}: a {} node with action {}, expected -1 (terminal)", Node(i), kind, node.action());
      }
      if (node.outcomes_size() != 0) {
        return Format("{}: a {} node with {} outcomes, expected none (terminal)", Node(i), kind, node.outcomes_size());
      }
      return std::nullopt;
    }
    if (node.action() < 0 || node.action() >= static_cast<int>(forces_.size())) {
      return Format("{}: action {} is not in the action set (expected 0..{}: neither goal, dead_end nor frontier "
                    "is set)",
                    Node(i), node.action(), forces_.size() - 1);
    }
    const Eigen::Vector3d force(node.force().x(), node.force().y(), node.force().z());
    const Eigen::Vector3d& expected = forces_[static_cast<std::size_t>(node.action())];
    if (!((force - expected).cwiseAbs().maxCoeff() <= kPoseTolerance)) {
      return Format("{}: force {}, expected {} (the force of action {})", Node(i), Vec(force), Vec(expected),
                    node.action());
    }
    if (node.outcomes_size() == 0) {
      return Format("{}: action {} has no outcomes (expected at least one: neither goal, dead_end nor frontier "
                    "is set)",
                    Node(i), node.action());
    }
    return std::nullopt;
  }

  std::optional<std::string> CheckStart() const {
    const v1::PolicyNode& node = nodes_[0];
    for (std::size_t v = 0; v < problem_.vertices.size(); ++v) {
      const Eigen::Isometry3d& want = problem_.vertices[v].pose;
      const Eigen::Isometry3d& got = states_[0][v];
      if (!((got.translation() - want.translation()).cwiseAbs().maxCoeff() <= kPoseTolerance)) {
        return Format("node 0: vertices[{}] ('{}') at {}, expected the request's start position {} within {} m", v,
                      problem_.vertices[v].id, Vec(got.translation()), Vec(want.translation()), Num(kPoseTolerance));
      }
      if (!((got.linear() - want.linear()).cwiseAbs().maxCoeff() <= kPoseTolerance)) {
        return Format("node 0: vertices[{}] ('{}') orientation differs from the request's start orientation", v,
                      problem_.vertices[v].id);
      }
    }
    for (int k = 0; k < node.belief_size(); ++k) {
      if (!Near(node.belief(k), start_belief_[k], kProbabilityTolerance)) {
        return Format("node 0: belief[{}] is {}, expected {} (the request's belief{})", k, Num(node.belief(k)),
                      Num(start_belief_[k]), problem_.belief.empty() ? ", uniform when empty" : "");
      }
    }
    return std::nullopt;
  }

  std::optional<std::string> CheckOutcomes(int i) const {
    const v1::PolicyNode& node = nodes_[i];
    if (Terminal(node)) return std::nullopt;
    const std::size_t n = problem_.candidates.size();
    const std::vector<bool> candidates = Candidates(i);
    std::vector<int> owner(n, -1);
    double sum = 0.0;
    for (int o = 0; o < node.outcomes_size(); ++o) {
      const v1::Outcome& outcome = node.outcomes(o);
      const std::string what = Format("{}: outcomes[{}]", Node(i), o);
      if (outcome.node() >= static_cast<std::uint32_t>(nodes_.size())) {
        return Format("{}.node {} does not exist (the policy has {} nodes)", what, outcome.node(), nodes_.size());
      }
      const double p = outcome.probability();
      if (!std::isfinite(p) || p <= 0.0 || p > 1.0 + kProbabilityTolerance) {
        return Format("{}.probability {}, expected a probability in (0, 1]", what, Num(p));
      }
      sum += p;
      if (outcome.candidates_size() == 0) return Format("{}: no candidates (expected at least one)", what);
      for (std::uint32_t c : outcome.candidates()) {
        if (c >= n) return Format("{}: candidate {} does not exist (there are {} candidates)", what, c, n);
        if (!candidates[c]) {
          return Format("{}: candidate {} has belief 0 at the node (expected only the node's candidates {})", what, c,
                        CandidateList(candidates));
        }
        if (owner[c] >= 0) {
          return Format("{}: candidate {} is also in outcomes[{}] (expected the outcomes to partition the node's "
                        "candidates {})",
                        what, c, owner[c], CandidateList(candidates));
        }
        owner[c] = o;
      }
    }
    for (std::size_t c = 0; c < n; ++c) {
      if (candidates[c] && owner[c] < 0) {
        return Format("{}: candidate {} is in no outcome (expected the outcomes to partition the node's "
                      "candidates {})",
                      Node(i), c, CandidateList(candidates));
      }
    }
    if (!(std::abs(sum - 1.0) <= kProbabilityTolerance)) {
      return Format("{}: outcome probabilities sum to {}, expected 1 within {}", Node(i), Num(sum),
                    Num(kProbabilityTolerance));
    }
    for (int o = 0; o < node.outcomes_size(); ++o) {
      const v1::Outcome& outcome = node.outcomes(o);
      double mass = 0.0;
      for (std::uint32_t c : outcome.candidates()) mass += node.belief(static_cast<int>(c));
      if (!Near(outcome.probability(), mass, kProbabilityTolerance)) {
        return Format("{}: outcomes[{}].probability {}, expected {} (the node's belief on the outcome's "
                      "candidates)",
                      Node(i), o, Num(outcome.probability()), Num(mass));
      }
      const v1::PolicyNode& child = nodes_[static_cast<int>(outcome.node())];
      std::vector<bool> in(n, false);
      for (std::uint32_t c : outcome.candidates()) in[c] = true;
      for (std::size_t c = 0; c < n; ++c) {
        const double want = in[c] ? node.belief(static_cast<int>(c)) / mass : 0.0;
        const double got = child.belief(static_cast<int>(c));
        if (!Near(got, want, kProbabilityTolerance)) {
          return Format("node {}: belief[{}] is {}, expected {} (node {}'s belief restricted to its outcomes[{}] "
                        "candidates {} and renormalised)",
                        outcome.node(), c, Num(got), Num(want), i, o, CandidateList(in));
        }
      }
    }
    return std::nullopt;
  }

  std::optional<std::string> CheckReachability() const {
    std::vector<bool> seen(static_cast<std::size_t>(nodes_.size()), false);
    std::vector<int> queue{0};
    seen[0] = true;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      for (const v1::Outcome& outcome : nodes_[queue[head]].outcomes()) {
        if (!seen[outcome.node()]) {
          seen[outcome.node()] = true;
          queue.push_back(static_cast<int>(outcome.node()));
        }
      }
    }
    for (int i = 0; i < nodes_.size(); ++i) {
      if (!seen[i]) return Format("{}: not reachable from node 0 along outcomes", Node(i));
    }
    return std::nullopt;
  }

  std::optional<std::string> CheckConverged() const {
    const std::string status = v1::PlanStatus_Name(response_.status());
    bool any_goal = false;
    for (int i = 0; i < nodes_.size(); ++i) {
      if (nodes_[i].frontier()) {
        return Format("{}: a frontier node, but the status is {} (only a search cut short leaves frontier nodes)",
                      Node(i), status);
      }
      if (nodes_[i].goal() && response_.status() == v1::INFEASIBLE) {
        return Format("{}: a goal node, but the status is INFEASIBLE", Node(i));
      }
      any_goal = any_goal || nodes_[i].goal();
    }
    // Backwards from the goal and dead-end nodes: every node must reach one.
    std::vector<std::vector<int>> parents(static_cast<std::size_t>(nodes_.size()));
    std::vector<int> queue;
    std::vector<bool> reaches(static_cast<std::size_t>(nodes_.size()), false);
    for (int i = 0; i < nodes_.size(); ++i) {
      for (const v1::Outcome& outcome : nodes_[i].outcomes()) parents[outcome.node()].push_back(i);
      if (Terminal(nodes_[i])) {
        reaches[i] = true;
        queue.push_back(i);
      }
    }
    for (std::size_t head = 0; head < queue.size(); ++head) {
      for (int parent : parents[queue[head]]) {
        if (!reaches[parent]) {
          reaches[parent] = true;
          queue.push_back(parent);
        }
      }
    }
    for (int i = 0; i < nodes_.size(); ++i) {
      if (!reaches[i]) {
        return Format("{}: in a cycle of non-terminal nodes that reaches no goal or dead end, but the status is {}",
                      Node(i), status);
      }
    }
    if (response_.status() == v1::OPTIMAL && !any_goal) {
      return std::string("policy: no goal node, but the status is OPTIMAL");
    }
    const double dead_end = problem_.options.dead_end_cost;
    const double per_meter = problem_.cost.per_meter;
    const double tolerance = problem_.options.epsilon + per_meter * std::sqrt(3.0) * problem_.options.state_tolerance;
    // Terminal values first: a wrong one would otherwise show as its parents'
    // Bellman error.
    for (int i = 0; i < nodes_.size(); ++i) {
      const v1::PolicyNode& node = nodes_[i];
      if (node.goal() && node.value() != 0.0) {
        return Format("{}: a goal node with value {}, expected 0", Node(i), Num(node.value()));
      }
      if (node.dead_end() && !Near(node.value(), dead_end, kProbabilityTolerance)) {
        return Format("{}: a dead-end node with value {}, expected the dead-end cost {}", Node(i), Num(node.value()),
                      Num(dead_end));
      }
    }
    for (int i = 0; i < nodes_.size(); ++i) {
      const v1::PolicyNode& node = nodes_[i];
      if (Terminal(node)) continue;
      double q = 0.0;
      for (const v1::Outcome& outcome : node.outcomes()) {
        const int child = static_cast<int>(outcome.node());
        const double moved =
            (states_[child][action_vertex_].translation() - states_[i][action_vertex_].translation()).norm();
        q += outcome.probability() * (problem_.cost.per_action + per_meter * moved + nodes_[child].value());
      }
      const double slack = tolerance + kProbabilityTolerance * std::max(1.0, std::abs(q));
      if (!(std::abs(node.value() - q) <= slack)) {
        return Format("{}: value {}, expected {} (action cost plus the outcomes' probability-weighted values) within {}",
                      Node(i), Num(node.value()), Num(q), Num(slack));
      }
    }
    return std::nullopt;
  }

  const Problem problem_;
  const v1::PlanResponse& response_;
  const google::protobuf::RepeatedPtrField<v1::PolicyNode>& nodes_;
  std::vector<double> start_belief_;
  std::vector<Eigen::Vector3d> forces_;
  int action_vertex_ = 0;
  std::vector<State> states_;  ///< per node, once CheckNode has passed it
  bool converged_ = false;
};

}  // namespace

std::string CheckPolicy(const v1::PlanningProblem& problem, const v1::PlanResponse& response) {
  return PolicyChecker(problem, response).Check();
}

std::string CheckPolicy(const Problem& problem, const PlanResult& result) {
  return CheckPolicy(ToProto(problem), ToProto(result, "", problem.vertices));
}

}  // namespace gkplan::convert
