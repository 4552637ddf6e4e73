// SPDX-License-Identifier: Apache-2.0
// Algorithm 3 of the paper (sense-plan-act with belief update and replanning,
// docs/design.md §6 and §9) as a library with no transport: the bridge node,
// `gkplan episode`, the tests and the studies all run this loop. See
// docs/executive.md for the loop, the matching rule and the stop reasons.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/problem.h"
#include "robot_bridge/executive/planner.h"
#include "robot_bridge/executive/world.h"
#include "robot_bridge/reach/reachability.h"

namespace gkplan::executive {

struct ExecutiveOptions {
  /// An observation matches a predicted outcome when every seen vertex lies
  /// within this distance [m] of its predicted position; it must match
  /// exactly one outcome of the node, else it is a surprise.
  double match_tolerance = 0.015;
  /// Σ_motion of the belief update (UpdateBeliefRequest): position [m] and
  /// orientation [rad] standard deviations.
  double position_sigma = 0.01;
  double orientation_sigma = 0.05;
  /// No candidate explains an observation when the most likely one's error,
  /// scaled by the sigmas, exceeds this RMS per seen movable vertex (or when
  /// UpdateBelief says explained = false).
  double explain_sigmas = 3.0;
  /// Posterior probabilities below this are set to 0 (the rest renormalised),
  /// so that the planner stops branching on candidates the evidence ruled out.
  double prune_below = 1e-4;
  /// Commands sent before the episode stops with kStepBudget.
  int max_actions = 60;
  /// Asked about every commanded hand pose (the grasp vertex's frame in W,
  /// see docs/executive.md) before it is sent; nullptr = everything
  /// reachable. Not const: a model may keep state between calls (the arm's
  /// IK seeds the next query with the last answer). Must outlive Run; one
  /// episode at a time.
  reach::Reachability* reachability = nullptr;
  /// When no candidate explains what moved (the observation is unexplained,
  /// see explain_sigmas, or every candidate's path misses the track, see
  /// track_tolerance), fit articulation models to the track of the action
  /// vertex (core/fit), add them as candidates and replan (docs/executive.md,
  /// "Fitting what moved"). false: stop with kUnexplained as before.
  bool fit_models = true;
  /// [m] A candidate with one joint between the fixed body and the action
  /// vertex explains the track while every track position lies within this
  /// of the path (circle or line) its joint gives the action vertex's start.
  double track_tolerance = 0.02;
  /// Fits one episode may make.
  int max_fits = 3;
  /// [m] and [rad] The travel a fitted joint is allowed beyond what was
  /// observed: its limits are the observed range widened to at least these
  /// (the plausible travel of a drawer and of a door).
  double fit_prismatic_travel = 0.5;
  double fit_revolute_travel = 1.75;
  /// [m] Added to a displacement goal in every plan request from the first
  /// one on, so that a world that lags the prediction by a few millimetres
  /// (a compliant hand) still reaches the goal at the policy's goal node
  /// (docs/executive.md, "Falling short of a predicted goal"). The goal the
  /// episode stops on is the problem's own. When the margin makes the goal
  /// unreachable (INFEASIBLE, or a dead end at the start), the executive
  /// plans for the goal itself. 0 = none until a first shortfall. The
  /// default is the efficiency study's choice (docs/study.md, "The goal
  /// margin from the first plan").
  double initial_goal_margin = 0.004;
  /// Prefix of the plan requests' ids: "<prefix>-plan-<k>" for plan k.
  std::string request_id = "episode";
};

enum class StopReason {
  kGoalReached,         ///< success
  kCannotOpen,          ///< every candidate left is locked, or the plan is infeasible
  kUnexplained,         ///< no candidate explains what was seen
  kPlannerUnavailable,  ///< UNAVAILABLE / DEADLINE_EXCEEDED after the retries
  kPlannerError,        ///< the planner rejected a request or failed otherwise
  kUnreachable,         ///< the next commanded hand pose is out of the arm's reach
  kStepBudget,          ///< max_actions commands sent without reaching the goal
  kWorldError,          ///< the world could not observe or execute
};

/// "GOAL_REACHED", "CANNOT_OPEN", ...
const char* ToString(StopReason reason);

/// A candidate name and its probability, in the problem's candidate order.
using BeliefEntries = std::vector<std::pair<std::string, double>>;

/// One call to Plan.
struct PlanRecord {
  int step = 0;     ///< the step index it was made before (0 = the first plan)
  std::string why;  ///< "start", "surprise", "policy end: ..." 
  std::string status;  ///< OPTIMAL, BUDGET_EXHAUSTED, INFEASIBLE
  double planning_ms = 0.0;
  std::uint64_t expansions = 0;
  std::uint64_t sim_calls = 0;
  std::uint32_t solution_size = 0;
  double expected_cost = 0.0;
  std::string believed;  ///< the most likely candidate of the request's belief
  BeliefEntries belief;  ///< the request's belief
};

/// One command and what followed.
struct StepRecord {
  int index = 0;
  int plan = 0;                ///< index into EpisodeResult::plans of the policy followed
  std::uint32_t node = 0;      ///< the policy node whose action was executed
  int action = -1;             ///< index into the plan's action set
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< W [unit force]
  Eigen::Isometry3d X_W_hand = Eigen::Isometry3d::Identity();  ///< the commanded hand pose
  std::vector<VertexObservation> observed;  ///< the vertices seen after the command
  /// Movable vertices not seen, with their estimated poses (visible = false;
  /// see docs/executive.md, "Occlusion").
  std::vector<VertexObservation> estimated;
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();  ///< the goal vertex after the step [m]
  bool matched = false;
  bool replanned = false;
  /// "outcome -> node 5 (slide), 4.1 mm" or "surprise: nearest outcome 3.2 cm away".
  std::string match;
  /// The vertices the step's belief update used: the movable ones seen
  /// (hidden and fixed vertices never count).
  std::vector<std::string> update_vertices;
  /// The posterior after the step (Eq. 4 over every observation so far); the
  /// next plan, if any, starts from it.
  BeliefEntries belief;
};

/// A fitted model's score (core/fit).
struct FitScore {
  std::string model;  ///< RIGID, PRISMATIC, REVOLUTE
  bool fitted = false;
  double log_likelihood = 0.0;
  double bic = 0.0;
  double noise = 0.0;  ///< [m]
};

/// One fit of the mechanism from the observed motion (docs/executive.md).
struct FitRecord {
  int step = 0;        ///< the step after which it happened
  std::string why;     ///< what triggered it
  std::string model;   ///< the BIC choice
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  ///< W, unit
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< W [m]
  double lower = 0.0;  ///< observed joint coordinate range [m or rad], 0 at the start
  double upper = 0.0;
  double inliers = 0.0;
  int rows = 0;
  std::vector<FitScore> models;
  BeliefEntries added;                ///< the candidates added and their priors
  std::vector<std::string> replaced;  ///< the candidates set to 0
};

struct EpisodeResult {
  bool success = false;
  StopReason stop = StopReason::kGoalReached;
  std::string reason;  ///< human-readable, names what stopped the episode
  int actions = 0;
  int replans = 0;     ///< plans after the first
  std::vector<PlanRecord> plans;
  std::vector<StepRecord> steps;
  BeliefEntries final_belief;
  /// The candidate that matches the world's true mechanism (TrueCandidate),
  /// filled by callers that know it; empty when none does or unknown.
  std::string true_candidate;
  Eigen::Vector3d grasp_start_W = Eigen::Vector3d::Zero();  ///< the goal vertex at the start [m]
  /// Mechanisms fitted from the observed motion and added as candidates;
  /// their names are in the beliefs after the fit.
  std::vector<FitRecord> fits;
  /// The candidates planned with at the end: the problem's, then the fitted
  /// ones (the beliefs' order).
  std::vector<Mechanism> candidates;
};

/// Runs one episode: observe, plan from the observed state with
/// `problem.candidates` and `problem.belief`, execute the policy node by node;
/// after each command update the belief (Eq. 4) and follow the branch the
/// observation matches, or replan from the observed state on a surprise,
/// until the goal holds on the observed state or a stop reason applies.
/// `problem` supplies the candidates, prior, goal, actions, cost and planner
/// options; its vertices are the poses the candidates were built from (fixed
/// vertices keep them for the whole episode).
/// @throws InvalidArgument for an invalid problem or options (field path named).
EpisodeResult RunEpisode(const Problem& problem, World& world, Planner& planner,
                         const ExecutiveOptions& options = {});

struct TruthTolerance {
  double axis_angle = 5.0 * 3.14159265358979323846 / 180.0;  ///< [rad]
  double point_distance = 0.02;  ///< [m] between revolute axis lines
  double limit = 0.1;            ///< [m or rad] on each joint limit and condition bound
};

/// The name of the candidate whose joints match `truth` (in the same vertex
/// set `vertices`): an edge between the same two vertices for every edge, each
/// with the same number of modes, the same joint types, world axes within
/// `tolerance.axis_angle` (an axis and its reverse with negated limits are the
/// same joint), revolute lines within `tolerance.point_distance`, limits and
/// conditions within `tolerance.limit`. The first such candidate; empty when
/// none matches.
std::string TrueCandidate(const Mechanism& truth, const std::vector<Vertex>& vertices,
                          const std::vector<Mechanism>& candidates, const TruthTolerance& tolerance = {});

}  // namespace gkplan::executive
