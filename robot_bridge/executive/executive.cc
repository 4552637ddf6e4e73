// SPDX-License-Identifier: Apache-2.0
// Algorithm 3 (docs/executive.md). Frames: W world, V a vertex, E the hand.
#include "robot_bridge/executive/executive.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "core/fit/fit.h"
#include "core/gkgraph/gkgraph.h"
#include "core/planner.h"
#include "core/util/format.h"
#include "proto/convert/convert.h"

namespace gkplan::executive {
namespace {

/// [m] A track row this close to the previous one (and turned < 0.01 rad) repeats it.
constexpr double kStill = 0.002;

Eigen::Vector3d VecOf(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

/// "a, b, c".
std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

/// "4.1 mm" below 1 cm, else "3.2 cm".
std::string Distance(double m) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1);
  if (m < 0.01) {
    out << m * 1000.0 << " mm";
  } else {
    out << m * 100.0 << " cm";
  }
  return out.str();
}

std::string Metres(double m) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << m << " m";
  return out.str();
}

std::string Point(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return out.str();
}

void CheckOption(bool ok, const char* path, double value, const char* expected) {
  if (!ok) throw InvalidArgument(Format("{}: {} (expected {})", path, value, expected));
}

void ValidateOptions(const ExecutiveOptions& o) {
  CheckOption(o.match_tolerance > 0.0 && std::isfinite(o.match_tolerance), "match_tolerance", o.match_tolerance,
              "a finite distance > 0 m");
  CheckOption(o.position_sigma > 0.0 && std::isfinite(o.position_sigma), "position_sigma", o.position_sigma,
              "a finite standard deviation > 0 m");
  CheckOption(o.orientation_sigma > 0.0 && std::isfinite(o.orientation_sigma), "orientation_sigma",
              o.orientation_sigma, "a finite standard deviation > 0 rad");
  CheckOption(o.explain_sigmas > 0.0, "explain_sigmas", o.explain_sigmas, "> 0");
  CheckOption(o.prune_below >= 0.0 && o.prune_below < 1.0, "prune_below", o.prune_below, "a probability in [0, 1)");
  CheckOption(o.max_actions >= 0, "max_actions", o.max_actions, ">= 0");
  CheckOption(o.track_tolerance > 0.0 && std::isfinite(o.track_tolerance), "track_tolerance", o.track_tolerance,
              "a finite distance > 0 m");
  CheckOption(o.max_fits >= 0, "max_fits", o.max_fits, ">= 0");
  CheckOption(o.fit_prismatic_travel > 0.0 && std::isfinite(o.fit_prismatic_travel), "fit_prismatic_travel",
              o.fit_prismatic_travel, "a finite distance > 0 m");
  CheckOption(o.fit_revolute_travel > 0.0 && std::isfinite(o.fit_revolute_travel), "fit_revolute_travel",
              o.fit_revolute_travel, "a finite angle > 0 rad");
  CheckOption(o.initial_goal_margin >= 0.0 && std::isfinite(o.initial_goal_margin), "initial_goal_margin",
              o.initial_goal_margin, "a finite distance >= 0 m");
}

/// The problem with every edge's reference pinned to the relative pose in the
/// problem's vertices, so that joint coordinates and limits keep their meaning
/// when the executive replans from a later state.
Problem PinReferences(Problem p) {
  std::unordered_map<std::string, int> index;
  for (std::size_t k = 0; k < p.vertices.size(); ++k) index.emplace(p.vertices[k].id, static_cast<int>(k));
  for (Mechanism& m : p.candidates) {
    for (Edge& e : m.edges) {
      if (e.reference) continue;
      const auto from = index.find(e.from);
      const auto to = index.find(e.to);
      if (from == index.end() || to == index.end()) continue;  // ValidateProblem has named it already
      e.reference = p.vertices[from->second].pose.inverse() * p.vertices[to->second].pose;
    }
  }
  return p;
}

/// A vertex seen in an observation: its index and the pose as seen.
struct Seen {
  int k = -1;
  Eigen::Isometry3d X_WV = Eigen::Isometry3d::Identity();
};

class Episode {
 public:
  Episode(const Problem& problem, World& world, Planner& planner, const ExecutiveOptions& options)
      : problem_(PinReferences(problem)),
        table_(problem_.vertices),
        world_(world),
        planner_(planner),
        options_(options) {
    for (std::size_t i = 0; i < problem_.candidates.size(); ++i) {
      graphs_.emplace_back(table_, problem_.candidates[i], Format("candidates[{}]", i));
    }
    goal_ = table_.Find(problem_.goal.vertex);
    action_ = problem_.actions.vertex.empty() ? goal_ : table_.Find(problem_.actions.vertex);
    belief_ = problem_.belief;
    if (belief_.empty()) belief_.assign(problem_.candidates.size(), 1.0 / problem_.candidates.size());
    if (problem_.goal.kind == Goal::Kind::kDisplacement) goal_margin_ = options_.initial_goal_margin;
  }

  /// The episode, with a malformed planner response (a bad pose in a policy
  /// node) turned into a kPlannerError stop.
  EpisodeResult Run();

 private:
  void Loop();
  bool IsFixed(int k) const { return table_.vertices()[k].fixed; }
  BeliefEntries Entries(const std::vector<double>& b) const;
  int MostLikely() const;
  std::string Names(const std::vector<double>& b) const;
  std::string CandidateNames(const v1::Outcome& o) const;
  double Displacement() const { return (x_[goal_].translation() - p0_).norm(); }
  bool GoalHolds() const;
  Problem ProblemAt(const State& x) const;

  /// Plans from x_ with belief_; false (and the episode stopped) on failure.
  bool MakePlan(const std::string& why);
  /// Stops the episode on a failed `rpc` call: planner unavailable when the
  /// status is transient, else planner error.
  void StopOnPlannerFailure(const char* rpc, const grpc::Status& status);
  /// Stops when the fresh plan cannot be followed; false then.
  bool CheckFreshPlan();
  const v1::PolicyNode& Node(std::uint32_t id) const { return plan_.policy().nodes(node_index_.at(id)); }
  State NodeState(std::uint32_t id) const;
  /// Per candidate, the state the policy predicts after node `node`'s action
  /// under it (the outcome naming it); none for a candidate no outcome names,
  /// and for every candidate when `node` is null (a probe).
  std::vector<std::optional<State>> PredictedStates(const v1::PolicyNode* node) const;
  /// The observation in the executive's state: seen vertices, the hand, and
  /// estimates of the hidden ones (docs/executive.md, "The state, and
  /// occlusion"). `predicted` is PredictedStates of the step's node (empty
  /// before the first step).
  State Ingest(const WorldObservation& z, const State& x_prev, const std::vector<std::optional<State>>& predicted,
               std::vector<Seen>* seen, std::vector<VertexObservation>* estimated) const;
  void Stop(StopReason reason, std::string why);
  void StopCannotOpen(const std::vector<double>& b, const std::string& what);
  enum class Update { kUpdated, kStopped, kUnexplained };
  /// UpdateBelief from x_prev after `force`: kStopped (and the episode
  /// stopped) when it fails, kUnexplained (the belief unchanged, the sentence
  /// in `*unexplained`) when nothing explains the observation.
  Update UpdateBelief(const State& x_prev, const Eigen::Vector3d& force, const std::vector<Seen>& seen,
                      StepRecord* record, std::string* unexplained);

  /// The path candidate i gives the action vertex from its start on the
  /// track: its one joint between the world body and the action vertex's
  /// body (rigid when they are one body). None when the candidate's bodies
  /// change with the state or the action vertex hangs on a chain of joints.
  std::optional<fit::ModelFit> CandidatePath(int i) const;
  /// True (and why) when the path of every candidate still possible misses
  /// the track by more than track_tolerance.
  bool TrackMissed(std::string* why) const;
  /// Candidate `base` with the edges between the world body and the action
  /// vertex's body given the fitted joint; none when the action vertex is on
  /// the world body of `base` or no edge joins the two.
  std::optional<Mechanism> FittedCandidate(int base, const fit::ModelFit& fit, const std::string& name) const;
  /// Fits the track, adds the fits as candidates with priors from their BIC
  /// and zeroes the others; true then (and a summary in `*summary`), false
  /// with the reason in `*failure` when no fit could be added.
  bool Refit(int step, const std::string& why, std::string* summary, std::string* failure);

  Problem problem_;
  VertexTable table_;
  World& world_;
  Planner& planner_;
  const ExecutiveOptions& options_;
  std::vector<GkGraph> graphs_;
  int goal_ = -1;
  int action_ = -1;

  EpisodeResult result_;
  bool stopped_ = false;
  State x_;
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WE_ = Eigen::Isometry3d::Identity();
  /// The posterior of every observation so far (Eq. 4 after every step):
  /// what plans start from. A matched branch's own belief (its candidate set
  /// S) is not adopted: a match on noise must not rule the truth out for good.
  std::vector<double> belief_;
  v1::PlanResponse plan_;
  std::unordered_map<std::uint32_t, int> node_index_;
  std::uint32_t node_ = 0;
  std::uint64_t seq_ = 0;
  /// X_WV of the action vertex at the start and after every step it was seen.
  std::vector<Eigen::Isometry3d> track_;
  /// Probing: the last fit found the track still (RIGID), so the next command
  /// is the action-set force farthest from every force tried, not the policy's.
  static constexpr int kMaxProbes = 8;
  bool probing_ = false;
  bool still_ = false;  ///< the last Refit failed because nothing moved
  int probes_ = 0;
  std::vector<Eigen::Vector3d> tried_;  ///< W [unit force] every force sent
  /// The force of the action set whose largest cosine to the forces tried is smallest.
  Eigen::Vector3d ProbeForce() const;

  /// The lock check (docs/executive.md, "Probing before cannot open"): before
  /// a CANNOT_OPEN verdict on an action vertex that has not left its start,
  /// push along the axes of its start frame that no force has pushed along
  /// yet, and fit what moves. True (the next command a lock probe) when a
  /// probe is due; false when the verdict stands.
  bool ProbeBeforeCannotOpen(const std::string& what);
  /// The next lock probe in lock_force_ (and its name in lock_axis_): the
  /// untried, reachable axis farthest from every force tried; false when none is left.
  bool NextLockProbe();
  /// The action vertex has stayed within track_tolerance of its start.
  bool TrackStill() const;
  /// The CANNOT_OPEN verdict `what`, or a lock probe first: false (and the
  /// episode stopped, naming what was probed) when the verdict stands.
  bool CannotOpen(const std::string& what);
  /// Pushes along an axis cosine-closer than this to a force tried count as tried.
  static constexpr double kTriedCosine = 0.9;
  /// A lock probe that moved the vertex without a fit yet is repeated up to this often.
  static constexpr int kMaxLockRepeats = 3;
  bool lock_check_ = false;           ///< the probes under way are a lock check
  std::string lock_what_;             ///< the verdict they check
  Eigen::Vector3d lock_force_ = Eigen::Vector3d::Zero();  ///< W [unit force] the next lock probe
  std::string lock_axis_;             ///< its name: "+y"
  std::vector<std::string> lock_probed_;   ///< the axes probed, in order
  std::vector<std::string> lock_refused_;  ///< the axes the reach check refused
  int lock_repeats_ = 0;
  /// [m] Added to a displacement goal in every plan request: from the start
  /// ExecutiveOptions::initial_goal_margin, and once a policy's goal node was
  /// reached in prediction but not in the observation at least the predicted
  /// displacement less the seen one, plus the planner's state_tolerance (at
  /// most one step). 0 after a plan that the margin made unreachable.
  double goal_margin_ = 0.0;
  /// The plan being made replaces a policy that ended in a dead end with the
  /// margin on: a verdict on it is the dead end's ("does not move").
  bool replan_at_dead_end_ = false;
};

BeliefEntries Episode::Entries(const std::vector<double>& b) const {
  BeliefEntries out;
  for (std::size_t i = 0; i < problem_.candidates.size(); ++i) {
    out.emplace_back(problem_.candidates[i].name, i < b.size() ? b[i] : 0.0);
  }
  return out;
}

int Episode::MostLikely() const {
  int best = 0;
  for (std::size_t i = 1; i < belief_.size(); ++i) {
    if (belief_[i] > belief_[best]) best = static_cast<int>(i);
  }
  return best;
}

std::string Episode::Names(const std::vector<double>& b) const {
  std::string out;
  for (std::size_t i = 0; i < problem_.candidates.size() && i < b.size(); ++i) {
    if (!(b[i] > 0.0)) continue;
    if (!out.empty()) out += ", ";
    out += problem_.candidates[i].name;
  }
  return out;
}

std::string Episode::CandidateNames(const v1::Outcome& o) const {
  std::string out;
  for (std::uint32_t c : o.candidates()) {
    if (!out.empty()) out += ", ";
    out += c < problem_.candidates.size() ? problem_.candidates[c].name : Format("#{}", c);
  }
  return out;
}

bool Episode::GoalHolds() const {
  const Goal& goal = problem_.goal;
  if (goal.kind == Goal::Kind::kDisplacement) return Displacement() >= goal.displacement - 1e-9;

  const Eigen::Isometry3d& X = x_[goal_];
  if ((X.translation() - goal.target.translation()).norm() > goal.position_tolerance + 1e-9) return false;
  if (goal.orientation_tolerance >= 3.14159265358979323846) return true;
  return Eigen::Quaterniond(X.linear()).angularDistance(Eigen::Quaterniond(goal.target.linear())) <=
         goal.orientation_tolerance + 1e-9;
}

Problem Episode::ProblemAt(const State& x) const {
  Problem p = problem_;
  for (std::size_t k = 0; k < x.size(); ++k) p.vertices[k].pose = x[k];
  p.belief = belief_;
  // The displacement is the episode's: measured from where the goal vertex
  // was at the start, not from the state this request plans from.
  if (p.goal.kind == Goal::Kind::kDisplacement) {
    p.goal.origin = p0_;
    // After a goal predicted but not seen, plans ask for the shortfall more
    // (docs/executive.md, "Falling short of a predicted goal").
    p.goal.displacement += goal_margin_;
  }
  return p;
}

void Episode::Stop(StopReason reason, std::string why) {
  stopped_ = true;
  result_.success = reason == StopReason::kGoalReached;
  result_.stop = reason;
  result_.reason = std::move(why);
}

void Episode::StopCannotOpen(const std::vector<double>& b, const std::string& what) {
  Stop(StopReason::kCannotOpen, Format("cannot open: {} (candidates left: {})", what, Names(b)));
}

void Episode::StopOnPlannerFailure(const char* rpc, const grpc::Status& status) {
  const bool transient = IsTransient(status.error_code());
  Stop(transient ? StopReason::kPlannerUnavailable : StopReason::kPlannerError,
       Format("{}: {} failed: {}: {}", transient ? "planning service unreachable" : "planner error", rpc,
              convert::StatusCodeName(status.error_code()), status.error_message()));
}

bool Episode::MakePlan(const std::string& why) {
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(ProblemAt(x_));
  request.set_request_id(Format("{}-plan-{}", options_.request_id, result_.plans.size()));
  v1::PlanResponse response;
  const grpc::Status status = planner_.Plan(request, &response);
  if (!status.ok()) {
    StopOnPlannerFailure("Plan", status);
    return false;
  }
  if (goal_margin_ > 0.0 && (response.status() == v1::INFEASIBLE || response.policy().nodes_size() == 0 ||
                             response.policy().nodes(0).dead_end())) {
    // The margin made the goal unreachable under every candidate (a drawer
    // whose travel ends at the goal): plan for the goal itself.
    goal_margin_ = 0.0;
    *request.mutable_problem() = convert::ToProto(ProblemAt(x_));
    response.Clear();
    const grpc::Status again = planner_.Plan(request, &response);
    if (!again.ok()) {
      StopOnPlannerFailure("Plan", again);
      return false;
    }
  }
  PlanRecord record;
  record.step = static_cast<int>(result_.steps.size());
  record.why = why;
  record.status = v1::PlanStatus_Name(response.status());
  record.planning_ms = response.stats().planning_ms();
  record.expansions = response.stats().expansions();
  record.sim_calls = response.stats().sim_calls();
  record.solution_size = response.stats().solution_size();
  record.expected_cost = response.expected_cost();
  record.believed = problem_.candidates[MostLikely()].name;
  record.belief = Entries(belief_);
  result_.plans.push_back(std::move(record));
  plan_ = std::move(response);
  node_index_.clear();
  for (int i = 0; i < plan_.policy().nodes_size(); ++i) node_index_.emplace(plan_.policy().nodes(i).id(), i);
  node_ = 0;
  return CheckFreshPlan();
}

bool Episode::CheckFreshPlan() {
  const bool at_dead_end = replan_at_dead_end_;
  replan_at_dead_end_ = false;
  if (plan_.status() == v1::INFEASIBLE) {
    const std::string what =
        at_dead_end ? "the object does not move under any candidate still consistent with what was seen"
                    : "no policy reaches the goal under any candidate still consistent with what was seen";
    return CannotOpen(what);
  }
  if (node_index_.count(0) == 0) {
    Stop(StopReason::kPlannerError, "planner error: the policy has no start node");
    return false;
  }
  const v1::PolicyNode& start = Node(0);
  if (start.dead_end()) {
    const std::string what = "the object does not move under any candidate still consistent with what was seen";
    return CannotOpen(what);
  }
  if (start.action() < 0 && !start.goal()) {
    Stop(StopReason::kPlannerError,
         Format("planner error: the {} policy has no action at its start node", v1::PlanStatus_Name(plan_.status())));
    return false;
  }
  return true;
}

State Episode::NodeState(std::uint32_t id) const {
  State x = x_;
  for (const v1::Vertex& v : Node(id).vertices()) {
    const int k = table_.Find(v.id());
    if (k >= 0) x[k] = convert::PoseFromProto(v.pose(), "policy.nodes.vertices.pose");
  }
  return x;
}

std::vector<std::optional<State>> Episode::PredictedStates(const v1::PolicyNode* node) const {
  std::vector<std::optional<State>> out(graphs_.size());
  for (int i = 0; i < (node == nullptr ? 0 : node->outcomes_size()); ++i) {
    const v1::Outcome& o = node->outcomes(i);
    if (node_index_.count(o.node()) == 0) continue;
    const State x = NodeState(o.node());
    for (std::uint32_t c : o.candidates()) {
      if (c < out.size()) out[c] = x;
    }
  }
  return out;
}

State Episode::Ingest(const WorldObservation& z, const State& x_prev,
                      const std::vector<std::optional<State>>& predicted, std::vector<Seen>* seen,
                      std::vector<VertexObservation>* estimated) const {
  State x = x_prev;
  std::vector<char> is_seen(x.size(), 0);
  if (z.grasped && z.X_WE.matrix().allFinite()) {
    // The hand holds the grasp point: the arm's own pose is its sighting,
    // and a better one than the camera's (joint encoders, not pixels).
    is_seen[action_] = 1;
    seen->push_back({action_, z.X_WE});
    if (!IsFixed(action_)) x[action_] = z.X_WE;
  }
  for (const VertexObservation& v : z.vertices) {
    const int k = table_.Find(v.id);
    // Markers that are not vertices of the problem (other objects) are ignored.
    if (k < 0 || !v.visible || is_seen[k] || !v.X_WV.matrix().allFinite()) continue;
    is_seen[k] = 1;
    seen->push_back({k, v.X_WV});
    // Fixed vertices stay where the candidates were built: their axes live
    // in these frames, and parallel joints re-anchored to independently
    // noisy sightings would disagree and lock the object.
    if (!IsFixed(k)) x[k] = v.X_WV;
  }
  std::vector<int> hidden;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!is_seen[k] && !IsFixed(static_cast<int>(k))) hidden.push_back(static_cast<int>(k));
  }
  if (hidden.empty()) return x;

  auto tree_at = [&](int i, const State& state) {
    const GkGraph& graph = graphs_[i];
    return graph.BuildBodyTree(state, graph.ActiveModes(state));
  };
  // The bodies of every candidate still possible, before the step and in its
  // predicted state after it: a hidden vertex keeps its pose relative to a
  // seen one only if they are one body throughout the step, and it is the
  // truth's bodies that move them, not the most likely candidate's (a grasp
  // on a lever is one body with the door under `locked`, not under a latch).
  std::vector<BodyTreeResult> possible;
  for (std::size_t i = 0; i < graphs_.size() && i < belief_.size(); ++i) {
    if (!(belief_[i] > 0.0)) continue;
    possible.push_back(tree_at(static_cast<int>(i), x_prev));
    if (i < predicted.size() && predicted[i]) possible.push_back(tree_at(static_cast<int>(i), *predicted[i]));
  }
  auto one_body_under_all = [&](int a, int b) {
    return !possible.empty() && std::all_of(possible.begin(), possible.end(), [&](const BodyTreeResult& t) {
      return t.error == TreeError::kNone && t.tree.body_of_vertex[a] == t.tree.body_of_vertex[b];
    });
  };
  // Failing that, the most likely candidate's bodies in its predicted state.
  const int best = MostLikely();
  const std::optional<State> best_predicted =
      static_cast<std::size_t>(best) < predicted.size() ? predicted[best] : std::nullopt;
  const BodyTreeResult best_tree = tree_at(best, best_predicted ? *best_predicted : x_prev);
  auto one_body_under_best = [&](int a, int b) {
    return best_tree.error == TreeError::kNone && best_tree.tree.body_of_vertex[a] == best_tree.tree.body_of_vertex[b];
  };
  // The seen vertex nearest to hidden vertex k before the step that `mates` accepts, or -1.
  auto nearest_seen = [&](int k, auto mates) {
    int mate = -1;
    double nearest = std::numeric_limits<double>::infinity();
    for (const Seen& s : *seen) {
      if (!mates(s.k, k)) continue;
      const double d = (x_prev[s.k].translation() - x_prev[k].translation()).norm();
      if (d < nearest) {
        nearest = d;
        mate = s.k;
      }
    }
    return mate;
  };
  for (int k : hidden) {
    int mate = nearest_seen(k, one_body_under_all);
    if (mate < 0) mate = nearest_seen(k, one_body_under_best);
    if (mate >= 0) {
      x[k] = x[mate] * (x_prev[mate].inverse() * x_prev[k]);
    } else if (best_predicted) {
      x[k] = (*best_predicted)[k];
    }
    estimated->push_back({table_.vertices()[k].id, x[k], false});
  }
  return x;
}

Episode::Update Episode::UpdateBelief(const State& x_prev, const Eigen::Vector3d& force,
                                     const std::vector<Seen>& seen, StepRecord* record, std::string* unexplained) {
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = convert::ToProto(ProblemAt(x_prev));
  *request.mutable_force() = [&] {
    v1::Vec3 f;
    f.set_x(force.x());
    f.set_y(force.y());
    f.set_z(force.z());
    return f;
  }();
  // Every candidate predicts the fixed vertices where they are; they would
  // add the same term to every log-likelihood, so only movable ones go in.
  for (const Seen& s : seen) {
    if (IsFixed(s.k)) continue;
    v1::Vertex* v = request.add_observed();
    v->set_id(table_.vertices()[s.k].id);
    *v->mutable_pose() = convert::PoseToProto(s.X_WV);
    record->update_vertices.push_back(table_.vertices()[s.k].id);
  }
  if (request.observed_size() == 0) {
    Stop(StopReason::kWorldError, Format("nothing to update the belief with: no movable vertex seen after step {}",
                                         record->index));
    return Update::kStopped;
  }
  request.set_position_sigma(options_.position_sigma);
  request.set_orientation_sigma(options_.orientation_sigma);
  v1::UpdateBeliefResponse response;
  const grpc::Status status = planner_.UpdateBelief(request, &response);
  if (!status.ok()) {
    StopOnPlannerFailure("UpdateBelief", status);
    return Update::kStopped;
  }
  if (!response.explained()) {
    *unexplained = Format("no candidate explains the observation after step {}: every likelihood underflows; vertex '{}' "
                          "disagrees most",
                          record->index, response.worst_vertex());
    return Update::kUnexplained;
  }
  if (response.belief_size() != static_cast<int>(belief_.size()) ||
      response.log_likelihood_size() != static_cast<int>(belief_.size())) {
    Stop(StopReason::kPlannerError, Format("planner error: UpdateBelief answered {} probabilities for {} candidates",
                                           response.belief_size(), belief_.size()));
    return Update::kStopped;
  }
  int best = -1;
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    if (!(belief_[i] > 0.0)) continue;
    if (best < 0 || response.log_likelihood(static_cast<int>(i)) > response.log_likelihood(best)) {
      best = static_cast<int>(i);
    }
  }
  // -2 log N = Σ (error / σ)² over the observed vertices (up to a constant
  // the planner leaves out): its RMS per vertex, in sigmas.
  const double rms = std::sqrt(std::max(0.0, -2.0 * response.log_likelihood(best)) / request.observed_size());
  if (!(rms <= options_.explain_sigmas)) {
    std::ostringstream sigmas;
    sigmas << std::fixed << std::setprecision(1) << rms;
    *unexplained =
        Format("no candidate explains the observation after step {}: the most likely, '{}', is off by {} sigma "
               "per seen vertex (sigma = {} m, limit {}); vertex '{}' disagrees most",
               record->index, problem_.candidates[best].name, sigmas.str(), options_.position_sigma,
               options_.explain_sigmas, response.worst_vertex());
    return Update::kUnexplained;
  }
  std::vector<double> posterior(response.belief().begin(), response.belief().end());
  const double top = *std::max_element(posterior.begin(), posterior.end());
  double total = 0.0;
  for (double& b : posterior) {
    if (b < options_.prune_below && b < top) b = 0.0;
    total += b;
  }
  for (double& b : posterior) b /= total;
  belief_ = std::move(posterior);
  return Update::kUpdated;
}

std::optional<fit::ModelFit> Episode::CandidatePath(int i) const {
  const GkGraph& graph = graphs_[i];
  const BodyTree* tree = graph.static_tree();
  if (tree == nullptr || track_.empty()) return std::nullopt;
  fit::ModelFit path;
  path.fitted = true;
  path.start = track_.front().translation();
  path.point = path.start;
  const int body = tree->body_of_vertex[action_];
  if (body == tree->world_body) return path;  // rigid: the action vertex stays where it started
  const int g = tree->parent_group[body];
  if (g < 0 || tree->groups[g].parent_body != tree->world_body) return std::nullopt;
  const JointMember& rep = tree->groups[g].members[0];
  const Joint& joint = graph.JointOf(rep.edge, rep.mode);
  // Fixed vertices never move and the from vertex's start pose anchors the
  // axis: the problem's vertices, the frames the candidate was built in.
  const Eigen::Isometry3d& X_Wi = problem_.vertices[graph.edges()[rep.edge].from].pose;
  path.direction = (X_Wi.linear() * joint.axis).normalized();
  if (joint.type == JointType::kPrismatic) {
    path.type = fit::ModelType::kPrismatic;
  } else if (joint.type == JointType::kRevolute) {
    path.type = fit::ModelType::kRevolute;
    // The circle's centre in the plane of the start: PathDistance counts
    // the offset along the axis from `point` as a miss, and the joint's
    // point may sit anywhere on the axis (a cabinet's at the door's foot).
    const Eigen::Vector3d c = X_Wi * joint.point;
    const Eigen::Vector3d v = path.start - c;
    path.point = c + v.dot(path.direction) * path.direction;
    path.radius = (v - v.dot(path.direction) * path.direction).norm();
  }
  return path;
}

bool Episode::TrackMissed(std::string* why) const {
  if (!options_.fit_models || static_cast<int>(result_.fits.size()) >= options_.max_fits || track_.size() < 3) {
    return false;
  }
  int nearest = -1;
  double nearest_miss = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    if (!(belief_[i] > 0.0)) continue;
    const std::optional<fit::ModelFit> path = CandidatePath(static_cast<int>(i));
    if (!path) return false;  // a path this test cannot draw: the candidate may explain it
    double miss = 0.0;
    for (const Eigen::Isometry3d& X : track_) miss = std::max(miss, fit::PathDistance(*path, X.translation()));
    if (miss <= options_.track_tolerance) return false;
    if (miss < nearest_miss) {
      nearest_miss = miss;
      nearest = static_cast<int>(i);
    }
  }
  if (nearest < 0) return false;
  *why = Format("the path of every candidate misses the track: the nearest, '{}', by {} (tolerance {})",
                problem_.candidates[nearest].name, Distance(nearest_miss), Distance(options_.track_tolerance));
  return true;
}

std::optional<Mechanism> Episode::FittedCandidate(int base, const fit::ModelFit& fit, const std::string& name) const {
  const GkGraph& graph = graphs_[base];
  const State x0 = table_.start_state();
  const BodyTreeResult tree = graph.BuildBodyTree(x0, graph.ActiveModes(x0));
  if (tree.error != TreeError::kNone) return std::nullopt;
  const int world = tree.tree.world_body;
  const int moving = tree.tree.body_of_vertex[action_];
  if (moving == world) return std::nullopt;
  Mechanism c = problem_.candidates[base];
  c.name = name;
  bool joined = false;
  for (Edge& e : c.edges) {
    const int from = table_.Find(e.from);
    const int to = table_.Find(e.to);
    const int body_from = tree.tree.body_of_vertex[from];
    const int body_to = tree.tree.body_of_vertex[to];
    const bool forward = body_from == world && body_to == moving;
    const bool backward = body_from == moving && body_to == world;
    if (!forward && !backward) continue;
    // The joint lives in the from vertex's frame at the start; with `from`
    // on the moving side the fixed side turns the other way relative to it.
    const Eigen::Isometry3d& X_Wi = x0[from];
    Joint j;
    j.type = fit.type == fit::ModelType::kPrismatic ? JointType::kPrismatic : JointType::kRevolute;
    j.axis = (X_Wi.linear().transpose() * (forward ? fit.direction : Eigen::Vector3d(-fit.direction))).normalized();
    j.point = j.type == JointType::kRevolute ? Eigen::Vector3d(X_Wi.inverse() * fit.point) : Eigen::Vector3d::Zero();
    // The observed range, widened to the joint's plausible travel in the
    // direction it opened (the fit orients the axis so that it is positive),
    // and a little behind the start for the noise of the first sighting.
    const bool prismatic = j.type == JointType::kPrismatic;
    const double slack = prismatic ? 0.02 : 0.05;
    j.lower = std::min(fit.lower, 0.0) - slack;
    j.upper = std::max(fit.upper, prismatic ? options_.fit_prismatic_travel : options_.fit_revolute_travel);
    e.modes = {EdgeMode{{}, j}};
    joined = true;
  }
  if (!joined) return std::nullopt;
  return c;
}

Eigen::Vector3d Episode::ProbeForce() const {
  const std::vector<Eigen::Vector3d> forces = ResolveForces(problem_.actions);
  Eigen::Vector3d best = forces.front();
  double best_cos = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& f : forces) {
    double worst = 0.0;
    // Signed: the reverse of a force tried is a new probe (a joint at its limit moves only one way).
    for (const Eigen::Vector3d& t : tried_) worst = std::max(worst, f.normalized().dot(t.normalized()));
    if (worst < best_cos - 1e-9) {
      best_cos = worst;
      best = f;
    }
  }
  return best;
}

bool Episode::TrackStill() const {
  for (const Eigen::Isometry3d& X : track_) {
    if ((X.translation() - track_.front().translation()).norm() > options_.track_tolerance) return false;
  }
  return true;
}

bool Episode::NextLockProbe() {
  static const char* const kAxisNames[3] = {"x", "y", "z"};
  const Eigen::Isometry3d& X_WV0 = track_.front();
  // The untried axes, farthest from every force sent first.
  struct Axis {
    double worst;
    Eigen::Vector3d f;
    std::string name;
  };
  std::vector<Axis> axes;
  for (int a = 0; a < 3; ++a) {
    for (const double sign : {1.0, -1.0}) {
      Axis axis{-1.0, sign * X_WV0.linear().col(a).normalized(), Format("{}{}", sign > 0.0 ? "+" : "-", kAxisNames[a])};
      for (const Eigen::Vector3d& t : tried_) axis.worst = std::max(axis.worst, axis.f.dot(t.normalized()));
      if (axis.worst > kTriedCosine) continue;
      if (std::find(lock_refused_.begin(), lock_refused_.end(), axis.name) != lock_refused_.end()) continue;
      axes.push_back(std::move(axis));
    }
  }
  // Cosines equal to 1e-6 keep the frame's order (+x, -x, +y, ...).
  for (Axis& axis : axes) axis.worst = std::round(axis.worst * 1e6);
  std::stable_sort(axes.begin(), axes.end(), [](const Axis& l, const Axis& r) { return l.worst < r.worst; });
  // Asked in that order, and no further than the one chosen: a model that
  // seeds each query with its last answer (the arm's IK) is left at the pose
  // about to be commanded.
  reach::AlwaysReachable everywhere;
  reach::Reachability& reach = options_.reachability != nullptr ? *options_.reachability : everywhere;
  for (const Axis& axis : axes) {
    Eigen::Isometry3d X_W_hand = X_WE_;
    X_W_hand.translation() = x_[action_].translation() + problem_.actions.step * axis.f;
    std::string why;
    if (!reach.Check(X_W_hand, &why)) {
      lock_refused_.push_back(axis.name);
      continue;
    }
    lock_force_ = axis.f;
    lock_axis_ = axis.name;
    return true;
  }
  return false;
}

bool Episode::ProbeBeforeCannotOpen(const std::string& what) {
  if (!options_.fit_models || static_cast<int>(result_.fits.size()) >= options_.max_fits || track_.empty() ||
      !TrackStill()) {
    return false;
  }
  if (!lock_check_) {
    lock_what_ = what;
    lock_probed_.clear();
    lock_refused_.clear();
  }
  lock_repeats_ = 0;
  if (!NextLockProbe()) {
    if (!lock_check_) {
      // Nothing to probe: every axis was pushed along or is out of reach.
      lock_what_ += Format("; no probe: every axis of '{}''s start frame was pushed along already{}",
                           table_.vertices()[action_].id,
                           lock_refused_.empty() ? "" : Format(" or out of the arm's reach ({})", Join(lock_refused_)));
    }
    lock_check_ = true;
    return false;
  }
  lock_check_ = true;
  probing_ = true;
  return true;
}

bool Episode::CannotOpen(const std::string& verdict) {
  if (ProbeBeforeCannotOpen(verdict)) return true;
  if (!lock_check_) {
    StopCannotOpen(belief_, verdict);
    return false;
  }
  std::string what = lock_what_;
  if (!lock_probed_.empty()) {
    what += Format("; {} {} along the untried axes of '{}''s start frame moved nothing ({})", lock_probed_.size(),
                   lock_probed_.size() == 1 ? "probe" : "probes", table_.vertices()[action_].id, Join(lock_probed_));
    if (!lock_refused_.empty()) what += Format("; out of the arm's reach: {}", Join(lock_refused_));
  }
  lock_check_ = false;
  StopCannotOpen(belief_, what);
  return false;
}

bool Episode::Refit(int step, const std::string& why, std::string* summary, std::string* failure) {
  still_ = false;
  if (!options_.fit_models) return false;
  if (static_cast<int>(result_.fits.size()) >= options_.max_fits) {
    *failure = Format("no fit added: {} fits made (max_fits)", result_.fits.size());
    return false;
  }
  // The distinct poses visited: a vertex held still by pushes that did not
  // move it repeats one pose, and a robust fit would take the few rows that
  // moved for outliers of that one.
  fit::Track track;
  for (const Eigen::Isometry3d& X : track_) {
    if (!track.positions.empty() && (X.translation() - track.positions.back()).norm() < kStill &&
        Eigen::Quaterniond(X.linear()).angularDistance(track.orientations.back()) < 0.01) {
      continue;
    }
    track.positions.push_back(X.translation());
    track.orientations.emplace_back(X.linear());
  }
  fit::FitResult r;
  if (track.positions.size() < 2) {
    still_ = true;
    *failure = Format("no fit added: '{}' has not moved", table_.vertices()[action_].id);
    return false;
  }
  try {
    r = fit::FitArticulation(track);
  } catch (const InvalidArgument& e) {
    *failure = Format("no fit added: {}", e.what());
    return false;
  }
  if (r.model == fit::ModelType::kRigid || track.positions.size() < 2) {
    still_ = true;
    *failure = Format("no fit added: the track of '{}' ({} rows) shows no motion (RIGID has the lowest BIC)",
                      table_.vertices()[action_].id, track.positions.size());
    return false;
  }
  const fit::ModelFit& best = r.best();
  double miss = 0.0;
  for (const Eigen::Vector3d& p : track.positions) miss = std::max(miss, fit::PathDistance(best, p));
  if (miss > options_.track_tolerance) {
    *failure = Format("no fit added: the best fit, {}, misses the track by {}", fit::ToString(best.type),
                      Distance(miss));
    return false;
  }
  // The moving models within reach of the best, weighted by BIC (exp(-BIC/2)
  // approximates each model's evidence).
  std::vector<std::pair<const fit::ModelFit*, double>> kept;
  double total = 0.0;
  for (const fit::ModelFit& m : r.models) {
    if (!m.fitted || m.type == fit::ModelType::kRigid) continue;
    const double w = std::exp(-0.5 * (m.bic - best.bic));
    if (w < 1e-3) continue;
    kept.emplace_back(&m, w);
    total += w;
  }
  // The candidate to give the fitted joint: the most likely one whose action
  // vertex is on a moving body, else the first such.
  std::vector<int> order{MostLikely()};
  for (std::size_t i = 0; i < problem_.candidates.size(); ++i) order.push_back(static_cast<int>(i));
  std::vector<Mechanism> added;
  std::vector<double> priors;
  const int k = static_cast<int>(result_.fits.size()) + 1;
  for (const auto& [m, w] : kept) {
    const std::string name = Format("fit{}-{}", k, m->type == fit::ModelType::kPrismatic ? "prismatic" : "revolute");
    for (int base : order) {
      std::optional<Mechanism> c = FittedCandidate(base, *m, name);
      if (!c) continue;
      added.push_back(std::move(*c));
      priors.push_back(w / total);
      break;
    }
  }
  if (added.empty()) {
    *failure = "no fit added: no candidate has an edge between the fixed body and the body of the action vertex";
    return false;
  }
  if (problem_.candidates.size() + added.size() > kMaxCandidates) {
    *failure = Format("no fit added: {} candidates would exceed the {} a request allows",
                      problem_.candidates.size() + added.size(), kMaxCandidates);
    return false;
  }

  FitRecord record;
  record.step = step;
  record.why = why;
  record.model = fit::ToString(best.type);
  record.direction = best.direction;
  record.point = best.point;
  record.lower = best.lower;
  record.upper = best.upper;
  record.inliers = best.inliers;
  record.rows = r.rows;
  for (const fit::ModelFit& m : r.models) {
    record.models.push_back({fit::ToString(m.type), m.fitted, m.log_likelihood, m.bic, m.position_noise});
  }
  for (std::size_t i = 0; i < belief_.size(); ++i) {
    if (belief_[i] > 0.0) record.replaced.push_back(problem_.candidates[i].name);
    belief_[i] = 0.0;
  }
  for (std::size_t a = 0; a < added.size(); ++a) {
    record.added.emplace_back(added[a].name, priors[a]);
    problem_.candidates.push_back(added[a]);
    graphs_.emplace_back(table_, problem_.candidates.back(), Format("candidates[{}]", problem_.candidates.size() - 1));
    belief_.push_back(priors[a]);
  }
  std::ostringstream axis;
  axis << std::fixed << std::setprecision(3) << "axis (" << best.direction.x() << ", " << best.direction.y() << ", "
       << best.direction.z() << ") through " << Point(best.point);
  *summary = Format("{} fitted to {} track rows, {}; added {}", record.model, r.rows, axis.str(),
                    Names(belief_));
  result_.fits.push_back(std::move(record));
  return true;
}

EpisodeResult Episode::Run() {
  try {
    Loop();
  } catch (const InvalidArgument& e) {
    Stop(StopReason::kPlannerError, Format("planner error: malformed response: {}", e.what()));
  }
  result_.replans = std::max(0, static_cast<int>(result_.plans.size()) - 1);
  result_.final_belief = Entries(belief_);
  result_.candidates = problem_.candidates;
  return result_;
}

void Episode::Loop() {
  WorldObservation z;
  try {
    z = world_.Observe();
  } catch (const std::exception& e) {
    Stop(StopReason::kWorldError, Format("world error: cannot observe: {}", e.what()));
    return;
  }
  {
    std::vector<Seen> seen;
    std::vector<VertexObservation> estimated;
    x_ = Ingest(z, table_.start_state(), {}, &seen, &estimated);
    X_WE_ = z.X_WE.matrix().allFinite() ? z.X_WE : x_[action_];
  }
  track_.push_back(x_[action_]);
  p0_ = problem_.goal.origin ? *problem_.goal.origin : Eigen::Vector3d(x_[goal_].translation());
  result_.grasp_start_W = p0_;
  const double d_goal = problem_.goal.displacement;
  auto goal_reached = [&] {
    Stop(StopReason::kGoalReached,
         problem_.goal.kind == Goal::Kind::kDisplacement
             ? Format("goal reached: '{}' moved {} (goal {}) in {} actions", problem_.goal.vertex,
                      Metres(Displacement()), Metres(d_goal), result_.actions)
             : Format("goal reached: '{}' at its target in {} actions", problem_.goal.vertex, result_.actions));
  };

  if (GoalHolds()) {
    goal_reached();
  } else {
    MakePlan("start");
  }
  while (!stopped_) {
    if (GoalHolds()) {
      goal_reached();
      break;
    }
    // While probing the plan may have no nodes (an INFEASIBLE one): no node is followed.
    const v1::PolicyNode* node = probing_ ? nullptr : &Node(node_);
    if (!probing_ && (node->dead_end() || node->goal() || node->frontier() || node->action() < 0)) {
      std::string why;
      bool lock_probe = false;
      if (node->dead_end()) {
        // The branch's candidates are all stuck; the evidence may still
        // allow others (the branch was matched within the noise).
        bool others = false;
        for (std::size_t i = 0; i < belief_.size(); ++i) {
          others = others || (belief_[i] > 0.0 && !(i < static_cast<std::size_t>(node->belief_size()) &&
                                                      node->belief(static_cast<int>(i)) > 0.0));
        }
        if (!others && goal_margin_ > 0.0) {
          // The dead end may be the margin's (a drawer whose travel ends
          // between the goal and the goal plus the margin): plan for the
          // goal itself; a dead end there too is the verdict below.
          goal_margin_ = 0.0;
          replan_at_dead_end_ = true;
          why = "policy end: dead end predicted for the goal plus its margin; planning for the goal itself";
        } else if (!others) {
          const std::string what = "the object does not move under any candidate still consistent with what was seen";
          lock_probe = CannotOpen(what);
          if (!lock_probe) break;
        } else {
          why = Format("policy end: dead end predicted, but the evidence still allows {}", Names(belief_));
        }
      } else if (node->goal()) {
        why = Format("policy end: goal predicted, displacement seen {} of {}", Metres(Displacement()),
                     Metres(d_goal));
        if (problem_.goal.kind == Goal::Kind::kDisplacement) {
          // The world fell short of the prediction (a compliant hand lags its
          // set point): the next plans ask for that much more, so that they
          // do not again stop a hair short of the goal.
          const double predicted = (NodeState(node_)[goal_].translation() - p0_).norm();
          const double shortfall = std::max(0.0, predicted - Displacement());
          goal_margin_ = std::max(goal_margin_, std::min(problem_.actions.step,
                                                         shortfall + problem_.options.state_tolerance));
          why += Format(" (predicted {}; plans now ask for {} more)", Metres(predicted), Metres(goal_margin_));
        }
      } else {
        why = "policy end: frontier node (the plan's budget ran out there)";
      }
      if (!lock_probe && !MakePlan(why)) break;
      node = probing_ ? nullptr : &Node(node_);
      if (node != nullptr && node->goal()) {
        // Only possible when the goal is already met; GoalHolds said no.
        Stop(StopReason::kPlannerError, "planner error: a fresh plan starts at a goal the observation does not show");
        break;
      }
    }
    if (result_.actions >= options_.max_actions) {
      Stop(StopReason::kStepBudget,
           Format("step budget: {} actions without reaching the goal ('{}' moved {} of {})", result_.actions,
                  problem_.goal.vertex, Metres(Displacement()), Metres(d_goal)));
      break;
    }

    StepRecord record;
    record.index = static_cast<int>(result_.steps.size());
    record.plan = static_cast<int>(result_.plans.size()) - 1;
    record.node = node_;
    record.action = probing_ ? -1 : node->action();
    record.force = probing_ ? (lock_check_ ? lock_force_ : ProbeForce()) : VecOf(node->force());
    record.X_W_hand = X_WE_;
    record.X_W_hand.translation() = x_[action_].translation() + problem_.actions.step * record.force;
    reach::AlwaysReachable everywhere;
    reach::Reachability& reach = options_.reachability != nullptr ? *options_.reachability : everywhere;
    std::string why;
    if (!reach.Check(record.X_W_hand, &why)) {
      Stop(StopReason::kUnreachable,
           Format("unreachable: step {} commands the hand to {} in W, out of the arm's reach: {}", record.index,
                  Point(record.X_W_hand.translation()), why));
      break;
    }

    EeCommand command;
    command.seq = ++seq_;
    command.force = record.force;
    command.step = problem_.actions.step;
    try {
      z = world_.Execute(command);
    } catch (const std::exception& e) {
      Stop(StopReason::kWorldError, Format("world error: step {} could not be executed: {}", record.index, e.what()));
      break;
    }
    ++result_.actions;
    if (z.seq != command.seq) {
      Stop(StopReason::kWorldError,
           Format("world error: command {} answered with the observation of command {}", command.seq, z.seq));
      break;
    }

    const State x_prev = x_;
    std::vector<Seen> seen;
    State x_next = Ingest(z, x_prev, PredictedStates(node), &seen, &record.estimated);
    if (z.X_WE.matrix().allFinite()) X_WE_ = z.X_WE;
    for (const Seen& s : seen) record.observed.push_back({table_.vertices()[s.k].id, s.X_WV, true});

    // Match: the largest distance of a seen movable vertex from its predicted
    // position, per outcome; exactly one outcome may lie within tolerance.
    std::vector<std::pair<double, int>> distances;
    for (int i = 0; i < (probing_ ? 0 : node->outcomes_size()); ++i) {
      const v1::Outcome& o = node->outcomes(i);
      if (node_index_.count(o.node()) == 0) continue;
      const State predicted_x = NodeState(o.node());
      double d = 0.0;
      for (const Seen& s : seen) {
        if (!IsFixed(s.k)) d = std::max(d, (predicted_x[s.k].translation() - s.X_WV.translation()).norm());
      }
      distances.emplace_back(d, i);
    }
    std::sort(distances.begin(), distances.end());
    const bool within = !distances.empty() && distances[0].first <= options_.match_tolerance;
    const bool unique = distances.size() < 2 || distances[1].first > options_.match_tolerance;
    x_ = x_next;
    if (std::any_of(seen.begin(), seen.end(), [&](const Seen& s) { return s.k == action_; })) {
      track_.push_back(x_[action_]);
    }
    std::string unexplained;
    const Update update = UpdateBelief(x_prev, record.force, seen, &record, &unexplained);
    // No candidate explains what moved: fit the motion and replan with the fits.
    std::string fitted, failure;
    tried_.push_back(record.force);
    const bool probed = probing_;
    probing_ = false;
    std::string lock_match;  // the step's match text after a lock probe that fitted nothing
    if (probed && lock_check_ && update != Update::kStopped) {
      // A lock probe: fit whatever it moved, whether or not a candidate explains it.
      const double moved = (x_[action_].translation() - x_prev[action_].translation()).norm();
      lock_probed_.push_back(lock_axis_);
      const std::string why =
          update == Update::kUnexplained
              ? unexplained
              : Format("a probe along {} before 'cannot open' moved '{}' {}", lock_axis_,
                       table_.vertices()[action_].id, Distance(moved));
      if (Refit(record.index, why, &fitted, &failure)) {
        lock_check_ = false;
      } else if (moved > kStill && lock_repeats_ < kMaxLockRepeats) {
        // It moved, too little to fit yet: push on the same way.
        ++lock_repeats_;
        probing_ = true;
        lock_match = Format("lock probe along {} moved '{}' {}, not enough to fit ({}): again", lock_axis_,
                            table_.vertices()[action_].id, Distance(moved), failure);
      } else if (moved > kStill || !TrackStill()) {
        Stop(StopReason::kUnexplained,
             Format("a probe along {} before 'cannot open' moved '{}' and no fit explains it; {}", lock_axis_,
                    table_.vertices()[action_].id, failure));
      } else if (CannotOpen(lock_what_)) {
        lock_match = Format("lock probe along {} moved nothing; next along {}", lock_probed_.back(), lock_axis_);
      } else {
        lock_match = Format("lock probe along {} moved nothing: cannot open", lock_probed_.back());
      }
    } else if (update == Update::kUnexplained) {
      if (!Refit(record.index, unexplained, &fitted, &failure)) {
        if (still_ && probes_ < kMaxProbes) {
          // Nothing moved under a force every candidate said would move it:
          // push where no force has pushed yet, then fit what that moves.
          probing_ = true;
          ++probes_;
        } else {
          Stop(StopReason::kUnexplained, failure.empty() ? unexplained : Format("{}; {}", unexplained, failure));
        }
      }
    } else if (update == Update::kUpdated && probed) {
      // A probe: fit whatever it moved, whether or not a candidate explains it.
      if (!Refit(record.index, "a probe moved the action vertex", &fitted, &failure)) {
        if (still_ && probes_ < kMaxProbes) {
          probing_ = true;
          ++probes_;
        } else {
          Stop(StopReason::kUnexplained,
               Format("no candidate explains the motion and {} probes moved nothing to fit; {}", probes_, failure));
        }
      }
    } else if (update == Update::kUpdated) {
      std::string missed;
      // A failed fit here leaves the candidates as they are.
      if (TrackMissed(&missed)) Refit(record.index, missed, &fitted, &failure);
    }
    if (!lock_match.empty()) {
      record.match = lock_match;
    } else if (stopped_) {
      record.match = "not matched: the belief update stopped the episode";
    } else if (!fitted.empty()) {
      record.match = "fit: " + fitted;
      record.replanned = true;
      MakePlan(Format("fit: {}", result_.fits.back().why));
    } else if (probing_) {
      record.match = Format("probe next: {}; {}", unexplained.empty() ? "nothing moved" : unexplained, failure);
    } else if (within && unique) {
      const v1::Outcome& o = node->outcomes(distances[0].second);
      record.matched = true;
      record.match = Format("outcome -> node {} ({}), {}", o.node(), CandidateNames(o), Distance(distances[0].first));
      node_ = o.node();
    } else {
      if (distances.empty()) {
        record.match = "surprise: the policy predicted no outcome";
      } else if (!within) {
        const v1::Outcome& o = node->outcomes(distances[0].second);
        record.match = Format("surprise: nearest outcome {} away (node {}: {})", Distance(distances[0].first),
                              o.node(), CandidateNames(o));
      } else {
        record.match = Format("surprise: ambiguous, outcomes {} and {} away both within {}",
                              Distance(distances[0].first), Distance(distances[1].first),
                              Distance(options_.match_tolerance));
      }
      record.replanned = true;
      MakePlan("surprise");
    }
    record.grasp_W = x_[goal_].translation();
    record.belief = Entries(belief_);
    result_.steps.push_back(std::move(record));
  }
}

/// The joint of one mode in W: type, unit axis, a point on it, limits.
struct WorldJoint {
  JointType type = JointType::kRigid;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double lower = 0.0;
  double upper = 0.0;
};

WorldJoint InWorld(const Joint& j, const Eigen::Isometry3d& X_WF) {
  WorldJoint w;
  w.type = j.type;
  w.axis = (X_WF.linear() * j.axis).normalized();
  w.point = X_WF * j.point;
  w.lower = j.lower;
  w.upper = j.upper;
  return w;
}

bool SameJoint(const WorldJoint& a, const WorldJoint& b, const TruthTolerance& t) {
  if (a.type != b.type) return false;
  if (a.type == JointType::kRigid) return true;
  const double cosine = std::clamp(a.axis.dot(b.axis), -1.0, 1.0);
  const bool parallel = std::acos(cosine) <= t.axis_angle;
  const bool reversed = std::acos(-cosine) <= t.axis_angle;
  bool limits = false;
  if (parallel) limits = std::abs(a.lower - b.lower) <= t.limit && std::abs(a.upper - b.upper) <= t.limit;
  // The reversed axis with negated limits is the same joint.
  if (reversed) limits = limits || (std::abs(a.lower + b.upper) <= t.limit && std::abs(a.upper + b.lower) <= t.limit);
  if (!limits) return false;
  if (a.type == JointType::kRevolute && (b.point - a.point).cross(a.axis).norm() > t.point_distance) return false;
  return true;
}

bool SameModes(const Edge& a, const Edge& b, const std::vector<Vertex>& vertices, const TruthTolerance& t) {
  if (a.modes.size() != b.modes.size()) return false;
  auto pose_of = [&](const std::string& id) {
    for (const Vertex& v : vertices) {
      if (v.id == id) return v.pose;
    }
    return Eigen::Isometry3d(Eigen::Isometry3d::Identity());
  };
  for (std::size_t m = 0; m < a.modes.size(); ++m) {
    if (!SameJoint(InWorld(a.modes[m].joint, pose_of(a.from)), InWorld(b.modes[m].joint, pose_of(b.from)), t)) {
      return false;
    }
    const auto& wa = a.modes[m].when;
    const auto& wb = b.modes[m].when;
    if (wa.size() != wb.size()) return false;
    for (std::size_t c = 0; c < wa.size(); ++c) {
      if (wa[c].edge != wb[c].edge || std::abs(wa[c].lower - wb[c].lower) > t.limit ||
          std::abs(wa[c].upper - wb[c].upper) > t.limit) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace

const char* ToString(StopReason reason) {
  switch (reason) {
    case StopReason::kGoalReached: return "GOAL_REACHED";
    case StopReason::kCannotOpen: return "CANNOT_OPEN";
    case StopReason::kUnexplained: return "UNEXPLAINED";
    case StopReason::kPlannerUnavailable: return "PLANNER_UNAVAILABLE";
    case StopReason::kPlannerError: return "PLANNER_ERROR";
    case StopReason::kUnreachable: return "UNREACHABLE";
    case StopReason::kStepBudget: return "STEP_BUDGET";
    case StopReason::kWorldError: return "WORLD_ERROR";
  }
  return "UNKNOWN";
}

EpisodeResult RunEpisode(const Problem& problem, World& world, Planner& planner, const ExecutiveOptions& options) {
  ValidateOptions(options);
  ValidateProblem(problem);
  Episode episode(problem, world, planner, options);
  return episode.Run();
}

std::string TrueCandidate(const Mechanism& truth, const std::vector<Vertex>& vertices,
                          const std::vector<Mechanism>& candidates, const TruthTolerance& tolerance) {
  for (const Mechanism& c : candidates) {
    if (c.edges.size() != truth.edges.size()) continue;
    bool all = true;
    for (const Edge& e : truth.edges) {
      const auto it = std::find_if(c.edges.begin(), c.edges.end(), [&](const Edge& o) {
        return (o.from == e.from && o.to == e.to) || (o.from == e.to && o.to == e.from);
      });
      // An edge written the other way round has its joint in the other
      // vertex's frame; compare those only when written the same way.
      if (it == c.edges.end() || it->from != e.from || !SameModes(e, *it, vertices, tolerance)) {
        all = false;
        break;
      }
    }
    if (all) return c.name;
  }
  return "";
}

}  // namespace gkplan::executive
