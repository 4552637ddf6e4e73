// SPDX-License-Identifier: Apache-2.0
// The quasi-static kinematic simulator (DESIGN.md §4).
//
// Within one sub-step the joints q of the chain from the world body to the
// action vertex v move by dq = (JᵀJ)⁺ Jᵀ f · h, with J = ∂p_v/∂q and h the
// sub-step's share of `step`. Then J dq is the projection of f onto the motion
// the joints allow, scaled by h: a unit force along a drawer's axis moves it
// one step, a force across it not at all (paper Fig. 2).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "core/sim/simulator.h"

namespace gkplan {
namespace {

// Chains longer than this are handled, just with heap-backed matrices.
constexpr int kMaxChain = 8;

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
    T.linear() = Eigen::AngleAxisd(signed_dq, joint.axis).toRotationMatrix();
    T.translation() = joint.point - T.linear() * joint.point;
  }
  return T;
}

class KinematicSimulator final : public Simulator {
 public:
  KinematicSimulator(double step, double max_substep) : step_(step), max_substep_(max_substep) {}

  State Step(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force) const override {
    State y = x;
    const double magnitude = force.norm();
    if (magnitude == 0.0) return y;
    const int substeps = std::max(1, static_cast<int>(std::ceil(step_ * magnitude / max_substep_ - 1e-9)));
    const double h = step_ / substeps;

    const BodyTree* fixed_tree = graph.static_tree();
    BodyTreeResult dynamic;
    std::vector<int> modes;
    std::vector<ChainJoint> chain;
    std::vector<char> blocked;

    for (int s = 0; s < substeps; ++s) {
      const BodyTree* tree = fixed_tree;
      if (tree == nullptr) {
        modes = graph.ActiveModes(y);
        dynamic = graph.BuildBodyTree(y, modes);
        // A state whose bodies do not form a tree cannot be moved consistently:
        // it stays where it is.
        if (dynamic.error != TreeError::kNone) break;
        tree = &dynamic.tree;
      } else if (modes.empty()) {
        modes.assign(graph.edges().size(), 0);
      }

      chain.clear();
      for (int body = tree->body_of_vertex[vertex]; tree->parent_group[body] >= 0;) {
        const int g = tree->parent_group[body];
        const JointGroup& group = tree->groups[g];
        const JointMember& rep = group.members[0];
        const Joint& joint = graph.JointOf(rep.edge, rep.mode);
        const Eigen::Isometry3d& X_wi = y[graph.edges()[rep.edge].from];
        ChainJoint cj;
        cj.group = g;
        cj.axis = X_wi.linear() * joint.axis;
        cj.point = X_wi * joint.point;
        cj.lo = -std::numeric_limits<double>::infinity();
        cj.hi = std::numeric_limits<double>::infinity();
        for (const JointMember& m : group.members) {
          const Joint& mj = graph.JointOf(m.edge, m.mode);
          const double q = graph.JointCoordinate(m.edge, mj, y);
          // lo <= q + sigma dq <= hi, with sigma = ±1.
          const double a = (mj.lower - q) * m.sigma;
          const double b = (mj.upper - q) * m.sigma;
          cj.lo = std::max(cj.lo, std::min(a, b));
          cj.hi = std::min(cj.hi, std::max(a, b));
        }
        chain.push_back(cj);
        body = group.parent_body;
      }
      if (chain.empty()) break;

      const int m = static_cast<int>(chain.size());
      const Eigen::Vector3d& p = y[vertex].translation();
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
        const JointGroup& group = tree->groups[chain[k].group];
        const Eigen::Isometry3d T = GroupMotion(group, chain[k], d);
        for (int v : tree->subtree_vertices[chain[k].group]) y[v] = T * y[v];
      }
      if (!moved) break;
    }
    return y;
  }

 private:
  double step_;
  double max_substep_;
};

}  // namespace

std::unique_ptr<Simulator> MakeKinematicSimulator(double step, double max_substep) {
  return std::make_unique<KinematicSimulator>(step, max_substep);
}

}  // namespace gkplan
