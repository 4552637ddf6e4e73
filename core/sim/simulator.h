// SPDX-License-Identifier: Apache-2.0
// SIM(x, θ, a): the deterministic simulator of docs/design.md §4.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/gkgraph/gkgraph.h"
#include "core/problem.h"

namespace gkplan {

/// A simulator backend. Implementations are immutable after construction and
/// safe to call from several threads at once.
class Simulator {
 public:
  virtual ~Simulator() = default;
  /// The state after applying `force` (W frame, unit-force units) at vertex
  /// `vertex` of state `x` under mechanism `graph`, written to `*y` (its
  /// storage is reused: the planner calls this millions of times).
  virtual void StepInto(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force,
                        State* y) const = 0;
  /// StepInto that also records, per edge e of `graph`, the modes the motion
  /// used: bit m + 1 of `used_modes[e]` when e was in mode m at some sub-step
  /// (bit 0: no mode applied). A graph whose joints agree with `graph`'s on
  /// every mode used, and whose modes are chosen by the same conditions,
  /// moves x to the same state. Returns false (and records nothing) when the
  /// backend cannot say; the default cannot. `used_modes` has one entry per
  /// edge.
  virtual bool StepIntoTraced(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force,
                              State* y, std::uint64_t* used_modes) const {
    return false;
  }
  State Step(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force) const {
    State y;
    StepInto(graph, x, vertex, force, &y);
    return y;
  }
  /// Checks, once per problem, that this backend can simulate `graph`; `path`
  /// names it in the message (e.g. "candidates[2]"). The default accepts every
  /// valid graph.
  /// @throws InvalidArgument naming the path when the backend cannot.
  virtual void CheckGraph(const GkGraph& graph, const std::string& path) const {}
};

/// A well-formed request for a SIM backend that this binary was built or
/// started without (the handlers answer it with gRPC UNIMPLEMENTED).
class BackendUnavailable : public Unimplemented {
 public:
  using Unimplemented::Unimplemented;
};

/// What a backend factory gets from the problem.
struct SimulatorSettings {
  double step = 0.05;  ///< [m] travel per unit force (ActionSet.step)
};

using SimulatorFactory = std::function<std::unique_ptr<Simulator>(const SimulatorSettings&)>;

/// Registers (or replaces) the factory of `backend`. KINEMATIC is built in;
/// BULLET comes from gkplan_bullet (bullet::RegisterBulletBackend), which the
/// server and the CLI call from main(). Thread-safe.
void RegisterSimulatorBackend(SimBackend backend, SimulatorFactory factory);
/// True when MakeSimulator(backend, ...) would succeed.
bool HasSimulatorBackend(SimBackend backend);
/// A simulator of `backend` for `settings`.
/// @throws BackendUnavailable when no factory is registered for `backend`.
std::unique_ptr<Simulator> MakeSimulator(SimBackend backend, const SimulatorSettings& settings);
/// "KINEMATIC" or "BULLET", as the API spells them.
const char* SimBackendName(SimBackend backend);

/// Quasi-static kinematic backend: the joints of the chain from the fixed body
/// to the action vertex move so that the vertex travels `step` [m] times the
/// component of the force along the motion the joints allow, integrated in
/// sub-steps of at most `max_substep` [m], clamped at limits, modes
/// re-evaluated after every sub-step.
std::unique_ptr<Simulator> MakeKinematicSimulator(double step, double max_substep = 0.005);

/// What a vertex must achieve: |p − anchor| >= distance (a displacement goal,
/// anchor = start position) or |p − anchor| <= distance (a target position).
struct TravelGoal {
  bool displacement = true;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  double distance = 0.0;  ///< [m]
};

/// Which members' limits bound a joint group's coordinate range.
enum class GroupLimits {
  /// The range every member of the group allows: what SIM clamps to.
  kEveryMember,
  /// The representative's (members[0]'s) limits alone. That range contains
  /// kEveryMember's, so bounds computed over it are outer bounds of theirs;
  /// it costs one joint coordinate instead of one per member (a hinge between
  /// a door's and a frame's corners has eight), for heuristics of new states.
  kRepresentative,
};

/// CalcMinTravel's max_rate for one world axis of one joint type, kept so
/// that a later call with the same forces and the joint's axis bit for bit
/// the same (a joint hung on the fixed body never moves its axis) skips the
/// pass over the forces.
struct AxisRate {
  JointType type = JointType::kRigid;  ///< kRigid: holds nothing
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  ///< W, unit
  double rate = 0.0;
};

/// For a mechanism that carries `vertex` through a single joint group hung on
/// the fixed body (static tree), the shortest path [m] the vertex must travel
/// from state `x` to satisfy `goal` within the joint's range (+inf when no
/// reachable configuration does), and the most any one of `forces` can move it
/// per unit step: |f·n| (prismatic) or |f − (f·n)n| (revolute), maximised.
/// A vertex on the fixed body travels 0 if it already satisfies the goal, else
/// +inf. Returns false when the bound is unknown (state-dependent mechanism or
/// a chain of several joints). With `limits` = kRepresentative the joint's
/// range is only its representative's, which contains the exact one, so
/// `travel` is at most what kEveryMember gives (+inf only when that is too).
/// `known_rate`, when given, is used as max_rate if it holds this joint's type
/// and world axis bit for bit (it must come from a call with the same
/// `forces`), and gets the rate found otherwise.
/// A single hinge's vertex on its circle and the nearest configurations that
/// satisfy the goal on either side: the circle's centre, the vertex's offset
/// from it now, the world axis, and the angles about it [rad] of the nearest
/// goal configuration turning positively (≥ 0, +inf when none) and
/// negatively (≤ 0, −inf when none).
struct HingeArc {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d u = Eigen::Vector3d::Zero();  ///< vertex − centre [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double forward = std::numeric_limits<double>::infinity();
  double backward = -std::numeric_limits<double>::infinity();
};

bool CalcMinTravel(const GkGraph& graph, const State& x, int vertex, const TravelGoal& goal,
                   const std::vector<Eigen::Vector3d>& forces, double* travel, double* max_rate,
                   GroupLimits limits = GroupLimits::kEveryMember, AxisRate* known_rate = nullptr,
                   HingeArc* arc = nullptr);

/// A lower bound on the actions of the kinematic SIM (MakeKinematicSimulator:
/// the vertex moves by the force's component along the hinge's tangent, in
/// sub-steps of at most `max_substep` [m]) that carry a vertex along `arc`
/// less `slack` [m] to the goal, the fewer of its two ways round, with
/// `forces` of step `step` [m]: each way in windows of
/// `max_substep`, each crossed at no more than the best rate any force has
/// along the tangent over it and the window before (not the most any force
/// has in the hinge's plane, CalcMinTravel's rate, which a force of the
/// set reaches only where the tangent points its way). Real-valued; 0 when
/// no force moves the vertex forward somewhere on the arc (the other bounds
/// decide then).
double CalcHingeArcActions(const HingeArc& arc, const std::vector<Eigen::Vector3d>& forces, double step, double slack,
                           double max_substep);

/// Relaxation for reachability bounds of state-dependent mechanisms: per
/// edge, the index of its only non-rigid mode (0 when every mode is rigid).
/// An edge whose modes are that joint or rigid is the joint, locked at times,
/// so every configuration the mechanism reaches is one of the relaxed
/// mechanism's (joint coordinates within the joint's limits). Returns false
/// when some edge has two non-rigid modes.
bool RelaxedModes(const GkGraph& graph, std::vector<int>* modes);

/// Bounds [m] on |p − anchor| over every configuration of the chain of joint
/// groups that carries `vertex` from the fixed body in `tree` (built at `x`,
/// e.g. with RelaxedModes), each group anywhere in its limits. With
/// `resolution` = 0 the cheap bound |p − anchor| ± Σ (most each joint can
/// move the vertex); with `resolution` > 0 [m] the extremes over a grid of
/// the chain's coordinates, widened by the grid's Lipschitz error (at most
/// about `resolution` unless that would take more than `max_points` points,
/// divided by the chain's joints beyond the first: each point costs their
/// motions). When no grid fits (a chain too long for the points even at its
/// coarsest, or coordinates so far out that a bound overflows) the outer
/// bounds stand alone and the attained extremes are the current distance.
/// `attained_min` and `attained_max`, when given and `resolution` > 0, get the
/// extremes over the grid's points themselves: distances some configuration
/// has (inner bounds, where dmin and dmax are outer ones). `limits` =
/// kRepresentative widens each group's range to its representative's: the
/// bounds stay outer bounds, only looser (the grid's inner ones then need not
/// be attained).
void CalcChainReach(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex,
                    const Eigen::Vector3d& anchor, double resolution, std::size_t max_points, double* dmin,
                    double* dmax, double* attained_min = nullptr, double* attained_max = nullptr,
                    GroupLimits limits = GroupLimits::kEveryMember);

/// A lower bound on the actions that take `vertex` from state `x` to
/// satisfy `goal` along the chain of joint groups that carries it in `tree`
/// (as CalcChainReach: built at `x`, each group anywhere in its limits), when
/// one action moves the vertex at most `reach` [m] and leaves it at most
/// `drift` [m] off the configurations of the chain through x (a search's
/// successor is its tolerance cell's representative, not SIM's own outcome):
/// the least over the configurations that satisfy the goal within the drift
/// of max(⌈|p(q) − p(x)| / (reach + drift)⌉, ⌈shortfall / drift⌉), on a grid of
/// about `resolution` [m] (at most `max_points` points) widened by its
/// Lipschitz error. The straight-line distance to the goal counts the
/// displacement still missing; this counts the way to a configuration that has
/// it (an arc of the door, not its chord from the anchor). 0 when no grid fits
/// or no grid point is within reach of the goal (CalcChainReach decides
/// reachability), and for `reach` or `drift` not positive.
int CalcChainGoalActions(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex,
                         const TravelGoal& goal, double reach, double slack, double resolution,
                         std::size_t max_points, GroupLimits limits = GroupLimits::kEveryMember);

/// The root joint's way to the goal for a chain of one or two joint groups
/// (a door on its hinge, a lever on the door) under the kinematic SIM, with
/// what the mechanism's conditions allow (a latch holds the door until the
/// lever has turned). BuildChainArcBound tabulates it once, over a grid of
/// the chain's coordinates built at the start; CalcChainArcTime bounds, at a
/// state, the time [force × m; an action is `step` of it] that
///  - the root needs to turn (or slide) to the nearest coordinate at which
///    some configuration satisfies the goal: per window of its coordinate, at
///    the most any force moves it there (alone, or with the leaf, each
///    possibly stopped at a limit), over the configurations whose
///    conditions let it move;
///  - before that, while the conditions hold the root, the leaf needs to
///    reach a coordinate at which they let it go (the lever's turn), at the
///    most any force moves the leaf alone;
///  - after it, where the goal's configurations all hold the root, the leaf
///    needs to turn from where the root was let go into one of them, at the
///    most any force moves the leaf alone.
/// Rates are taken at the grid's points, widened by as much as they change to
/// the neighbouring points and over the window before (a sub-step's motion).
struct ChainArcBound {
  bool valid = false;
  int m = 0;  ///< joint groups: 1 (the root alone) or 2 (leaf, root)
  struct Axis {
    JointType type = JointType::kRevolute;
    int sign = 1;
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    double lo = 0.0;     ///< the grid's first coordinate, relative to the start
    double delta = 0.0;  ///< its spacing
    int lines = 1;
  };
  Axis root, leaf;
  /// The root's coordinate is read from the position of `root_vertex` (the
  /// vertex of its child body farthest from its axis): positions are what
  /// two states of one tolerance cell share most closely.
  int root_vertex = -1;
  Eigen::Vector3d root_vertex_start = Eigen::Vector3d::Zero();
  /// The leaf's from its representative edge's joint coordinate, as the
  /// conditions read it: group = sign × (coordinate − start).
  int leaf_edge = -1;
  double leaf_edge_sign = 1.0;
  double leaf_edge_start = 0.0;
  /// Per root line: the nearest root line at or above (below) it some of whose
  /// configurations may satisfy the goal, or -1.
  std::vector<int> goal_above, goal_below;
  /// Per root window (between lines k and k + 1): the most the root moves
  /// per unit of time forward and backward (+inf: nothing known), and the
  /// time from line 0 to line k forward and backward.
  std::vector<double> forward_rate, backward_rate, forward_prefix, backward_prefix;
  /// Per root line × leaf line: may the root move there (the conditions
  /// let it, at the point or a neighbour)? And per root line × leaf window
  /// the leaf's own rates, forward and backward.
  std::vector<char> released;
  std::vector<double> leaf_forward, leaf_backward;
  /// Per root line: the least time the leaf needs after the root's last
  /// move at some goal line at or above (below) it, 0 where a goal
  /// configuration there lets the root move (the door can arrive in it).
  /// Where every goal configuration of a line holds the root (the lever
  /// turned back past the latch), the leaf can reach one only once the root
  /// has stopped.
  std::vector<double> after_above, after_below;
  double root_slack = 0.0,
         leaf_slack = 0.0;  ///< [rad or m] of the states' tolerance
};

/// ChainArcBound for `vertex` (the vertex the forces move) in the relaxed
/// tree `tree` of `graph`, built at `x` (the start), towards `goal`, with
/// `forces` of step `step` and sub-steps of at most `max_substep` [m], on a
/// grid of about `resolution` [m] of the vertex's motion (at most
/// `max_points` points); `tolerance` [m] and `angle_tolerance` [rad] the
/// states' position and orientation tolerances (joint coordinates read from
/// two states of one cell differ by up to about twice them).
/// False (`out->valid` false) for a chain of more than two groups, a grid
/// that does not fit, a root whose child body holds no vertex, or
/// configurations where the two joints' motions are nearly parallel.
bool BuildChainArcBound(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex, const TravelGoal& goal,
                        const std::vector<Eigen::Vector3d>& forces, double step, double max_substep, double resolution,
                        std::size_t max_points, double tolerance, double angle_tolerance, ChainArcBound* out);

/// The least time [force × m] ChainArcBound counts from state `x` (0 when
/// the bound is not valid, or the goal may be reached without the root
/// moving, or the state lies outside the grid).
double CalcChainArcTime(const GkGraph& graph, const ChainArcBound& bound, const State& x);

}  // namespace gkplan
