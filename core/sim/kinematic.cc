// SPDX-License-Identifier: Apache-2.0
// The quasi-static kinematic simulator (docs/design.md §4).
//
// Within one sub-step the joints q of the chain from the world body to the
// action vertex v move by dq = (JᵀJ)⁺ Jᵀ f · h, with J = ∂p_v/∂q and h the
// sub-step's share of `step`. Then J dq is the projection of f onto the motion
// the joints allow, scaled by h: a unit force along a drawer's axis moves it
// one step, a force across it not at all (paper Fig. 2).
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "core/sim/simulator.h"
#include "core/util/rotation.h"

namespace gkplan {
namespace {

// The chain Jacobian's and its solves' fixed capacity [joints]. BeliefMdp
// refuses a problem whose action vertex can hang on a longer chain;
// BuildChain still leaves one unmoved (a direct SIM call).
constexpr int kMaxChain = kMaxChainJoints;

using ChainMatrix = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxChain>;
using ChainVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxChain, 1>;
using ChainSquare = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxChain, kMaxChain>;

struct ChainJoint {
  int group = -1;
  Eigen::Vector3d axis;   // W
  Eigen::Vector3d point;  // W, revolute
  double lo = 0.0;        // allowed dq of the group coordinate, from all members' limits
  double hi = 0.0;
};

// World motion of a joint group by dq: the child side moves by this transform.
Eigen::Isometry3d GroupMotion(const JointGroup& group, const ChainJoint& joint, double dq) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double signed_dq = group.sign * dq;
  if (group.type == JointType::kPrismatic) {
    T.translation() = signed_dq * joint.axis;
  } else {
    T.linear() = RotationAbout(joint.axis, signed_dq);
    T.translation() = joint.point - T.linear() * joint.point;
  }
  return T;
}

// dq = (JᵀJ)⁻¹ g for a two-joint chain whose JᵀJ is well conditioned (the
// pseudo-inverse is then the inverse); false otherwise.
bool TrySolve2(const ChainMatrix& J, const ChainVector& g, ChainVector* dq) {
  const double a = J.col(0).squaredNorm();
  const double b = J.col(0).dot(J.col(1));
  const double c = J.col(1).squaredNorm();
  // A joint blocked at its limit has a zero column: the other takes it all.
  if (a == 0.0 || c == 0.0) {
    (*dq)(0) = a > 1e-18 ? g(0) / a : 0.0;
    (*dq)(1) = c > 1e-18 ? g(1) / c : 0.0;
    return true;
  }
  const double det = a * c - b * b;
  if (!(det > 1e-9 * a * c) || a * c <= 1e-30) return false;
  (*dq)(0) = (c * g(0) - b * g(1)) / det;
  (*dq)(1) = (a * g(1) - b * g(0)) / det;
  return true;
}

// The group coordinate change allowed by every member's limits in state x:
// lo <= q + sigma dq <= hi for each member, sigma = ±1 (with kRepresentative,
// for members[0] alone).
void GroupRange(const GkGraph& graph, const JointGroup& group, const State& x, GroupLimits limits, double* lo,
                double* hi) {
  *lo = -std::numeric_limits<double>::infinity();
  *hi = std::numeric_limits<double>::infinity();
  const std::size_t members = limits == GroupLimits::kRepresentative ? 1 : group.members.size();
  for (std::size_t i = 0; i < members; ++i) {
    const JointMember& m = group.members[i];
    const Joint& mj = graph.JointOf(m.edge, m.mode);
    const double q = graph.JointCoordinate(m.edge, mj, x);
    const double a = (mj.lower - q) * m.sigma;
    const double b = (mj.upper - q) * m.sigma;
    *lo = std::max(*lo, std::min(a, b));
    *hi = std::min(*hi, std::max(a, b));
  }
}

ChainJoint MakeChainJoint(const GkGraph& graph, const BodyTree& tree, int g, const State& x,
                          GroupLimits limits = GroupLimits::kEveryMember) {
  const JointGroup& group = tree.groups[g];
  const JointMember& rep = group.members[0];
  const Joint& joint = graph.JointOf(rep.edge, rep.mode);
  const Eigen::Isometry3d& X_wi = x[graph.edges()[rep.edge].from];
  ChainJoint cj;
  cj.group = g;
  cj.axis = X_wi.linear() * joint.axis;
  cj.point = X_wi * joint.point;
  GroupRange(graph, group, x, limits, &cj.lo, &cj.hi);
  return cj;
}

// The chain of joint groups from the world body to `vertex` in `tree`, leaf first.
void BuildChain(const GkGraph& graph, const BodyTree& tree, int vertex, const State& x,
                std::vector<ChainJoint>* chain) {
  chain->clear();
  for (int body = tree.body_of_vertex[vertex]; tree.parent_group[body] >= 0;) {
    const int g = tree.parent_group[body];
    chain->push_back(MakeChainJoint(graph, tree, g, x));
    body = tree.groups[g].parent_body;
  }
  // The chain's Jacobian and its solves live in fixed buffers of kMaxChain
  // columns: a longer chain (no articulated object has one; a fuzzed or
  // hand-made request can) is not moved, as a state whose bodies form no tree.
  if (chain->size() > static_cast<std::size_t>(kMaxChain)) chain->clear();
}

// Bit-identical states (the inputs of a SIM call).
bool SameBits(const State& a, const State& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Eigen::Isometry3d)) == 0;
}

class KinematicSimulator final : public Simulator {
 public:
  KinematicSimulator(double step, double max_substep) : step_(step), max_substep_(max_substep) {}

  void StepInto(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force,
                State* out) const override {
    Step(graph, x, vertex, force, out, nullptr);
  }

  bool StepIntoTraced(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force, State* out,
                      std::uint64_t* used_modes) const override {
    for (const CompiledEdge& edge : graph.edges()) {
      if (edge.modes.size() > 62) return false;
    }
    std::fill(used_modes, used_modes + graph.edges().size(), std::uint64_t{0});
    Step(graph, x, vertex, force, out, used_modes);
    return true;
  }

 private:
  // With `used_modes`, ORs in bit mode + 1 per edge for every sub-step's modes.
  //
  // Between two changes of the body tree (a segment) the chain's joints are
  // tracked in joint space: the action vertex, the joints' world axes and the
  // coordinates of the edges that conditions read move with each sub-step's
  // dq, and every other vertex is placed once at the segment's end from the
  // summed dq (forward kinematics: a sub-step's motion about a joint whose
  // axis its parents moved is that joint's motion about its first axis
  // carried by the parents, so the motions compose into one per joint).
  void Step(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force, State* out,
            std::uint64_t* used_modes) const {
    State& y = *out;
    y = x;
    const double magnitude = force.norm();
    if (magnitude == 0.0) return;
    const int substeps = std::max(1, static_cast<int>(std::ceil(step_ * magnitude / max_substep_ - 1e-9)));
    const double h = step_ / substeps;

    const BodyTree* fixed_tree = graph.static_tree();
    if (used_modes != nullptr && fixed_tree != nullptr) {
      // A static tree is every edge in its only mode.
      std::fill(used_modes, used_modes + graph.edges().size(), std::uint64_t{2});
    }
    // Per-thread scratch: Step runs millions of times per plan and is called
    // from several solver threads at once; once it has grown a SIM call
    // allocates nothing.
    thread_local BodyTreeResult dynamic;
    thread_local std::vector<int> modes;
    thread_local std::vector<int> tree_modes;
    thread_local std::vector<ChainJoint> chain;
    thread_local std::vector<char> blocked;
    thread_local Segment segment;
    // The first sub-step (the chain at x, and for a state-dependent mechanism
    // its modes, tree and segment) is the same for every action from x: the
    // planner simulates all of a state's actions under each candidate, so it
    // is kept per graph for the next call with the same vertex and
    // bit-identical x. Direct-mapped by GkGraph::uid: a problem's graphs
    // have consecutive uids.
    struct FirstStep {
      std::uint64_t graph = 0;  // GkGraph::uid; 0 = empty
      int vertex = -1;
      State x;
      std::vector<int> modes;
      BodyTreeResult tree;
      std::vector<ChainJoint> chain;
      Segment segment;
    };
    thread_local std::array<FirstStep, 16> first_steps;
    chain.clear();
    segment.tree = nullptr;
    const BodyTree* built = nullptr;  // the state-dependent tree in use

    for (int s = 0; s < substeps; ++s) {
      const BodyTree* tree = fixed_tree;
      // The tree (and the chain, whose ranges and axes are tracked as the
      // joints move) carries over from the last sub-step unless a mode changed.
      bool same_tree = fixed_tree != nullptr && s > 0;
      bool chain_ready = false;  // the first sub-step's chain and segment came with its tree
      if (s == 0) {
        FirstStep& first = first_steps[graph.uid() % first_steps.size()];
        if (first.graph != graph.uid() || first.vertex != vertex || !SameBits(first.x, x)) {
          first.graph = 0;  // until the entry below is complete
          first.chain.clear();
          first.segment.tree = nullptr;
          const BodyTree* first_tree = fixed_tree;
          if (fixed_tree == nullptr) {
            graph.ActiveModesInto(y, &first.modes);
            graph.BuildBodyTreeInto(y, first.modes, &first.tree);
            first_tree = first.tree.error == TreeError::kNone ? &first.tree.tree : nullptr;
          }
          if (first_tree != nullptr) {
            BuildChain(graph, *first_tree, vertex, y, &first.chain);
            // A single joint of a static tree takes its own path.
            if (fixed_tree == nullptr || first.chain.size() > 1) {
              StartSegment(graph, *first_tree, first.chain, vertex, y, &first.segment);
            }
          }
          first.x = x;
          first.vertex = vertex;
          first.graph = graph.uid();
        }
        if (fixed_tree == nullptr) {
          const std::vector<int>& first_modes = first.modes;
          if (used_modes != nullptr) {
            for (std::size_t e = 0; e < first_modes.size(); ++e) {
              used_modes[e] |= std::uint64_t{1} << (first_modes[e] + 1);
            }
          }
          // A state whose bodies do not form a tree cannot be moved
          // consistently: it stays where it is.
          if (first.tree.error != TreeError::kNone) break;
          tree_modes = first_modes;
          built = tree = &first.tree.tree;
        }
        if (first.chain.empty()) break;
        if (fixed_tree != nullptr && first.chain.size() == 1) {
          SingleJointStep(*tree, first.chain[0], vertex, force, h, substeps, out);
          break;
        }
        chain = first.chain;
        segment = first.segment;
        chain_ready = true;
      } else if (tree == nullptr) {
        if (segment.exact_conditions) {
          // A condition reads an edge whose coordinate is not tracked: measure it.
          PlaceSegment(chain, &segment, &y);
          graph.ActiveModesInto(y, &modes);
        } else {
          graph.ActiveModesFromCoordinatesInto(segment.coordinate.data(), &modes);
        }
        if (used_modes != nullptr) {
          for (std::size_t e = 0; e < modes.size(); ++e) used_modes[e] |= std::uint64_t{1} << (modes[e] + 1);
        }
        // While every edge keeps its mode the bodies move rigidly along the
        // tree's own joints: parallel edges stay parallel (a rotation about
        // the group axis keeps every member's angle to it and its axis line's
        // distance from it), so rebuilding would give the same tree.
        same_tree = modes == tree_modes;
        if (!same_tree) {
          PlaceSegment(chain, &segment, &y);
          graph.BuildBodyTreeInto(y, modes, &dynamic);
          tree_modes = modes;
          if (dynamic.error != TreeError::kNone) {
            segment.tree = nullptr;  // placed above
            break;
          }
          built = &dynamic.tree;
        }
        tree = built;
      }

      if (!chain_ready && !same_tree) {
        BuildChain(graph, *tree, vertex, y, &chain);
        StartSegment(graph, *tree, chain, vertex, y, &segment);
      }
      if (chain.empty()) break;

      const int m = static_cast<int>(chain.size());
      const Eigen::Vector3d& p = segment.p;
      ChainMatrix J(3, m);
      for (int k = 0; k < m; ++k) {
        const JointGroup& group = tree->groups[chain[k].group];
        const Eigen::Vector3d col = group.type == JointType::kPrismatic
                                        ? chain[k].axis
                                        : Eigen::Vector3d(chain[k].axis.cross(p - chain[k].point));
        J.col(k) = group.sign * col;
      }

      // Joints at a limit that the force pushes further drop out; the rest take
      // up the motion. At most m rounds.
      blocked.assign(chain.size(), 0);
      ChainVector dq = ChainVector::Zero(m);
      for (int round = 0; round < m; ++round) {
        ChainMatrix Ja = J;
        for (int k = 0; k < m; ++k) {
          if (blocked[k]) Ja.col(k).setZero();
        }
        const ChainVector g = Ja.transpose() * force * h;
        if (m == 1) {
          const double jj = Ja.col(0).squaredNorm();
          dq(0) = jj > 1e-18 ? g(0) / jj : 0.0;
        } else if (m == 2 && TrySolve2(Ja, g, &dq)) {
        } else {
          const ChainSquare JtJ = Ja.transpose() * Ja;
          dq = JtJ.completeOrthogonalDecomposition().solve(g);
        }
        bool newly_blocked = false;
        for (int k = 0; k < m; ++k) {
          if (blocked[k]) {
            dq(k) = 0.0;
            continue;
          }
          if ((dq(k) > 0.0 && chain[k].hi <= 1e-12) || (dq(k) < 0.0 && chain[k].lo >= -1e-12)) {
            blocked[k] = 1;
            newly_blocked = true;
          }
        }
        if (!newly_blocked) break;
      }

      bool moved = false;
      // Leaf-most joint first: its axis is still where its parent left it.
      for (int k = 0; k < m; ++k) {
        const double d = std::clamp(dq(k), std::min(0.0, chain[k].lo), std::max(0.0, chain[k].hi));
        if (d == 0.0) continue;
        moved = true;
        chain[k].lo -= d;
        chain[k].hi -= d;
        segment.moved[static_cast<std::size_t>(k)] += d;
        const JointGroup& group = tree->groups[chain[k].group];
        const Eigen::Isometry3d T = GroupMotion(group, chain[k], d);
        // The joints leafward of k hang on bodies that k moves.
        segment.p = T * segment.p;
        for (int j = 0; j < k; ++j) {
          chain[j].axis = T.linear() * chain[j].axis;
          chain[j].point = T * chain[j].point;
        }
        for (const int e : graph.condition_edges()) {
          if (segment.role[e] != k) continue;
          double& q = segment.coordinate[e];
          q += d;
          // JointCoordinate's range for a revolute joint: (-π, π].
          if (group.type == JointType::kRevolute) {
            constexpr double kPi = 3.14159265358979323846;
            if (q > kPi) q -= 2.0 * kPi;
            if (q <= -kPi) q += 2.0 * kPi;
          }
        }
      }
      if (!moved) break;
    }
    PlaceSegment(chain, &segment, &y);
  }

  // What a segment tracks; see Step.
  struct Segment {
    const BodyTree* tree = nullptr;  // null: nothing to place
    std::vector<ChainJoint> start;   // the chain at the segment's start
    std::vector<double> moved;       // per chain joint: the dq summed since then
    std::vector<int> band;           // per vertex: the leaf-most chain joint that carries it, or -1
    Eigen::Vector3d p = Eigen::Vector3d::Zero();  // the action vertex, moved
    std::vector<double> coordinate;  // per edge read by a condition: its joint coordinate [m or rad]
    std::vector<int> role;           // per such edge: the chain joint whose dq it takes, -1 constant
    bool exact_conditions = false;   // some such edge moves otherwise: measure it from the poses
  };

  // A segment starting at y with `chain` (built at y in `tree`).
  static void StartSegment(const GkGraph& graph, const BodyTree& tree, const std::vector<ChainJoint>& chain,
                           int vertex, const State& y, Segment* seg) {
    seg->tree = &tree;
    seg->start = chain;
    seg->moved.assign(chain.size(), 0.0);
    seg->band.assign(y.size(), -1);
    for (std::size_t j = chain.size(); j-- > 0;) {
      for (const int v : tree.subtree_vertices[chain[j].group]) seg->band[v] = static_cast<int>(j);
    }
    seg->p = y[vertex].translation();
    seg->exact_conditions = false;
    const std::vector<int>& reads = graph.condition_edges();
    if (reads.empty()) return;
    seg->coordinate.resize(graph.edges().size());
    seg->role.assign(graph.edges().size(), -2);  // -2: no condition reads it
    for (const int e : reads) {
      seg->coordinate[e] = graph.JointCoordinate(e, y);
      seg->role[e] = -1;  // an edge no chain joint moves keeps its coordinate
    }
    for (std::size_t k = 0; k < chain.size(); ++k) {
      const JointGroup& group = tree.groups[chain[k].group];
      for (std::size_t i = 0; i < group.members.size(); ++i) {
        const JointMember& member = group.members[i];
        if (seg->role[member.edge] == -2) continue;
        // The representative moves by exactly dq along its own joint, which
        // must be the one its coordinate is measured along (the first
        // non-rigid mode's); another member's axis agrees only within the
        // grouping tolerance.
        const auto& edge_modes = graph.edges()[member.edge].modes;
        int measured = -1;
        for (std::size_t md = 0; md < edge_modes.size() && measured < 0; ++md) {
          if (edge_modes[md].joint.type != JointType::kRigid) measured = static_cast<int>(md);
        }
        if (i == 0 && member.mode == measured) {
          seg->role[member.edge] = static_cast<int>(k);
        } else {
          seg->exact_conditions = true;
        }
      }
    }
  }

  // Places every vertex the segment's joints carry and starts the next
  // segment from there (the chain's tracked axes and ranges carry over).
  static void PlaceSegment(const std::vector<ChainJoint>& chain, Segment* seg, State* y) {
    if (seg->tree == nullptr) return;
    const std::size_t m = seg->start.size();
    bool any = false;
    for (std::size_t k = 0; k < m; ++k) any = any || seg->moved[k] != 0.0;
    if (!any) return;
    // carry[j] = T_{m-1} ... T_j: what moves a vertex whose leaf-most joint is j.
    std::array<Eigen::Isometry3d, kMaxChain> carry_fixed;
    thread_local std::vector<Eigen::Isometry3d> carry_heap;
    Eigen::Isometry3d* carry = carry_fixed.data();
    if (m > carry_fixed.size()) {
      carry_heap.resize(m);
      carry = carry_heap.data();
    }
    Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
    for (std::size_t k = m; k-- > 0;) {
      if (seg->moved[k] != 0.0) {
        P = P * GroupMotion(seg->tree->groups[seg->start[k].group], seg->start[k], seg->moved[k]);
      }
      carry[k] = P;
    }
    for (std::size_t v = 0; v < y->size(); ++v) {
      const int j = seg->band[v];
      if (j >= 0) (*y)[v] = carry[j] * (*y)[v];
    }
    seg->start = chain;
    std::fill(seg->moved.begin(), seg->moved.end(), 0.0);
  }

  // One joint on the fixed body, static tree: its world axis never moves, so
  // the sub-step motions compose into one motion about (or along) it. Only the
  // action vertex is tracked per sub-step; the subtree moves once at the end.
  static void SingleJointStep(const BodyTree& tree, ChainJoint cj, int vertex, const Eigen::Vector3d& force,
                              double h, int substeps, State* y) {
    const JointGroup& group = tree.groups[cj.group];
    const bool prismatic = group.type == JointType::kPrismatic;
    Eigen::Vector3d p = (*y)[vertex].translation();
    double total = 0.0;
    for (int s = 0; s < substeps; ++s) {
      const Eigen::Vector3d col =
          group.sign * (prismatic ? cj.axis : Eigen::Vector3d(cj.axis.cross(p - cj.point)));
      const double jj = col.squaredNorm();
      if (jj <= 1e-18) break;
      const double dq = col.dot(force) * h / jj;
      const double d = std::clamp(dq, std::min(0.0, cj.lo), std::max(0.0, cj.hi));
      if (d == 0.0) break;
      total += d;
      cj.lo -= d;
      cj.hi -= d;
      p = GroupMotion(group, cj, d) * p;
    }
    if (total == 0.0) return;
    const Eigen::Isometry3d T = GroupMotion(group, cj, total);
    for (int v : tree.subtree_vertices[cj.group]) (*y)[v] = T * (*y)[v];
  }

  double step_;
  double max_substep_;
};

// The smallest |s| over s in [lo, hi] ∩ [a, b], or +inf if they do not meet.
double MinAbsInIntersection(double lo, double hi, double a, double b) {
  const double l = std::max(lo, a);
  const double u = std::min(hi, b);
  if (l > u) return std::numeric_limits<double>::infinity();
  if (l <= 0.0 && u >= 0.0) return 0.0;
  return std::min(std::abs(l), std::abs(u));
}

// The s of smallest |s| in [lo, hi] ∩ [a, b], signed; +inf if they do not meet.
double NearestInIntersection(double lo, double hi, double a, double b) {
  const double l = std::max(lo, a);
  const double u = std::min(hi, b);
  if (l > u) return std::numeric_limits<double>::infinity();
  if (l <= 0.0 && u >= 0.0) return 0.0;
  return l > 0.0 ? l : u;
}

}  // namespace

bool CalcMinTravel(const GkGraph& graph, const State& x, int vertex, const TravelGoal& goal,
                   const std::vector<Eigen::Vector3d>& forces, double* travel, double* max_rate, GroupLimits limits,
                   AxisRate* known_rate, HingeArc* arc) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (arc != nullptr) *arc = HingeArc{};
  const BodyTree* tree = graph.static_tree();
  if (tree == nullptr) return false;
  const Eigen::Vector3d p = x[vertex].translation();
  const int g = tree->parent_group[tree->body_of_vertex[vertex]];
  auto satisfied = [&](const Eigen::Vector3d& q) {
    const double d = (q - goal.anchor).norm();
    return goal.displacement ? d >= goal.distance : d <= goal.distance;
  };
  if (g < 0) {  // on the fixed body
    *travel = satisfied(p) ? 0.0 : kInf;
    *max_rate = 0.0;
    return true;
  }
  if (tree->parent_group[tree->groups[g].parent_body] >= 0) return false;  // a chain of joints
  const JointGroup& group = tree->groups[g];
  const ChainJoint cj = MakeChainJoint(graph, *tree, g, x, limits);
  const Eigen::Vector3d& n = cj.axis;
  // Motion of the vertex in W is sign × dq along/about n: map the dq range.
  const double lo = group.sign > 0 ? cj.lo : -cj.hi;
  const double hi = group.sign > 0 ? cj.hi : -cj.lo;
  double rate = 0.0;
  const bool rate_known = known_rate != nullptr && known_rate->type == group.type &&
                          std::memcmp(known_rate->axis.data(), n.data(), 3 * sizeof(double)) == 0;
  if (rate_known) {
    rate = known_rate->rate;
  } else if (group.type == JointType::kPrismatic) {
    for (const auto& f : forces) rate = std::max(rate, std::abs(f.dot(n)));
  } else {
    for (const auto& f : forces) rate = std::max(rate, (f - f.dot(n) * n).norm());
  }
  if (known_rate != nullptr && !rate_known) *known_rate = AxisRate{group.type, n, rate};
  if (group.type == JointType::kPrismatic) {
    // p(s) = p + s n; |w + s n|² against distance², w = p − anchor.
    const Eigen::Vector3d w = p - goal.anchor;
    const double b = w.dot(n);
    const double disc = b * b - w.squaredNorm() + goal.distance * goal.distance;
    if (goal.displacement) {
      if (disc <= 0.0) {
        *travel = MinAbsInIntersection(lo, hi, -kInf, kInf);
      } else {
        const double r = std::sqrt(disc);
        *travel = std::min(MinAbsInIntersection(lo, hi, -kInf, -b - r), MinAbsInIntersection(lo, hi, -b + r, kInf));
      }
    } else {
      *travel = disc < 0.0 ? kInf : MinAbsInIntersection(lo, hi, -b - std::sqrt(disc), -b + std::sqrt(disc));
    }
  } else {
    // p(ψ) = c + R(ψ) u on a circle of radius r; with v = anchor − c,
    // |p(ψ) − anchor|² = r² + |v|² − 2 r |v⊥| cos(ψ − φ), φ the angle of v⊥.
    const Eigen::Vector3d c = cj.point + n.dot(p - cj.point) * n;
    const Eigen::Vector3d u = p - c;
    const double r = u.norm();
    const Eigen::Vector3d v = goal.anchor - c;
    const Eigen::Vector3d v_perp = v - v.dot(n) * n;
    const double A = r * r + v.squaredNorm();
    const double B = 2.0 * r * v_perp.norm();
    const double phi = std::atan2(n.dot(u.cross(v_perp)), u.dot(v_perp));
    const double D2 = goal.distance * goal.distance;
    if (B < 1e-12) {  // the distance does not depend on ψ
      *travel = satisfied(p) ? 0.0 : kInf;
    } else {
      const double kappa = (A - D2) / B;
      double best = kInf;  // the least |ψ| that satisfies the goal
      // And the nearest such ψ on either side: the far side can take fewer
      // actions when its forces are better aligned (CalcHingeArcActions).
      double forward = kInf;
      double backward = -kInf;
      auto consider = [&](double a, double b) {
        const double s = NearestInIntersection(lo, hi, a, b);
        if (!std::isfinite(s)) return;
        best = std::min(best, std::abs(s));
        if (s >= 0.0) forward = std::min(forward, s);
        if (s <= 0.0) backward = std::max(backward, s);
      };
      constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
      if (goal.displacement) {
        // Need cos(ψ − φ) <= κ: ψ in [φ + β, φ + 2π − β] (mod 2π).
        if (kappa >= -1.0) {
          const double beta = kappa >= 1.0 ? 0.0 : std::acos(kappa);
          for (int k = -2; k <= 1; ++k) consider(phi + beta + kTwoPi * k, phi + kTwoPi - beta + kTwoPi * k);
        }
      } else {
        // Need cos(ψ − φ) >= κ: ψ in [φ − β, φ + β] (mod 2π).
        if (kappa <= 1.0) {
          const double beta = kappa <= -1.0 ? 3.14159265358979323846 : std::acos(kappa);
          for (int k = -2; k <= 2; ++k) consider(phi - beta + kTwoPi * k, phi + beta + kTwoPi * k);
        }
      }
      *travel = best * r;  // arc length
      if (arc != nullptr && std::isfinite(best)) *arc = HingeArc{c, u, n, forward, backward};
    }
  }
  *max_rate = rate;
  return true;
}

namespace {

// CalcHingeArcActions along one direction, to the goal `angle` [rad] away.
double ArcActions(const HingeArc& arc, double angle, const std::vector<Eigen::Vector3d>& forces, double step,
                  double slack, double max_substep) {
  const double r = arc.u.norm();
  const double length = std::abs(angle) * r - slack;  // [m] along the arc
  if (!(length > 0.0) || !(r > 0.0) || !(step > 0.0) || !(max_substep > 0.0)) return 0.0;
  // Per sub-step the vertex moves along the tangent t by (t·f) × h, t taken
  // where the sub-step starts, and a sub-step covers at most max_substep.
  // Forward along the arc the tangent at angle θ from now is
  // σ n × û(θ), so t·f = σ û(θ)·(f × n) = σ |g| cos(θ − α) with g = f × n
  // (its angle α measured from û(0) about n). Over windows of max_substep of
  // arc, a sub-step that starts in window j − 1 or j moves at most at the
  // best rate R over both; crossing window j takes at least w / (step × R)
  // actions of sub-steps that all run (one that stops early only adds).
  const double sigma = angle > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d e1 = arc.u / r;
  const Eigen::Vector3d e2 = arc.axis.cross(e1);
  // σ g_k in the plane (e1, e2): σ g_k·û(θ) = gx cos θ + gy sin θ.
  thread_local std::vector<std::pair<double, double>> g;
  g.clear();
  for (const Eigen::Vector3d& f : forces) {
    const Eigen::Vector3d gk = f.cross(arc.axis);
    g.emplace_back(sigma * gk.dot(e1), sigma * gk.dot(e2));
  }
  if (g.empty()) return 0.0;
  // Per window, the best σ g_k·û(θ) at its centre plus what any force can
  // gain over half the window (|d(g·û)/dθ| <= |g|): no trigonometry per
  // force, one sincos per window.
  double most = 0.0;
  for (const auto& [gx, gy] : g) most = std::max(most, std::hypot(gx, gy));
  const double w = max_substep;  // [m] of arc per window
  const int windows = static_cast<int>(std::ceil(length / w));
  if (windows > 100000) return 0.0;
  double actions = 0.0;
  double previous = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < windows; ++j) {
    const double s0 = j * w;
    const double s1 = std::min(length, s0 + w);
    const double centre = sigma * 0.5 * (s0 + s1) / r;  // [rad]
    const double c = std::cos(centre);
    const double sn = std::sin(centre);
    double best = -std::numeric_limits<double>::infinity();
    for (const auto& [gx, gy] : g) best = std::max(best, gx * c + gy * sn);
    const double rate = best + most * 0.5 * (s1 - s0) / r;
    const double R = std::max(rate, previous);
    previous = rate;
    // No force moves the vertex forward here: leave it to the other bounds.
    if (!(R > 1e-9)) return 0.0;
    actions += (s1 - s0) / (step * R);
  }
  return actions;
}

}  // namespace

double CalcHingeArcActions(const HingeArc& arc, const std::vector<Eigen::Vector3d>& forces, double step, double slack,
                           double max_substep) {
  // The fewer of the two ways round: each side's nearest goal angle.
  double best = std::numeric_limits<double>::infinity();
  if (std::isfinite(arc.forward)) best = std::min(best, ArcActions(arc, arc.forward, forces, step, slack, max_substep));
  if (std::isfinite(arc.backward)) {
    best = std::min(best, ArcActions(arc, arc.backward, forces, step, slack, max_substep));
  }
  return std::isfinite(best) ? best : 0.0;
}

bool RelaxedModes(const GkGraph& graph, std::vector<int>* modes) {
  modes->assign(graph.edges().size(), 0);
  for (std::size_t e = 0; e < graph.edges().size(); ++e) {
    const auto& m = graph.edges()[e].modes;
    int joint = -1;
    for (std::size_t k = 0; k < m.size(); ++k) {
      if (m[k].joint.type == JointType::kRigid) continue;
      if (joint >= 0) return false;
      joint = static_cast<int>(k);
    }
    (*modes)[e] = std::max(joint, 0);
  }
  return true;
}

namespace {

// The chain of joint groups that carries `vertex` from the fixed body in
// `tree`, leaf first, each with its coordinate range (containing 0) and
// Lipschitz constant, and the most all of them together can move the vertex.
struct ReachLink {
  const JointGroup* group;
  ChainJoint joint;
  double lo, hi;
  double lipschitz;  // most |dp/dq| of the vertex [m/rad or 1]
};

double MakeReachChain(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex, GroupLimits limits,
                      std::vector<ReachLink>* chain) {
  const Eigen::Vector3d p = x[vertex].translation();
  chain->clear();
  for (int body = tree.body_of_vertex[vertex]; tree.parent_group[body] >= 0;) {
    const int g = tree.parent_group[body];
    const ChainJoint cj = MakeChainJoint(graph, tree, g, x, limits);
    chain->push_back({&tree.groups[g], cj, std::min(0.0, cj.lo), std::max(0.0, cj.hi), 0.0});
    body = tree.groups[g].parent_body;
  }
  // Lipschitz constants and reach, leaf to root: joint k's motion of the
  // vertex is at most its distance from the axis, which the leafward joints
  // change by at most what they can move it.
  double moved = 0.0;  // most the leafward joints can move the vertex [m]
  for (ReachLink& l : *chain) {
    const double range = std::max(-l.lo, l.hi);
    if (l.group->type == JointType::kPrismatic) {
      l.lipschitz = 1.0;
      moved += range;
    } else {
      const Eigen::Vector3d w = p - l.joint.point;
      const double radius = (w - w.dot(l.joint.axis) * l.joint.axis).norm() + moved;
      l.lipschitz = radius;
      moved += std::min(2.0 * radius, radius * range);
    }
  }
  return moved;
}

// A grid over a chain's coordinates: every configuration is within half a
// cell of a grid point in each coordinate, so its vertex within
// error = Σ L_k Δ_k / 2 of that point's.
struct ReachGrid {
  std::vector<int> points;
  std::vector<double> delta;
  double error = 0.0;
};

// Sizes the grid: spacing about `resolution` [m] of vertex motion, coarser by
// halves until it has at most `max_points` points, each costing the leafward
// joints' motions (m - 1 of them), so a longer chain gets proportionally
// fewer. False when no grid fits at any spacing: every coordinate with a
// range has at least its two ends (a long chain), or a non-finite Lipschitz
// constant (coordinates beyond double range) asks for a zero spacing.
bool SizeReachGrid(const std::vector<ReachLink>& chain, double resolution, std::size_t max_points, ReachGrid* grid) {
  const std::size_t m = chain.size();
  grid->points.assign(m, 1);
  grid->delta.assign(m, 0.0);
  double scale = 1.0;
  max_points /= std::max<std::size_t>(1, m - 1);
  std::size_t total = max_points + 1;
  for (int attempt = 0; attempt < 64 && total > max_points; ++attempt, scale *= 2.0) {
    total = 1;
    for (std::size_t k = 0; k < m && total <= max_points; ++k) {
      const double range = chain[k].hi - chain[k].lo;
      const double want = 2.0 * resolution * scale / (static_cast<double>(m) * std::max(chain[k].lipschitz, 1e-12));
      grid->points[k] = range <= 0.0 ? 1 : static_cast<int>(std::min(1e6, std::ceil(range / want))) + 1;
      total *= static_cast<std::size_t>(grid->points[k]);
    }
  }
  if (total > max_points) return false;
  grid->error = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    grid->delta[k] = grid->points[k] > 1 ? (chain[k].hi - chain[k].lo) / (grid->points[k] - 1) : 0.0;
    grid->error += 0.5 * chain[k].lipschitz * grid->delta[k];
  }
  return true;
}

// Calls visit(q) for every point of `grid`, q the vertex (at p now) moved
// there. Leaf first: each joint moves the point about its axis in the current
// configuration, then its parents carry it. The root joint's index runs
// innermost, over its motions computed once.
template <typename Visit>
void VisitReachGrid(const std::vector<ReachLink>& chain, const Eigen::Vector3d& p, const ReachGrid& grid,
                    Visit&& visit) {
  const std::size_t m = chain.size();
  const std::size_t root = m - 1;
  thread_local std::vector<Eigen::Isometry3d> root_motion;
  root_motion.resize(static_cast<std::size_t>(grid.points[root]));
  for (int i = 0; i < grid.points[root]; ++i) {
    root_motion[static_cast<std::size_t>(i)] =
        GroupMotion(*chain[root].group, chain[root].joint, chain[root].lo + grid.delta[root] * i);
  }
  std::vector<int> index(m, 0);
  std::vector<Eigen::Vector3d> partial(m);  // partial[k]: p moved by joints 0..k-1
  partial[0] = p;
  while (true) {
    for (std::size_t k = 0; k < root; ++k) {
      partial[k + 1] =
          GroupMotion(*chain[k].group, chain[k].joint, chain[k].lo + grid.delta[k] * index[k]) * partial[k];
    }
    const Eigen::Vector3d& leafward = partial[root];
    for (const Eigen::Isometry3d& T : root_motion) visit(Eigen::Vector3d(T * leafward));
    std::size_t k = 0;
    while (k < root && ++index[k] == grid.points[k]) index[k++] = 0;
    if (k == root) break;
  }
}

}  // namespace

void CalcChainReach(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex,
                    const Eigen::Vector3d& anchor, double resolution, std::size_t max_points, double* dmin,
                    double* dmax, double* attained_min, double* attained_max, GroupLimits limits) {
  const Eigen::Vector3d p = x[vertex].translation();
  thread_local std::vector<ReachLink> chain;
  const double moved = MakeReachChain(graph, tree, x, vertex, limits, &chain);
  const double now = (p - anchor).norm();
  *dmin = std::max(0.0, now - moved);
  *dmax = now + moved;
  if (resolution <= 0.0 || chain.empty()) return;
  thread_local ReachGrid grid;
  if (!SizeReachGrid(chain, resolution, max_points, &grid)) {
    // No grid fits: the outer bounds stand alone, and the one configuration
    // known to be attained is the current one (every coordinate 0).
    if (attained_min != nullptr) *attained_min = now;
    if (attained_max != nullptr) *attained_max = now;
    return;
  }
  double lo_d = std::numeric_limits<double>::infinity();
  double hi_d = 0.0;
  VisitReachGrid(chain, p, grid, [&](const Eigen::Vector3d& q) {
    const double d = (q - anchor).norm();
    lo_d = std::min(lo_d, d);
    hi_d = std::max(hi_d, d);
  });
  *dmin = std::max(*dmin, lo_d - grid.error);
  *dmax = std::min(*dmax, hi_d + grid.error);
  if (attained_min != nullptr) *attained_min = lo_d;
  if (attained_max != nullptr) *attained_max = hi_d;
}

int CalcChainGoalActions(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex,
                         const TravelGoal& goal, double reach, double slack, double resolution,
                         std::size_t max_points, GroupLimits limits) {
  const Eigen::Vector3d p = x[vertex].translation();
  thread_local std::vector<ReachLink> chain;
  MakeReachChain(graph, tree, x, vertex, limits, &chain);
  if (chain.empty() || !(reach > 0.0)) return 0;
  thread_local ReachGrid grid;
  if (!SizeReachGrid(chain, resolution, max_points, &grid)) return 0;
  // A grid point's cell may hold a configuration that satisfies the goal when
  // its distance from the anchor is within error + slack of the goal's. The
  // bound is the least chord to such a point, less error + slack; compared
  // squared, one square root per call instead of two per point.
  const double margin = grid.error + slack;
  const double far = goal.displacement ? goal.distance - margin : 0.0;  // at least this far from the anchor
  const double near = goal.displacement ? 0.0 : goal.distance + margin;  // at most this far
  const double far2 = far > 0.0 ? far * far : 0.0;
  const double near2 = near * near;
  double least2 = std::numeric_limits<double>::infinity();
  VisitReachGrid(chain, p, grid, [&](const Eigen::Vector3d& q) {
    const double d2 = (q - goal.anchor).squaredNorm();
    if (goal.displacement ? d2 < far2 : d2 > near2) return;
    least2 = std::min(least2, (q - p).squaredNorm());
  });
  if (std::isinf(least2)) return 0;  // no grid point near the goal: CalcChainReach decides reachability
  const double chord = std::max(0.0, std::sqrt(least2) - margin);
  return static_cast<int>(std::ceil(chord / reach - 1e-9));
}

namespace {

// Into (−π, π], as JointCoordinate measures a revolute joint.
double WrapAngle(double q) {
  constexpr double kPi = 3.14159265358979323846;
  q = std::remainder(q, 2.0 * kPi);
  return q <= -kPi ? q + 2.0 * kPi : q;
}

// Per line of a grid: its rate widened by as much as it changes to the
// neighbouring lines `stride` apart (within [0, n)), to cover the cell.
double Widened(const std::vector<double>& rate, std::size_t at, int index, int n, std::size_t stride) {
  double change = 0.0;
  if (index > 0) change = std::max(change, std::abs(rate[at] - rate[at - stride]));
  if (index + 1 < n) change = std::max(change, std::abs(rate[at] - rate[at + stride]));
  return change;
}

// Lines [first, last] of a window's rate: the most of `line_rate` there, +inf
// when some line is unknown (not computed) or the rate is about zero.
double WindowRate(const std::vector<double>& line_rate, int first, int last) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double r = 0.0;
  for (int l = first; l <= last; ++l) {
    const double v = line_rate[static_cast<std::size_t>(l)];
    if (std::isnan(v)) return kInf;
    r = std::max(r, v);
  }
  return r > 1e-9 ? r : kInf;
}

// Time [force × m] to move a coordinate between `from` and `to` over windows
// of `delta` from `lo`, the first `windows` of them, window k at rate(k).
template <typename Rate>
double TimeAlong(double lo, double delta, int windows, const Rate& rate, double from, double to) {
  if (!(delta > 0.0) || windows <= 0) return 0.0;
  const double a = std::min(from, to);
  const double b = std::max(from, to);
  double time = 0.0;
  const double first = std::clamp(std::floor((a - lo) / delta), 0.0, static_cast<double>(windows - 1));
  for (int k = static_cast<int>(first); k < windows; ++k) {
    const double w0 = std::max(a, lo + k * delta);
    const double w1 = std::min(b, lo + (k + 1) * delta);
    if (w1 > w0) time += (w1 - w0) / rate(k);
    if (lo + (k + 1) * delta >= b) break;
  }
  return time;
}

// TimeAlong over the windows of `rate` (window k at rate[k]), whose times
// prefix[k] = Σ_{i<k} delta / rate[i] were summed once (SumWindowTimes): the
// same time in O(1).
double TimeAlongPrefix(double lo, double delta, const std::vector<double>& rate, const std::vector<double>& prefix,
                       double from, double to) {
  const int windows = static_cast<int>(rate.size());
  if (!(delta > 0.0) || windows <= 0) return 0.0;
  const double a = std::min(from, to);
  const double b = std::max(from, to);
  const double last = static_cast<double>(windows - 1);
  const int k0 = static_cast<int>(std::clamp(std::floor((a - lo) / delta), 0.0, last));
  // The window b ends in (the loop of TimeAlong stops there).
  const int k1 = static_cast<int>(std::clamp(std::ceil((b - lo) / delta) - 1.0, static_cast<double>(k0), last));
  auto part = [&](int k) {
    const double w0 = std::max(a, lo + k * delta);
    const double w1 = std::min(b, lo + (k + 1) * delta);
    return w1 > w0 ? (w1 - w0) / rate[static_cast<std::size_t>(k)] : 0.0;
  };
  if (k1 == k0) return part(k0);
  return part(k0) + (prefix[static_cast<std::size_t>(k1)] - prefix[static_cast<std::size_t>(k0 + 1)]) + part(k1);
}

// prefix[k] = Σ_{i<k} delta / rate[i], k = 0..rate.size().
void SumWindowTimes(const std::vector<double>& rate, double delta, std::vector<double>* prefix) {
  prefix->assign(rate.size() + 1, 0.0);
  for (std::size_t k = 0; k < rate.size(); ++k) (*prefix)[k + 1] = (*prefix)[k] + delta / rate[k];
}

}  // namespace

bool BuildChainArcBound(const GkGraph& graph, const BodyTree& tree, const State& x, int vertex, const TravelGoal& goal,
                        const std::vector<Eigen::Vector3d>& forces, double step, double max_substep, double resolution,
                        std::size_t max_points, double tolerance, double angle_tolerance, ChainArcBound* out) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr int kLook = 8;  // the most lines a sub-step may cross
  *out = ChainArcBound{};
  if (forces.empty() || !(step > 0.0) || !(max_substep > 0.0)) return false;
  thread_local std::vector<ReachLink> chain;
  MakeReachChain(graph, tree, x, vertex, GroupLimits::kRepresentative, &chain);
  const int m = static_cast<int>(chain.size());
  if (m < 1 || m > 2) return false;
  ReachGrid grid;
  if (!SizeReachGrid(chain, resolution, max_points, &grid)) return false;
  double h = 0.0;  // the longest sub-step [force × m]: SIM's h for the weakest force
  for (const Eigen::Vector3d& f : forces) {
    const double magnitude = f.norm();
    if (!std::isfinite(magnitude)) return false;
    if (magnitude == 0.0) continue;
    const int substeps = std::max(1, static_cast<int>(std::ceil(step * magnitude / max_substep - 1e-9)));
    h = std::max(h, step / substeps);
  }
  if (!(h > 0.0)) return false;
  const ReachLink& root = chain[static_cast<std::size_t>(m - 1)];
  const ReachLink& leaf = chain[0];
  auto axis_of = [&](const ReachLink& l, int k) {
    ChainArcBound::Axis a;
    a.type = l.group->type;
    a.sign = l.group->sign;
    a.axis = l.joint.axis;
    a.point = l.joint.point;
    a.lo = l.lo;
    a.delta = grid.delta[static_cast<std::size_t>(k)];
    a.lines = grid.points[static_cast<std::size_t>(k)];
    return a;
  };
  out->m = m;
  out->root = axis_of(root, m - 1);
  if (m == 2) out->leaf = axis_of(leaf, 0);
  const int nr = out->root.lines;
  const int nl = m == 2 ? out->leaf.lines : 1;
  if (nr < 2 || !(out->root.delta > 0.0)) return false;
  // The representatives' coordinates: a member's coordinate changes by
  // sigma × the group's (GroupRange).
  double root_radius = -1.0;
  for (std::size_t v = 0; v < tree.body_of_vertex.size(); ++v) {
    if (tree.body_of_vertex[v] != root.group->child_body) continue;
    const Eigen::Vector3d w = x[v].translation() - root.joint.point;
    const double r =
        root.group->type == JointType::kPrismatic ? 1.0 : (w - w.dot(root.joint.axis) * root.joint.axis).norm();
    if (r > root_radius) {
      root_radius = r;
      out->root_vertex = static_cast<int>(v);
    }
  }
  if (out->root_vertex < 0 || !(root_radius > 1e-3)) return false;
  // Its angle is read in (−π, π]: a wider range would be ambiguous.
  if (root.group->type == JointType::kRevolute && (root.lo < -3.1 || root.hi > 3.1)) return false;
  out->root_vertex_start = x[out->root_vertex].translation();
  if (m == 2) {
    const JointMember& leaf_rep = leaf.group->members[0];
    out->leaf_edge = leaf_rep.edge;
    out->leaf_edge_sign = leaf_rep.sigma;
    out->leaf_edge_start = graph.JointCoordinate(leaf_rep.edge, x);
  }
  const Eigen::Vector3d p0 = x[vertex].translation();
  // Coordinates the conditions read, at each configuration: the chain's
  // members move with their group, every other edge keeps its coordinate.
  const std::vector<int>& reads = graph.condition_edges();
  std::vector<double> coordinate(graph.edges().size(), 0.0);
  for (const int e : reads) coordinate[static_cast<std::size_t>(e)] = graph.JointCoordinate(e, x);
  struct Moved {
    int edge, link;
    double sigma, start;
    bool revolute;
  };
  std::vector<Moved> moved;
  for (int k = 0; k < m; ++k) {
    for (const JointMember& member : chain[static_cast<std::size_t>(k)].group->members) {
      if (std::find(reads.begin(), reads.end(), member.edge) == reads.end()) continue;
      moved.push_back({member.edge, k, member.sigma, coordinate[static_cast<std::size_t>(member.edge)],
                       chain[static_cast<std::size_t>(k)].group->type == JointType::kRevolute});
    }
  }
  std::vector<int> modes;
  const std::size_t points = static_cast<std::size_t>(nr) * static_cast<std::size_t>(nl);
  std::vector<char> raw(points, 1);  // the root may move there
  std::vector<char> near_goal(points, 0);
  std::vector<Eigen::Vector3d> position(points);
  std::vector<Eigen::Isometry3d> root_motion(static_cast<std::size_t>(nr));
  std::vector<Eigen::Vector3d> leaf_moved(static_cast<std::size_t>(nl), p0);
  if (m == 2) {
    for (int j = 0; j < nl; ++j) {
      leaf_moved[static_cast<std::size_t>(j)] = GroupMotion(*leaf.group, leaf.joint, leaf.lo + out->leaf.delta * j) * p0;
    }
  }
  // Whether the root may move at root offset qr and leaf offset ql.
  auto root_free = [&](double qr, double ql) {
    for (const Moved& mv : moved) {
      double q = mv.start + mv.sigma * (mv.link == m - 1 ? qr : ql);
      if (mv.revolute) q = WrapAngle(q);
      coordinate[static_cast<std::size_t>(mv.edge)] = q;
    }
    graph.ActiveModesFromCoordinatesInto(coordinate.data(), &modes);
    for (const JointMember& member : root.group->members) {
      if (modes[static_cast<std::size_t>(member.edge)] != member.mode) return false;
    }
    return true;
  };
  // When no condition reads the root's own members, the root's freedom
  // depends on the leaf alone.
  const bool reads_root = std::any_of(moved.begin(), moved.end(), [&](const Moved& mv) { return mv.link == m - 1; });
  std::vector<char> free_at_leaf(static_cast<std::size_t>(nl), 1);
  if (!reads.empty() && !reads_root) {
    for (int j = 0; j < nl; ++j) free_at_leaf[static_cast<std::size_t>(j)] = root_free(0.0, leaf.lo + out->leaf.delta * j);
  }
  const double margin = grid.error;
  for (int i = 0; i < nr; ++i) {
    const double qr = root.lo + out->root.delta * i;
    root_motion[static_cast<std::size_t>(i)] = GroupMotion(*root.group, root.joint, qr);
    for (int j = 0; j < nl; ++j) {
      const std::size_t at = static_cast<std::size_t>(i) * nl + j;
      const Eigen::Vector3d p = root_motion[static_cast<std::size_t>(i)] * leaf_moved[static_cast<std::size_t>(j)];
      position[at] = p;
      const double d = (p - goal.anchor).norm();
      near_goal[at] = goal.displacement ? d >= goal.distance - margin : d <= goal.distance + margin;
      if (reads.empty()) continue;
      raw[at] = reads_root ? root_free(qr, m == 2 ? leaf.lo + out->leaf.delta * j : 0.0)
                           : free_at_leaf[static_cast<std::size_t>(j)];
    }
  }
  // Dilated by one point each way in both coordinates: a configuration
  // between grid points may be released where its neighbours are not.
  out->released.assign(points, 0);
  for (int i = 0; i < nr; ++i) {
    for (int j = 0; j < nl; ++j) {
      char r = 0;
      for (int di = -1; di <= 1 && !r; ++di) {
        for (int dj = -1; dj <= 1 && !r; ++dj) {
          const int a = i + di;
          const int b = j + dj;
          if (a < 0 || a >= nr || b < 0 || b >= nl) continue;
          r = raw[static_cast<std::size_t>(a) * nl + b];
        }
      }
      out->released[static_cast<std::size_t>(i) * nl + j] = r;
    }
  }
  std::vector<char> goal_line(static_cast<std::size_t>(nr), 0);
  for (std::size_t at = 0; at < points; ++at) goal_line[at / nl] |= near_goal[at];
  // Lines whose rates some window outside the goal may read.
  std::vector<char> needed(static_cast<std::size_t>(nr), 0);
  for (int i = 0; i < nr; ++i) {
    if (goal_line[static_cast<std::size_t>(i)]) continue;
    for (int l = std::max(0, i - kLook - 2); l <= std::min(nr - 1, i + kLook + 2); ++l)
      needed[static_cast<std::size_t>(l)] = 1;
  }
  // Per point: the root's rates (forward, backward) and the leaf's alone.
  std::vector<double> rf(points, kNaN), rb(points, kNaN), lf(points, kNaN), lb(points, kNaN);
  // The leaf's column of J at point p, its axis through leaf_point (W).
  auto leaf_column = [&](const Eigen::Vector3d& leaf_axis, const Eigen::Vector3d& leaf_point,
                         const Eigen::Vector3d& p) {
    return Eigen::Vector3d(leaf.group->sign * (leaf.group->type == JointType::kPrismatic
                                                   ? leaf_axis
                                                   : Eigen::Vector3d(leaf_axis.cross(p - leaf_point))));
  };
  for (int i = 0; i < nr; ++i) {
    if (!needed[static_cast<std::size_t>(i)]) continue;
    const Eigen::Isometry3d& T = root_motion[static_cast<std::size_t>(i)];
    const Eigen::Vector3d leaf_axis = T.linear() * leaf.joint.axis;
    const Eigen::Vector3d leaf_point = T * leaf.joint.point;
    for (int j = 0; j < nl; ++j) {
      const std::size_t at = static_cast<std::size_t>(i) * nl + j;
      const Eigen::Vector3d& p = position[at];
      const Eigen::Vector3d J1 =
          root.group->sign * (root.group->type == JointType::kPrismatic
                                  ? Eigen::Vector3d(root.joint.axis)
                                  : Eigen::Vector3d(root.joint.axis.cross(p - root.joint.point)));
      const double c = J1.squaredNorm();
      if (!(c > 1e-18)) return false;
      // Per force: the root alone moves by J1·f / |J1|², the leaf alone by
      // J0·f / |J0|², both together by the rows of (JᵀJ)⁻¹Jᵀ f.
      double forward = 0.0;
      double backward = 0.0;
      // Division by a positive number keeps the order, so each rate is the
      // extreme of its numerator over the forces divided once (the same
      // value as the extreme of the quotients).
      if (m == 1) {
        double hi = 0.0;
        double lo = 0.0;
        for (const Eigen::Vector3d& f : forces) {
          const double g1 = f.dot(J1);
          hi = std::max(hi, g1);
          lo = std::min(lo, g1);
        }
        forward = hi / c;
        backward = std::max(0.0, -lo / c);
      } else {
        const Eigen::Vector3d J0 = leaf_column(leaf_axis, leaf_point, p);
        const double a = J0.squaredNorm();
        if (!(a > 1e-18)) return false;
        const double b = J0.dot(J1);
        const double det = a * c - b * b;
        // Nearly parallel motions: SIM's solve is unbounded there.
        const bool both = det > 1e-4 * a * c;
        if (!both && out->released[at]) return false;
        double g1_hi = 0.0, g1_lo = 0.0, t_hi = 0.0, t_lo = 0.0, g0_hi = 0.0, g0_lo = 0.0;
        for (const Eigen::Vector3d& f : forces) {
          const double g1 = f.dot(J1);
          const double g0 = f.dot(J0);
          const double t = a * g1 - b * g0;
          g1_hi = std::max(g1_hi, g1);
          g1_lo = std::min(g1_lo, g1);
          t_hi = std::max(t_hi, t);
          t_lo = std::min(t_lo, t);
          g0_hi = std::max(g0_hi, g0);
          g0_lo = std::min(g0_lo, g0);
        }
        forward = g1_hi / c;
        backward = std::max(0.0, -g1_lo / c);
        if (both) {
          forward = std::max(forward, t_hi / det);
          backward = std::max(backward, -t_lo / det);
        }
        lf[at] = g0_hi / a;
        lb[at] = std::max(0.0, -g0_lo / a);
      }
      rf[at] = std::max(0.0, forward);
      rb[at] = std::max(0.0, backward);
    }
  }
  // Per root line: the most over its released points, each widened to its cell.
  std::vector<double> line_f(static_cast<std::size_t>(nr), kNaN), line_b(static_cast<std::size_t>(nr), kNaN);
  double fastest = 0.0;
  for (int i = 0; i < nr; ++i) {
    if (!needed[static_cast<std::size_t>(i)]) continue;
    const bool inner_below = i == 0 || needed[static_cast<std::size_t>(i - 1)];
    const bool inner_above = i + 1 == nr || needed[static_cast<std::size_t>(i + 1)];
    if (!inner_below || !inner_above) continue;  // its root neighbours are unknown: leave the line unknown
    double best_f = 0.0;
    double best_b = 0.0;
    for (int j = 0; j < nl; ++j) {
      const std::size_t at = static_cast<std::size_t>(i) * nl + j;
      if (!out->released[at]) continue;
      const double wf = Widened(rf, at, i, nr, static_cast<std::size_t>(nl)) + Widened(rf, at, j, nl, 1);
      const double wb = Widened(rb, at, i, nr, static_cast<std::size_t>(nl)) + Widened(rb, at, j, nl, 1);
      best_f = std::max(best_f, rf[at] + wf);
      best_b = std::max(best_b, rb[at] + wb);
    }
    line_f[static_cast<std::size_t>(i)] = best_f;
    line_b[static_cast<std::size_t>(i)] = best_b;
    fastest = std::max({fastest, best_f, best_b});
  }
  const double crossed = std::ceil(h * fastest / out->root.delta - 1e-12);
  if (!(crossed <= kLook)) return false;
  const int look = static_cast<int>(crossed);
  const int nw = nr - 1;
  out->forward_rate.resize(static_cast<std::size_t>(nw));
  out->backward_rate.resize(static_cast<std::size_t>(nw));
  for (int k = 0; k < nw; ++k) {
    // Moving up into window k a sub-step starts at most `look` lines below
    // it; moving down, as far above.
    out->forward_rate[static_cast<std::size_t>(k)] = WindowRate(line_f, std::max(0, k - look), std::min(nr - 1, k + 1));
    out->backward_rate[static_cast<std::size_t>(k)] =
        WindowRate(line_b, std::max(0, k), std::min(nr - 1, k + 1 + look));
  }
  SumWindowTimes(out->forward_rate, out->root.delta, &out->forward_prefix);
  SumWindowTimes(out->backward_rate, out->root.delta, &out->backward_prefix);
  out->goal_above.assign(static_cast<std::size_t>(nr), -1);
  out->goal_below.assign(static_cast<std::size_t>(nr), -1);
  for (int i = nr - 1, g = -1; i >= 0; --i) {
    if (goal_line[static_cast<std::size_t>(i)]) g = i;
    out->goal_above[static_cast<std::size_t>(i)] = g;
  }
  for (int i = 0, g = -1; i < nr; ++i) {
    if (goal_line[static_cast<std::size_t>(i)]) g = i;
    out->goal_below[static_cast<std::size_t>(i)] = g;
  }
  // The leaf's windows per root line, for the turn before the root is let go.
  if (m == 2) {
    std::vector<double> leaf_line_f(points, kNaN), leaf_line_b(points, kNaN);
    double leaf_fastest = 0.0;
    for (std::size_t at = 0; at < points; ++at) {
      if (std::isnan(lf[at])) continue;
      const int i = static_cast<int>(at / nl);
      const int j = static_cast<int>(at % nl);
      const bool rows = (i == 0 || !std::isnan(lf[at - nl])) && (i + 1 == nr || !std::isnan(lf[at + nl]));
      if (!rows) continue;
      leaf_line_f[at] = lf[at] + Widened(lf, at, i, nr, static_cast<std::size_t>(nl)) + Widened(lf, at, j, nl, 1);
      leaf_line_b[at] = lb[at] + Widened(lb, at, i, nr, static_cast<std::size_t>(nl)) + Widened(lb, at, j, nl, 1);
      leaf_fastest = std::max({leaf_fastest, leaf_line_f[at], leaf_line_b[at]});
    }
    const double leaf_crossed = out->leaf.delta > 0.0 ? std::ceil(h * leaf_fastest / out->leaf.delta - 1e-12) : kInf;
    const int leaf_look = leaf_crossed <= kLook ? static_cast<int>(leaf_crossed) : kLook + 1;
    const int lw = nl - 1;
    out->leaf_forward.assign(static_cast<std::size_t>(nr) * std::max(lw, 0), kInf);
    out->leaf_backward.assign(out->leaf_forward.size(), kInf);
    if (leaf_look <= kLook && lw > 0) {
      std::vector<double> row_f(static_cast<std::size_t>(nl)), row_b(static_cast<std::size_t>(nl));
      for (int i = 0; i < nr; ++i) {
        for (int j = 0; j < nl; ++j) {
          row_f[static_cast<std::size_t>(j)] = leaf_line_f[static_cast<std::size_t>(i) * nl + j];
          row_b[static_cast<std::size_t>(j)] = leaf_line_b[static_cast<std::size_t>(i) * nl + j];
        }
        for (int w = 0; w < lw; ++w) {
          const std::size_t at = static_cast<std::size_t>(i) * lw + w;
          out->leaf_forward[at] = WindowRate(row_f, std::max(0, w - leaf_look), std::min(nl - 1, w + 1));
          out->leaf_backward[at] = WindowRate(row_b, w, std::min(nl - 1, w + 1 + leaf_look));
        }
      }
    }
  }
  // The coordinates of two states of one cell: positions within 2 × tolerance,
  // orientations within about 2 × angle_tolerance.
  out->root_slack = root.group->type == JointType::kPrismatic ? 2.0 * tolerance : 2.0 * tolerance / root_radius;
  out->leaf_slack = m < 2 ? 0.0 : leaf.group->type == JointType::kPrismatic ? 2.0 * tolerance : 2.0 * angle_tolerance;
  // The leaf's turn after the root's last move, per goal line.
  out->after_above.assign(static_cast<std::size_t>(nr), 0.0);
  out->after_below.assign(static_cast<std::size_t>(nr), 0.0);
  if (m == 2 && !reads.empty() && nl > 1) {
    // The leaf's distance [grid spacings] on root line i from the points that
    // let the root move to the goal's: 0 where one point is both, -1 where
    // the line has no goal point or no released one.
    std::vector<int> to_released(static_cast<std::size_t>(nl));
    auto gap = [&](int i) {
      const std::size_t row = static_cast<std::size_t>(i) * nl;
      constexpr int kNone = std::numeric_limits<int>::max() / 2;
      int run = kNone;
      for (int j = 0; j < nl; ++j) {
        run = out->released[row + j] ? 0 : run + 1;
        to_released[static_cast<std::size_t>(j)] = run;
      }
      run = kNone;
      for (int j = nl - 1; j >= 0; --j) {
        run = out->released[row + j] ? 0 : run + 1;
        to_released[static_cast<std::size_t>(j)] = std::min(to_released[static_cast<std::size_t>(j)], run);
      }
      int best = -1;
      for (int j = 0; j < nl; ++j) {
        if (!near_goal[row + j] || to_released[static_cast<std::size_t>(j)] >= kNone / 2) continue;
        if (best < 0 || to_released[static_cast<std::size_t>(j)] < best)
          best = to_released[static_cast<std::size_t>(j)];
      }
      return best;
    };
    // The most the leaf alone moves at a point, either way (computed once).
    std::vector<double> leaf_alone(points, kNaN);
    auto leaf_rate = [&](int i, int j) {
      const std::size_t at = static_cast<std::size_t>(i) * nl + j;
      if (std::isnan(leaf_alone[at])) {
        const Eigen::Isometry3d& T = root_motion[static_cast<std::size_t>(i)];
        const Eigen::Vector3d J0 = leaf_column(T.linear() * leaf.joint.axis, T * leaf.joint.point, position[at]);
        const double a = J0.squaredNorm();
        double most = 0.0;
        for (const Eigen::Vector3d& f : forces) most = std::max(most, std::abs(f.dot(J0)));
        leaf_alone[at] = a > 1e-18 ? most / a : kInf;
      }
      return leaf_alone[at];
    };
    // The leaf's turn on goal line i alone, with the root held near it: its
    // distance from the released points to the goal's (off the grid a
    // released configuration lies within a spacing of a released point, the
    // dilation, and a goal configuration within half a spacing of a goal
    // point) at the most the leaf alone moves over the line and its
    // neighbours, widened by the rate's change to the neighbouring points.
    auto line_turn = [&](int i) {
      const int g = gap(i);
      if (g < 2) return 0.0;
      const double distance = (g - 1.5) * out->leaf.delta - 2.0 * out->leaf_slack;
      if (!(distance > 0.0)) return 0.0;
      const int first = std::max(0, i - 1);
      double most = 0.0;
      double change = 0.0;
      for (int a = first; a <= std::min(nr - 1, i + 1); ++a) {
        for (int j = 0; j < nl; ++j) {
          const double r = leaf_rate(a, j);
          most = std::max(most, r);
          if (j > 0) change = std::max(change, std::abs(r - leaf_rate(a, j - 1)));
          if (a > first) change = std::max(change, std::abs(r - leaf_rate(a - 1, j)));
        }
      }
      const double rate = most + change;
      return std::isfinite(rate) && rate > 0.0 ? distance / rate : 0.0;
    };
    std::vector<double> turn(static_cast<std::size_t>(nr), 0.0);
    for (int i = 0; i < nr; ++i) {
      if (goal_line[static_cast<std::size_t>(i)]) turn[static_cast<std::size_t>(i)] = line_turn(i);
    }
    // A state near goal line i has its root within half a spacing of it (and
    // the cell's slack): the least over the goal lines around.
    std::vector<double> after(static_cast<std::size_t>(nr), 0.0);
    for (int i = 0; i < nr; ++i) {
      if (!goal_line[static_cast<std::size_t>(i)]) continue;
      double least = kInf;
      for (int a = std::max(0, i - 1); a <= std::min(nr - 1, i + 1); ++a) {
        if (goal_line[static_cast<std::size_t>(a)]) least = std::min(least, turn[static_cast<std::size_t>(a)]);
      }
      after[static_cast<std::size_t>(i)] = least;
    }
    // From each goal line: the least over the goal lines k at or above it of
    // the root's time on to k and the leaf's after k (below: likewise), so
    // that a state pays for going further where the leaf has less to turn.
    // The root's time is taken between the targets CalcChainArcTime aims at
    // (half a spacing and the slack short of each line).
    const double d = out->root.delta;
    const double lo = out->root.lo;
    auto sweep = [&](bool upward, const std::vector<double>& rate, const std::vector<double>& prefix,
                     std::vector<double>* least_on) {
      const double shift = upward ? -0.5 * d - out->root_slack : 0.5 * d + out->root_slack;
      double best = kInf;
      int next = -1;
      for (int n = 0; n < nr; ++n) {
        const int i = upward ? nr - 1 - n : n;
        if (goal_line[static_cast<std::size_t>(i)]) {
          double via = kInf;
          if (next >= 0 && std::isfinite(best)) {
            via = TimeAlongPrefix(lo, d, rate, prefix, lo + d * i + shift, lo + d * next + shift) + best;
          }
          best = std::min(after[static_cast<std::size_t>(i)], via);
          next = i;
        }
        (*least_on)[static_cast<std::size_t>(i)] = std::isfinite(best) ? best : 0.0;
      }
    };
    sweep(true, out->forward_rate, out->forward_prefix, &out->after_above);
    sweep(false, out->backward_rate, out->backward_prefix, &out->after_below);
  }
  out->valid = true;
  return true;
}

double CalcChainArcTime(const GkGraph& graph, const ChainArcBound& bound, const State& x) {
  if (!bound.valid) return 0.0;
  const ChainArcBound::Axis& R = bound.root;
  auto group_coordinate = [&](int edge, double sign, double start, const ChainArcBound::Axis& a) {
    double dq = graph.JointCoordinate(edge, x) - start;
    if (a.type == JointType::kRevolute) dq = WrapAngle(dq);
    return sign * dq;
  };
  // The root vertex's motion about (along) the root's axis since the start.
  const Eigen::Vector3d v = x[bound.root_vertex].translation();
  double phi = 0.0;
  if (R.type == JointType::kPrismatic) {
    phi = R.sign * (v - bound.root_vertex_start).dot(R.axis);
  } else {
    const Eigen::Vector3d& n = R.axis;
    Eigen::Vector3d u0 = bound.root_vertex_start - R.point;
    Eigen::Vector3d u = v - R.point;
    u0 -= u0.dot(n) * n;
    u -= u.dot(n) * n;
    phi = R.sign * std::atan2(n.dot(u0.cross(u)), u0.dot(u));
  }
  const int nr = R.lines;
  const double t = (phi - R.lo) / R.delta;
  if (!(t >= 0.0) || t > nr - 1) return 0.0;  // off the grid
  const int below = static_cast<int>(std::floor(t));
  const int above = std::min(nr - 1, below + 1);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double door = kInf;
  const int up = bound.goal_above[static_cast<std::size_t>(above)];
  const int down = bound.goal_below[static_cast<std::size_t>(below)];
  // A goal line's configurations lie within half a spacing of it.
  if (up >= 0) {
    const double target = R.lo + R.delta * (up - 0.5) - bound.root_slack;
    if (phi >= target) return 0.0;
    door = std::min(door, TimeAlongPrefix(R.lo, R.delta, bound.forward_rate, bound.forward_prefix, phi, target) +
                              bound.after_above[static_cast<std::size_t>(up)]);
  }
  if (down >= 0) {
    const double target = R.lo + R.delta * (down + 0.5) + bound.root_slack;
    if (phi <= target) return 0.0;
    door = std::min(door, TimeAlongPrefix(R.lo, R.delta, bound.backward_rate, bound.backward_prefix, phi, target) +
                              bound.after_below[static_cast<std::size_t>(down)]);
  }
  if (!std::isfinite(door) || door <= 0.0) return 0.0;
  if (bound.m < 2 || bound.leaf_forward.empty()) return door;
  // Where the conditions hold the root, the leaf must first turn to where
  // they let it go.
  const ChainArcBound::Axis& L = bound.leaf;
  const int nl = L.lines;
  const double psi = group_coordinate(bound.leaf_edge, bound.leaf_edge_sign, bound.leaf_edge_start, L);
  const double s = (psi - L.lo) / L.delta;
  if (!(s >= 0.0) || s > nl - 1) return door;
  const int j0 = static_cast<int>(std::floor(s));
  const int j1 = std::min(nl - 1, j0 + 1);
  auto released = [&](int i, int j) { return bound.released[static_cast<std::size_t>(i) * nl + j] != 0; };
  for (const int i : {below, above}) {
    if (released(i, j0) || released(i, j1)) return door;
  }
  const int lw = nl - 1;
  auto leaf_time = [&](double from, double to, bool forward) {
    const std::vector<double>& r = forward ? bound.leaf_forward : bound.leaf_backward;
    return TimeAlong(
        L.lo, L.delta, lw,
        [&](int w) {
          return std::max(r[static_cast<std::size_t>(below) * lw + w], r[static_cast<std::size_t>(above) * lw + w]);
        },
        from, to);
  };
  double turn = kInf;
  for (int j = j1 + 1; j < nl; ++j) {
    if (released(below, j) || released(above, j)) {
      const double target = L.lo + L.delta * j - bound.leaf_slack;
      turn = psi >= target ? 0.0 : leaf_time(psi, target, true);
      break;
    }
  }
  for (int j = j0 - 1; j >= 0; --j) {
    if (released(below, j) || released(above, j)) {
      const double target = L.lo + L.delta * j + bound.leaf_slack;
      turn = std::min(turn, psi <= target ? 0.0 : leaf_time(psi, target, false));
      break;
    }
  }
  return std::isfinite(turn) ? door + turn : door;
}

std::unique_ptr<Simulator> MakeKinematicSimulator(double step, double max_substep) {
  return std::make_unique<KinematicSimulator>(step, max_substep);
}

}  // namespace gkplan
