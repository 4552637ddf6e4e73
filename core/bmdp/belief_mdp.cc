// SPDX-License-Identifier: Apache-2.0
#include "core/bmdp/belief_mdp.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "core/util/format.h"

namespace gkplan {
namespace {

void CheckPositive(double value, const char* path) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw InvalidArgument(Format("{}: must be a finite number > 0 (got {})", path, FormatDouble(value)));
  }
}

// Everything but the vertices and the candidate graphs, which check themselves.
void ValidateFields(const Problem& problem, const VertexTable& vertices) {
  const std::size_t n = problem.candidates.size();
  if (n == 0) throw InvalidArgument("candidates: empty (expected at least one candidate mechanism)");
  if (n > kMaxCandidates) {
    throw InvalidArgument(Format("candidates: {} candidates (expected at most {})", n, kMaxCandidates));
  }
  if (!problem.belief.empty()) {
    if (problem.belief.size() != n) {
      throw InvalidArgument(Format("belief: {} values for {} candidates (expected one per candidate, or none)",
                                   problem.belief.size(), n));
    }
    double sum = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double b = problem.belief[k];
      if (!std::isfinite(b) || b < 0.0) {
        throw InvalidArgument(Format("belief[{}]: {} (expected a finite probability >= 0)", k, FormatDouble(b)));
      }
      sum += b;
    }
    if (std::abs(sum - 1.0) > 1e-6) {
      throw InvalidArgument(Format("belief: sums to {} (expected 1 within 1e-6)", FormatDouble(sum)));
    }
  }
  const Goal& goal = problem.goal;
  if (goal.vertex.empty()) throw InvalidArgument("goal.vertex: empty (expected a vertex id)");
  if (vertices.Find(goal.vertex) < 0) {
    throw InvalidArgument(
        Format("goal.vertex: unknown vertex '{}' (expected the id of one of the problem's vertices)", goal.vertex));
  }
  if (goal.kind == Goal::Kind::kDisplacement) {
    CheckPositive(goal.displacement, "goal.displacement");
    if (goal.origin && !goal.origin->allFinite()) throw InvalidArgument("goal.origin: not finite");
  } else {
    if (!goal.target.matrix().allFinite()) {
      throw InvalidArgument(
          Format("goal.target: not finite ({}) (expected finite numbers)", DescribeNonFinite(goal.target)));
    }
    CheckPositive(goal.position_tolerance, "goal.position_tolerance");
    CheckPositive(goal.orientation_tolerance, "goal.orientation_tolerance");
  }
  const ActionSet& actions = problem.actions;
  if (!actions.vertex.empty() && vertices.Find(actions.vertex) < 0) {
    throw InvalidArgument(Format(
        "actions.vertex: unknown vertex '{}' (expected the id of one of the problem's vertices, or empty for the goal "
        "vertex)",
        actions.vertex));
  }
  if (actions.forces.empty() && actions.sphere_samples == 0) {
    throw InvalidArgument("actions.sphere_samples: 0 (expected at least one action)");
  }
  CheckPositive(actions.step, "actions.step");
  for (std::size_t k = 0; k < actions.forces.size(); ++k) {
    CheckActionForce(actions.forces[k], actions.step, Format("actions.forces[{}]", k));
  }
  if (actions.forces.empty() && actions.step > kMaxActionTravel) {
    // The sphere's forces are unit vectors: each moves the vertex one step.
    throw InvalidArgument(Format("actions.step: {} m (expected at most {} m: the sphere's unit forces move the vertex "
                                 "one step per action)",
                                 FormatDouble(actions.step), FormatDouble(kMaxActionTravel)));
  }
  CheckPositive(problem.cost.per_action, "cost.per_action");
  if (!std::isfinite(problem.cost.per_meter) || problem.cost.per_meter < 0.0) {
    throw InvalidArgument(Format("cost.per_meter: must be a finite number >= 0 (got {})",
                                 FormatDouble(problem.cost.per_meter)));
  }
  const PlannerOptions& options = problem.options;
  CheckPositive(options.epsilon, "options.epsilon");
  CheckPositive(options.dead_end_cost, "options.dead_end_cost");
  CheckPositive(options.state_tolerance, "options.state_tolerance");
  CheckPositive(options.orientation_tolerance, "options.orientation_tolerance");
}

// The kinematic SIM moves a chain of at most kMaxChainJoints joints (longer
// ones it leaves where they are): a candidate that could hang the action
// vertex on a longer one is refused here, for every backend, so that a plan
// does not depend on it.
void CheckChainLengths(const Problem& problem, const VertexTable& vertices, const std::vector<GkGraph>& graphs,
                       const std::vector<std::string>& paths) {
  const std::string& id = problem.actions.vertex.empty() ? problem.goal.vertex : problem.actions.vertex;
  const int vertex = vertices.Find(id);
  for (std::size_t k = 0; k < graphs.size(); ++k) {
    const int length = graphs[k].CalcMaxChainLength(vertex);
    if (length > kMaxChainJoints) {
      throw InvalidArgument(Format("{} ('{}'): the action vertex '{}' can hang on a chain of {} joints from the fixed "
                                   "body (expected at most {})",
                                   paths[k], graphs[k].name(), id, length, kMaxChainJoints));
    }
  }
}

inline std::size_t Mix(std::size_t h, std::uint64_t v) {
  // splitmix64 finaliser folded into a running hash.
  v += 0x9e3779b97f4a7c15ull + h;
  v = (v ^ (v >> 30)) * 0xbf58476d1ce4e5b9ull;
  v = (v ^ (v >> 27)) * 0x94d049bb133111ebull;
  return static_cast<std::size_t>(v ^ (v >> 31));
}

bool SameJoint(const Joint& a, const Joint& b) {
  return a.type == b.type && a.axis == b.axis && a.point == b.point && a.lower == b.lower && a.upper == b.upper;
}

// Whether candidate graph `b`'s SIM outcome can be taken from `a`'s (see
// BeliefMdp::SimPeer): same edges, references and conditions, and the edges
// that conditions read (through their first joint) alike; `differs` gets the
// modes whose joints differ. False also when an always-used mode differs.
bool SimPeerOf(const GkGraph& a, const GkGraph& b, std::vector<std::uint64_t>* differs) {
  const auto& ea = a.edges();
  const auto& eb = b.edges();
  if (ea.size() != eb.size()) return false;
  differs->assign(ea.size(), 0);
  std::vector<char> read(ea.size(), 0);
  for (std::size_t e = 0; e < ea.size(); ++e) {
    if (ea[e].from != eb[e].from || ea[e].to != eb[e].to || ea[e].modes.size() != eb[e].modes.size() ||
        ea[e].modes.size() > 62 || ea[e].X_ij_ref.matrix() != eb[e].X_ij_ref.matrix()) {
      return false;
    }
    for (std::size_t m = 0; m < ea[e].modes.size(); ++m) {
      const CompiledMode& ma = ea[e].modes[m];
      const CompiledMode& mb = eb[e].modes[m];
      if (ma.when.size() != mb.when.size()) return false;
      for (std::size_t w = 0; w < ma.when.size(); ++w) {
        if (ma.when[w].edge != mb.when[w].edge || ma.when[w].lower != mb.when[w].lower ||
            ma.when[w].upper != mb.when[w].upper) {
          return false;
        }
        read[ma.when[w].edge] = 1;
      }
      if (!SameJoint(ma.joint, mb.joint)) (*differs)[e] |= std::uint64_t{1} << (m + 1);
    }
  }
  for (std::size_t e = 0; e < ea.size(); ++e) {
    if (read[e] && (*differs)[e] != 0) return false;
    // A lone unconditional mode is used at every sub-step.
    if (ea[e].modes.size() == 1 && ea[e].modes[0].when.empty() && (*differs)[e] != 0) return false;
  }
  return true;
}

}  // namespace

namespace {
// The grid of CalcChainGoalActions at every new state [m, points].
constexpr double kGoalGridResolution = 0.005;
constexpr std::size_t kGoalGridPoints = 2000;
// The grid of BuildChainArcBound, once per chain candidate [m, points].
constexpr double kArcGridResolution = 0.0025;
constexpr std::size_t kArcGridPoints = 16000;
// MakeKinematicSimulator's sub-step [m], which BeliefMdp's simulator keeps.
constexpr double kKinematicSubstep = 0.005;
}  // namespace

BeliefMdp::BeliefMdp(const Problem& problem) : problem_(problem), vertices_(problem.vertices) {
  ValidateFields(problem_, vertices_);
  graphs_.reserve(problem_.candidates.size());
  // The paths name a candidate in error messages only, but are built for
  // every plan: without an ostringstream each.
  std::vector<std::string> paths(problem_.candidates.size());
  for (std::size_t k = 0; k < paths.size(); ++k) paths[k] = "candidates[" + std::to_string(k) + "]";
  for (std::size_t k = 0; k < problem_.candidates.size(); ++k) {
    graphs_.emplace_back(vertices_, problem_.candidates[k], paths[k]);
  }
  CheckChainLengths(problem_, vertices_, graphs_, paths);
  forces_ = ResolveForces(problem_.actions);
  // After every field check: a malformed request is INVALID_ARGUMENT whatever
  // its backend; only a well-formed one can be refused for a missing backend.
  simulator_ = MakeSimulator(problem_.options.sim, {problem_.actions.step});
  for (std::size_t k = 0; k < graphs_.size(); ++k) simulator_->CheckGraph(graphs_[k], paths[k]);
  const std::size_t n = graphs_.size();
  prior_ = problem_.belief.empty() ? std::vector<double>(n, 1.0 / n) : problem_.belief;
  full_mask_ = n == 64 ? ~CandidateMask{0} : ((CandidateMask{1} << n) - 1);
  // Candidates with zero prior can never be told apart from nothing: drop them.
  for (std::size_t k = 0; k < n; ++k) {
    if (prior_[k] <= 0.0) full_mask_ &= ~(CandidateMask{1} << k);
  }
  goal_vertex_ = vertices_.Find(problem_.goal.vertex);
  const Goal& goal = problem_.goal;
  travel_goal_.displacement = goal.kind == Goal::Kind::kDisplacement;
  travel_goal_.anchor = !travel_goal_.displacement ? Eigen::Vector3d(goal.target.translation())
                        : goal.origin                ? *goal.origin
                                                     : Eigen::Vector3d(problem_.vertices[goal_vertex_].pose.translation());
  travel_goal_.distance = travel_goal_.displacement ? goal.displacement - 1e-9 : goal.position_tolerance + 1e-9;
  action_vertex_ = problem_.actions.vertex.empty() ? goal_vertex_ : vertices_.Find(problem_.actions.vertex);
  start_ = vertices_.start_state();
  for (std::size_t v = 0; v < vertices_.size(); ++v) {
    if (!vertices_.vertices()[v].fixed) movable_.push_back(static_cast<int>(v));
  }
  for (const auto& f : forces_) max_force_ = std::max(max_force_, f.norm());

  // A candidate under which no configuration in its joint's range satisfies
  // the goal is a dead end from the start: no policy can change that.
  const bool forces_at_goal = action_vertex_ == goal_vertex_;
  start_rates_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    double travel = 0.0;
    double rate = 0.0;
    const bool known = CalcMinTravel(graphs_[k], start_, goal_vertex_, travel_goal_, forces_, &travel, &rate,
                                     GroupLimits::kEveryMember, &start_rates_[k]);
    const CandidateMask bit = CandidateMask{1} << k;
    if (known && std::isinf(travel)) unreachable_ |= bit;
    if (!(forces_at_goal && known) && !(unreachable_ & bit)) without_closed_form_ |= bit;
  }
  // Reachability of the candidates without the closed form over their relaxed joints: a
  // goal outside every configuration they can take makes them dead ends from
  // the start (the latched door's hinge on the handle's side, whose swing
  // falls short of the goal).
  relaxed_.resize(n);
  const double reach_slack = 1e-6;  // [m] rounding
  for (std::size_t k = 0; k < n; ++k) {
    const CandidateMask bit = CandidateMask{1} << k;
    if (!(without_closed_form_ & bit)) continue;
    std::vector<int> modes;
    if (!RelaxedModes(graphs_[k], &modes)) continue;
    BodyTreeResult tree = graphs_[k].BuildBodyTree(start_, modes);
    if (tree.error != TreeError::kNone) continue;
    relaxed_[k] = std::move(tree.tree);
    double dmin = 0.0;
    double dmax = 0.0;
    // A coarse grid first: a configuration of it that satisfies the goal
    // settles it (the fine grid's outer bounds contain every configuration),
    // so only candidates near or out of reach pay for the fine one (with
    // eleven perceived candidates, 2 ms of every plan).
    double attained_min = 0.0;
    double attained_max = 0.0;
    CalcChainReach(graphs_[k], *relaxed_[k], start_, goal_vertex_, travel_goal_.anchor, 1e-2, 2000, &dmin, &dmax,
                   &attained_min, &attained_max);
    const bool attained = travel_goal_.displacement ? attained_max >= travel_goal_.distance - reach_slack
                                                    : attained_min <= travel_goal_.distance + reach_slack;
    if (attained) continue;
    CalcChainReach(graphs_[k], *relaxed_[k], start_, goal_vertex_, travel_goal_.anchor, 1e-3, 200000, &dmin, &dmax);
    const bool out_of_reach = travel_goal_.displacement ? dmax < travel_goal_.distance - reach_slack
                                                        : dmin > travel_goal_.distance + reach_slack;
    if (out_of_reach) {
      unreachable_ |= bit;
      without_closed_form_ &= ~bit;
    }
  }
  without_closed_form_ &= full_mask_;
  // The chain bound needs the relaxed tree and counts the goal vertex's own
  // travel, as the other bounds of actions do.
  for (std::size_t k = 0; k < n; ++k) {
    const CandidateMask bit = CandidateMask{1} << k;
    if ((without_closed_form_ & bit) && relaxed_[k] && forces_at_goal) chain_bound_ |= bit;
    // The arc's rate is the kinematic SIM's motion law (the force's component
    // along the tangent); Bullet's contacts need not keep to it.
    if (!(without_closed_form_ & bit) && !(unreachable_ & bit) && (full_mask_ & bit) && forces_at_goal &&
        problem_.options.sim == SimBackend::kKinematic) {
      hinge_bound_ |= bit;
    }
  }
  tight_bound_ = chain_bound_ | hinge_bound_;
  chain_arc_.resize(n);
  chain_arc_built_ = std::make_unique<std::once_flag[]>(n);
  sim_peers_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t j = 0; j < k; ++j) {
      SimPeer peer;
      peer.candidate = static_cast<int>(j);
      if (SimPeerOf(graphs_[j], graphs_[k], &peer.differs)) {
        sim_peers_[k].push_back(std::move(peer));
        sim_leaders_ |= CandidateMask{1} << j;
      }
    }
  }
}

const ChainArcBound& BeliefMdp::chain_arc(std::size_t k) const {
  if (problem_.options.sim != SimBackend::kKinematic || !(chain_bound_ & (CandidateMask{1} << k))) {
    return chain_arc_[k];  // never built: not valid
  }
  std::call_once(chain_arc_built_[k], [&] {
    BuildChainArcBound(graphs_[k], *relaxed_[k], start_, goal_vertex_, travel_goal_, forces_, problem_.actions.step,
                       kKinematicSubstep, kArcGridResolution, kArcGridPoints, problem_.options.state_tolerance,
                       problem_.options.orientation_tolerance, &chain_arc_[k]);
  });
  return chain_arc_[k];
}

bool BeliefMdp::IsGoal(const State& x) const {
  const Goal& goal = problem_.goal;
  const Eigen::Vector3d& p = x[goal_vertex_].translation();
  if (goal.kind == Goal::Kind::kDisplacement) {
    return (p - travel_goal_.anchor).norm() >= goal.displacement - 1e-9;
  }
  if ((p - goal.target.translation()).norm() > goal.position_tolerance + 1e-9) return false;
  if (goal.orientation_tolerance >= 3.14159265358979323846) return true;
  const Eigen::Quaterniond q(x[goal_vertex_].linear());
  const Eigen::Quaterniond qt(goal.target.linear());
  return q.angularDistance(qt) <= goal.orientation_tolerance + 1e-9;
}

double BeliefMdp::CalcDistanceToGo(const State& x) const {
  const Goal& goal = problem_.goal;
  const Eigen::Vector3d& p = x[goal_vertex_].translation();
  const double to_go = goal.kind == Goal::Kind::kDisplacement
                           ? goal.displacement - (p - travel_goal_.anchor).norm()
                           : (p - goal.target.translation()).norm() - goal.position_tolerance;
  return std::max(0.0, to_go);
}

double BeliefMdp::EvalCandidateHeuristic(const State& x, std::size_t k, bool tight) const {
  const Goal& goal = problem_.goal;
  const Eigen::Vector3d& p = x[goal_vertex_].translation();
  const double dead_end = problem_.options.dead_end_cost;
  if (unreachable_ & (CandidateMask{1} << k)) return dead_end;
  if (relaxed_[k]) {
    // Every state reachable from x is a configuration of the relaxed joints.
    // Each group's range is its representative's (a superset of the exact
    // one: looser bounds, one joint coordinate per group instead of one per
    // member, at every new state).
    double dmin = 0.0;
    double dmax = 0.0;
    CalcChainReach(graphs_[k], *relaxed_[k], x, goal_vertex_, travel_goal_.anchor, 0.0, 0, &dmin, &dmax, nullptr,
                   nullptr, GroupLimits::kRepresentative);
    const bool out_of_reach =
        travel_goal_.displacement ? dmax < travel_goal_.distance - 1e-6 : dmin > travel_goal_.distance + 1e-6;
    if (out_of_reach) return dead_end;
  }
  // The bounds below count actions of the goal vertex's own travel; forces at
  // another vertex can move it further per action, so only reachability holds.
  if (action_vertex_ != goal_vertex_) return 0.0;
  const double per_action = problem_.cost.per_action;
  const double per_meter = problem_.cost.per_meter;
  const double step = problem_.actions.step;
  // Euclidean fallback: each action moves the vertex at most step × max |f|.
  double remaining = goal.kind == Goal::Kind::kDisplacement
                         ? goal.displacement - (p - travel_goal_.anchor).norm()
                         : (p - goal.target.translation()).norm() - goal.position_tolerance;
  remaining = std::max(0.0, remaining);
  auto actions_for = [&](double travel, double rate) {
    if (travel <= 0.0) return 0.0;
    if (rate <= 0.0) return dead_end;
    return std::max(0.0, std::ceil(travel / (step * rate) - 1e-6)) * per_action + per_meter * travel;
  };
  double euclidean = actions_for(remaining, max_force_);
  if (without_closed_form_ & (CandidateMask{1} << k)) {
    // A successor is the representative of the cell SIM lands in, up to √3
    // cells from SIM's own outcome: per action the goal vertex's
    // representative moves at most step × max |f| + √3 × tolerance.
    const double drift = std::sqrt(3.0) * problem_.options.state_tolerance;
    if (remaining <= 0.0) {
      euclidean = 0.0;
    } else {
      const double actions = std::max(0.0, std::ceil(remaining / (step * max_force_ + drift) - 1e-6));
      euclidean = actions * per_action + per_meter * std::max(0.0, remaining - actions * drift);
      if (tight && (chain_bound_ & (CandidateMask{1} << k))) {
        // The way to a configuration that satisfies the goal, not the
        // displacement still missing: a latched door's handle turns down
        // first, and the door's arc then carries it away from the anchor
        // more slowly than it moves. States shared by several candidates
        // agree only within the tolerance, as for the closed form below.
        const int to_goal =
            CalcChainGoalActions(graphs_[k], *relaxed_[k], x, goal_vertex_, travel_goal_, step * max_force_,
                                 2.0 * problem_.options.state_tolerance, kGoalGridResolution, kGoalGridPoints,
                                 GroupLimits::kRepresentative);
        euclidean = std::max(euclidean, to_goal * per_action);
      }
      if (const ChainArcBound& arc = chain_arc(k); arc.valid) {
        // The root's turn at the rate the forces have along it, after the
        // leaf's turn that lets it go.
        const double time = CalcChainArcTime(graphs_[k], arc, x);
        euclidean = std::max(euclidean, std::max(0.0, std::ceil(time / step - 1e-6)) * per_action);
      }
    }
  }
  // States shared by several candidates agree only within the tolerance.
  const double slack = 2.0 * problem_.options.state_tolerance;
  double h_k = euclidean;
  double travel = 0.0;
  double rate = 0.0;
  // Over the representative's range, which contains the exact one: the travel
  // is at most the exact travel (so h_k stays admissible) and costs one joint
  // coordinate instead of one per member of the group. The start's rate
  // serves every state whose joint axis has not moved (a local copy: the MDP
  // is shared by concurrent solves).
  AxisRate known_rate = start_rates_[k];
  HingeArc arc;
  const bool hinge_bound = tight && (hinge_bound_ & (CandidateMask{1} << k));
  if (CalcMinTravel(graphs_[k], x, goal_vertex_, travel_goal_, forces_, &travel, &rate,
                    GroupLimits::kRepresentative, &known_rate, hinge_bound ? &arc : nullptr)) {
    h_k = std::isinf(travel) ? dead_end : std::max(euclidean, actions_for(std::max(0.0, travel - slack), rate));
    if (hinge_bound && std::isfinite(travel) && travel > 0.0) {
      // Along the arc at the rate the forces have along its tangent, not
      // the most any has in the hinge's plane.
      const double along = CalcHingeArcActions(arc, forces_, step, slack, kKinematicSubstep);
      h_k = std::max(h_k, std::max(0.0, std::ceil(along - 1e-6)) * per_action + per_meter * std::max(0.0, travel - slack));
    }
  }
  return std::min(h_k, dead_end);
}

bool BeliefMdp::HasTightBound(CandidateMask mask) const {
  if (std::has_single_bit(mask) && (mask & hinge_bound_) != 0) return true;
  // A chain whose root's way to the goal is known counts it at every state:
  // the tight bound adds nothing there.
  for (CandidateMask chains = mask & chain_bound_; chains != 0; chains &= chains - 1) {
    if (!chain_arc(static_cast<std::size_t>(std::countr_zero(chains))).valid) return true;
  }
  return false;
}

double BeliefMdp::EvalHeuristic(const State& x, CandidateMask mask, bool tight) const {
  const double dead_end = problem_.options.dead_end_cost;
  double total = 0.0;
  double h = 0.0;
  // The hinges' arcs only for a single candidate: the deterministic
  // sub-searches where h one action short of V makes a plateau. In a mixed
  // belief one candidate's action more moves h by its belief alone, and a
  // pass over every candidate's arc at every tip cost the cabinet and the
  // 64 × 200 benchmark 1.5–1.7× their planning time.
  const bool single = std::has_single_bit(mask);
  for (std::size_t k = 0; k < prior_.size(); ++k) {
    const CandidateMask bit = CandidateMask{1} << k;
    if (!(mask & bit)) continue;
    total += prior_[k];
    h += prior_[k] * EvalCandidateHeuristic(x, k, tight && (single || (chain_bound_ & bit)));
  }
  if (total > 0.0) h /= total;
  return std::min(h, dead_end);
}

double BeliefMdp::CalcCost(const State& x, const State& next) const {
  const double moved = (next[action_vertex_].translation() - x[action_vertex_].translation()).norm();
  return problem_.cost.per_action + problem_.cost.per_meter * moved;
}

StateKey BeliefMdp::MakeKey(const State& x, CandidateMask mask) const {
  StateKey key;
  MakeKeyInto(x, mask, &key);
  return key;
}

void BeliefMdp::MakeKeyInto(const State& x, CandidateMask mask, StateKey* out) const {
  StateKey& key = *out;
  key.mask = mask;
  key.cells.resize(key_size());
  QuantiseInto(x, key.cells.data());
  std::size_t h = Mix(0, mask);
  for (const std::int64_t c : key.cells) h = Mix(h, static_cast<std::uint64_t>(c));
  key.hash = h;
}

namespace {

// std::llround (half away from zero) without the library call: a SIM call's
// outcome is quantised once per SIM call, 7 cells per movable vertex.
inline std::int64_t RoundToCell(double v) {
  if (!(std::abs(v) < 0x1p52)) return std::llround(v);  // also NaN and ±inf
  const auto t = static_cast<std::int64_t>(v);         // toward zero, exact
  const double fraction = v - static_cast<double>(t);  // exact below 2^52
  return t + (fraction >= 0.5) - (fraction <= -0.5);
}

// Bit-identical rotation parts of two poses.
inline bool SameRotationBits(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  for (int c = 0; c < 3; ++c) {
    if (std::memcmp(&a.matrix()(0, c), &b.matrix()(0, c), 3 * sizeof(double)) != 0) return false;
  }
  return true;
}

// The hash of a key's cells: four lanes that run independently, finished by
// splitmix64's finaliser. Keys are hashed once per SIM call, and one chain of
// dependent multiplies over the 28 cells of the cabinet's key took as long as
// the rest of QuantiseInto; only equal cells need equal hashes.
std::uint64_t HashCells(const std::int64_t* cells, std::size_t n) {
  constexpr std::uint64_t kOdd = 0x9e3779b97f4a7c15ull;
  std::uint64_t lane[4] = {0x243f6a8885a308d3ull, 0x13198a2e03707344ull, 0xa4093822299f31d0ull,
                           0x082efa98ec4e6c89ull};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    for (std::size_t l = 0; l < 4; ++l) lane[l] = (lane[l] ^ static_cast<std::uint64_t>(cells[i + l])) * kOdd;
  }
  for (; i < n; ++i) lane[i % 4] = (lane[i % 4] ^ static_cast<std::uint64_t>(cells[i])) * kOdd;
  std::uint64_t v = lane[0] ^ std::rotl(lane[1], 16) ^ std::rotl(lane[2], 32) ^ std::rotl(lane[3], 48);
  v = (v ^ (v >> 30)) * 0xbf58476d1ce4e5b9ull;
  v = (v ^ (v >> 27)) * 0x94d049bb133111ebull;
  return v ^ (v >> 31);
}

}  // namespace

std::uint64_t BeliefMdp::QuantiseInto(const State& x, std::int64_t* cells) const {
  const double pos_cell = problem_.options.state_tolerance;
  // A quaternion component changes by about half the rotation angle.
  const double quat_cell = 0.5 * problem_.options.orientation_tolerance;
  std::int64_t* const first = cells;
  // The vertices of one body share their rotation bit for bit (SIM moves them
  // by one motion), so its quaternion cells are computed once per run of them.
  const Eigen::Isometry3d* last_rotation = nullptr;
  const std::int64_t* last_quat = nullptr;
  for (const int v : movable_) {
    const Eigen::Isometry3d& X = x[v];
    for (int i = 0; i < 3; ++i) *cells++ = RoundToCell(X.translation()[i] / pos_cell);
    if (last_rotation != nullptr && SameRotationBits(X, *last_rotation)) {
      cells = std::copy(last_quat, last_quat + 4, cells);
      continue;
    }
    last_rotation = &X;
    last_quat = cells;
    Eigen::Quaterniond q(X.linear());
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    for (int i = 0; i < 4; ++i) *cells++ = RoundToCell(q.coeffs()[i] / quat_cell);
  }
  return HashCells(first, static_cast<std::size_t>(cells - first));
}

bool BeliefMdp::SameMovable(const State& a, const State& b) const {
  const double pos2 = problem_.options.state_tolerance * problem_.options.state_tolerance;
  for (const int v : movable_) {
    if ((a[v].translation() - b[v].translation()).squaredNorm() > pos2) return false;
  }
  const double min_trace = 1.0 + 2.0 * std::cos(std::min(problem_.options.orientation_tolerance, 3.14159265358979323846));
  for (const int v : movable_) {
    if ((a[v].linear().transpose() * b[v].linear()).trace() < min_trace - 1e-12) return false;
  }
  return true;
}

std::vector<double> BeliefMdp::Belief(CandidateMask mask) const {
  std::vector<double> b(prior_.size(), 0.0);
  double total = 0.0;
  for (std::size_t k = 0; k < prior_.size(); ++k) {
    if (mask & (CandidateMask{1} << k)) total += prior_[k];
  }
  if (total <= 0.0) return b;
  for (std::size_t k = 0; k < prior_.size(); ++k) {
    if (mask & (CandidateMask{1} << k)) b[k] = prior_[k] / total;
  }
  return b;
}

namespace {
const std::vector<BeliefMdp::SimPeer> kNoPeers;
}  // namespace

std::size_t BeliefMdp::CalcSuccessors(const State& x, CandidateMask mask, int action,
                                      std::vector<SuccessorGroup>* groups, std::uint64_t* sim_calls) const {
  const Eigen::Vector3d& force = forces_[action];
  const std::size_t cells = key_size();
  thread_local State next;
  thread_local std::vector<std::int64_t> key;
  key.resize(cells);
  std::size_t used = 0;
  double total = 0.0;
  bool all_still = true;
  // Per simulated candidate: the group it joined and its mode trace.
  thread_local std::vector<std::int32_t> group_of;
  thread_local std::vector<char> traced;
  thread_local std::vector<std::uint64_t> traces;
  const std::size_t num_edges = graphs_.empty() ? 0 : graphs_[0].edges().size();
  // A single candidate has no peer to share with: its SIM calls need no trace.
  const bool sharing = !std::has_single_bit(mask) && (sim_leaders_ & mask) != 0;
  if (sharing) {
    group_of.assign(graphs_.size(), -1);
    traced.assign(graphs_.size(), 0);
    traces.resize(graphs_.size() * num_edges);
  }
  for (std::size_t k = 0; k < graphs_.size(); ++k) {
    const CandidateMask bit = CandidateMask{1} << k;
    if (!(mask & bit)) continue;
    total += prior_[k];
    // A peer simulated before whose motion used no mode that differs in k
    // moved x exactly as k would: k joins its group.
    std::int32_t shared = -1;
    for (const SimPeer& peer : sharing ? sim_peers_[k] : kNoPeers) {
      const auto j = static_cast<std::size_t>(peer.candidate);
      if (!traced[j]) continue;
      const std::uint64_t* trace = &traces[j * num_edges];
      bool alike = true;
      for (std::size_t e = 0; e < num_edges && alike; ++e) alike = (trace[e] & peer.differs[e]) == 0;
      if (alike) {
        shared = group_of[j];
        break;
      }
    }
    if (shared >= 0) {
      SuccessorGroup& group = (*groups)[static_cast<std::size_t>(shared)];
      group.mask |= bit;
      group.probability += prior_[k];
      group_of[k] = shared;
      continue;
    }
    if (sharing && (sim_leaders_ & bit)) {
      traced[k] = simulator_->StepIntoTraced(graphs_[k], x, action_vertex_, force, &next, &traces[k * num_edges]);
    }
    if (!sharing || !traced[k]) simulator_->StepInto(graphs_[k], x, action_vertex_, force, &next);
    ++*sim_calls;
    // Group by the cell that identifies belief states, so that every member
    // of a group leads to the same belief state as it would alone.
    const std::uint64_t hash = QuantiseInto(next, key.data());
    if (all_still && !SameMovable(x, next)) all_still = false;
    SuccessorGroup* match = nullptr;
    for (std::size_t g = 0; g < used; ++g) {
      SuccessorGroup& group = (*groups)[g];
      if (group.hash == hash && std::equal(key.begin(), key.end(), group.cells.begin())) {
        match = &group;
        break;
      }
    }
    if (match != nullptr) {
      match->mask |= bit;
      match->probability += prior_[k];
      if (sharing) group_of[k] = static_cast<std::int32_t>(match - groups->data());
      continue;
    }
    if (sharing) group_of[k] = static_cast<std::int32_t>(used);
    if (used == groups->size()) groups->emplace_back();
    SuccessorGroup& g = (*groups)[used++];
    g.cost = CalcCost(x, next);
    g.x = next;
    g.cells.assign(key.begin(), key.end());
    g.hash = hash;
    g.mask = bit;
    g.probability = prior_[k];
  }
  if (all_still) return 0;
  for (std::size_t g = 0; g < used; ++g) (*groups)[g].probability /= total;
  return used;
}

}  // namespace gkplan
