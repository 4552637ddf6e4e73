// SPDX-License-Identifier: Apache-2.0
// Frames: every link frame is parallel to W at build time with its origin at
// the link's centre of mass, so joint axes and offsets are written in W
// coordinates of the build state. X_LV (vertex in its link) is constant.
#include "bullet/mechanism_world.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <LinearMath/btQuickprof.h>
#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/format.h"

namespace gkplan::bullet {
namespace {

constexpr double kAxisTolerance = 1e-6;  // [rad, m] modes of one edge share a joint within this
constexpr double kMinRadius = 0.05;      // [m] radius of gyration of a body with one vertex
constexpr int kCalmSteps = 10;           // consecutive slow steps that count as settled
constexpr int kSolverIterations = 30;

btVector3 ToBt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

/// The first mode of edge `e` whose joint moves (-1: every mode is rigid).
int ArticulatedMode(const GkGraph& graph, int e) {
  const auto& modes = graph.edges()[e].modes;
  for (std::size_t m = 0; m < modes.size(); ++m) {
    if (modes[m].joint.type != JointType::kRigid) return static_cast<int>(m);
  }
  return -1;
}

bool SameJoint(const Joint& a, const Joint& b) {
  if (a.type != b.type) return false;
  if (a.axis.cross(b.axis).norm() > kAxisTolerance) return false;
  if (a.type == JointType::kRevolute && (b.point - a.point).cross(a.axis).norm() > kAxisTolerance) return false;
  return true;
}

/// The group coordinate change allowed by every member's limits under the
/// given modes in state x: lo <= q + sigma dq <= hi for each member.
void GroupRange(const GkGraph& graph, const JointGroup& group, const std::vector<int>& modes, const State& x,
                double* lo, double* hi) {
  *lo = -std::numeric_limits<double>::infinity();
  *hi = std::numeric_limits<double>::infinity();
  for (const JointMember& m : group.members) {
    const Joint& joint = graph.JointOf(m.edge, modes[m.edge]);
    const double q = graph.JointCoordinate(m.edge, joint, x);
    const double a = (joint.lower - q) * m.sigma;
    const double b = (joint.upper - q) * m.sigma;
    *lo = std::max(*lo, std::min(a, b));
    *hi = std::min(*hi, std::max(a, b));
  }
}

/// Bullet's default profiler keeps global per-thread trees; the backend runs
/// on many threads and needs no profile.
void NoProfileEnter(const char*) {}
void NoProfileLeave() {}

}  // namespace

void CheckMechanism(const GkGraph& graph, const std::string& path) {
  for (std::size_t e = 0; e < graph.edges().size(); ++e) {
    const int first = ArticulatedMode(graph, static_cast<int>(e));
    if (first < 0) continue;
    const auto& modes = graph.edges()[e].modes;
    for (std::size_t m = static_cast<std::size_t>(first) + 1; m < modes.size(); ++m) {
      if (modes[m].joint.type == JointType::kRigid) continue;
      if (!SameJoint(modes[first].joint, modes[m].joint)) {
        throw InvalidArgument(Format(
            "{}.edges[{}].modes[{}].joint: a different joint from modes[{}].joint (expected every moving mode of "
            "an edge to share one joint type, axis and hinge line; only limits may differ in the Bullet backend)",
            path, e, m, first));
      }
    }
  }
}

struct MechanismWorld::Impl {
  const GkGraph* graph = nullptr;
  PhysicsSpec physics;
  State x;                         // current vertex poses
  BodyTree tree;                   // with every edge in its articulated mode
  std::vector<int> link_of_body;   // -1 for the fixed body
  std::vector<int> group_of_link;
  std::vector<int> body_of_link;
  std::vector<JointType> link_type;
  std::vector<int> link_of_vertex;            // -1: on the fixed body
  std::vector<Eigen::Isometry3d> X_LV;        // vertex in its link (or W for the fixed body)
  std::vector<int> modes;                     // active modes of the last evaluation
  std::vector<char> locked;
  double time = 0.0;

  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::vector<std::unique_ptr<btMultiBodyJointMotor>> friction;
  // Colliders that collide with nothing: Bullet solves a multibody's
  // constraints per simulation island, and islands are made of colliders.
  std::unique_ptr<btSphereShape> shape;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;

  ~Impl() {
    if (world) {
      for (auto& c : limits) world->removeMultiBodyConstraint(c.get());
      for (auto& c : friction) world->removeMultiBodyConstraint(c.get());
      for (auto& c : colliders) world->removeCollisionObject(c.get());
      world->removeMultiBody(body.get());
    }
  }

  int num_links() const { return static_cast<int>(group_of_link.size()); }

  Eigen::Isometry3d LinkPose(int link) const {
    const btMatrix3x3 R = body->localFrameToWorld(link, btMatrix3x3::getIdentity());
    const btVector3 p = body->localPosToWorld(link, btVector3(0, 0, 0));
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) X.linear()(r, c) = R[r][c];
    }
    X.translation() = ToEigen(p);
    return X;
  }

  void UpdateState() {
    std::vector<Eigen::Isometry3d> link_pose(static_cast<std::size_t>(num_links()));
    for (int l = 0; l < num_links(); ++l) link_pose[static_cast<std::size_t>(l)] = LinkPose(l);
    for (std::size_t v = 0; v < x.size(); ++v) {
      const int l = link_of_vertex[v];
      if (l >= 0) x[v] = link_pose[static_cast<std::size_t>(l)] * X_LV[v];
    }
  }

  /// Re-evaluates the modes in the current state and switches the limits of
  /// links whose modes changed: a link is locked at its current coordinate
  /// while any of its edges is in a rigid mode.
  void UpdateModes(bool force) {
    std::vector<int> now = graph->ActiveModes(x);
    if (!force && now == modes) return;
    modes = std::move(now);
    for (int l = 0; l < num_links(); ++l) {
      const JointGroup& group = tree.groups[static_cast<std::size_t>(group_of_link[static_cast<std::size_t>(l)])];
      bool rigid = false;
      for (const JointMember& m : group.members) {
        const Joint& joint = graph->JointOf(m.edge, modes[m.edge]);
        rigid = rigid || joint.type != group.type || joint.lower == joint.upper;
      }
      const double q = body->getJointPos(l);
      btMultiBodyJointLimitConstraint& limit = *limits[static_cast<std::size_t>(l)];
      if (rigid) {
        if (!locked[static_cast<std::size_t>(l)] || force) {
          limit.setLowerBound(q);
          limit.setUpperBound(q);
        }
      } else {
        double lo = 0.0, hi = 0.0;
        GroupRange(*graph, group, modes, x, &lo, &hi);
        limit.setLowerBound(q + std::min(lo, 0.0));
        limit.setUpperBound(q + std::max(hi, 0.0));
      }
      locked[static_cast<std::size_t>(l)] = rigid ? 1 : 0;
    }
  }
};

MechanismWorld::MechanismWorld(const GkGraph& graph, const State& x, const PhysicsSpec& physics)
    : impl_(std::make_unique<Impl>()) {
  CheckMechanism(graph, "mechanism");
  if (x.size() != graph.num_vertices()) {
    throw InvalidArgument(
        Format("x: {} poses (expected one per vertex, {})", x.size(), graph.num_vertices()));
  }
  Impl& w = *impl_;
  w.graph = &graph;
  w.physics = physics;
  w.x = x;
  const int num_edges = static_cast<int>(graph.edges().size());
  std::vector<int> articulated(static_cast<std::size_t>(num_edges));
  for (int e = 0; e < num_edges; ++e) articulated[static_cast<std::size_t>(e)] = ArticulatedMode(graph, e);
  BodyTreeResult result = graph.BuildBodyTree(x, articulated);
  if (result.error != TreeError::kNone) {
    throw InvalidArgument(
        "mechanism: its joints (every edge in its first moving mode) do not form a tree of bodies rooted at the "
        "fixed body in this state");
  }
  w.tree = std::move(result.tree);
  const BodyTree& tree = w.tree;

  // Links in breadth-first order from the fixed body, so parents come first.
  w.link_of_body.assign(static_cast<std::size_t>(tree.num_bodies), -1);
  std::vector<int> queue{tree.world_body};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    for (std::size_t g = 0; g < tree.groups.size(); ++g) {
      if (tree.groups[g].parent_body != queue[head]) continue;
      const int child = tree.groups[g].child_body;
      w.link_of_body[static_cast<std::size_t>(child)] = static_cast<int>(w.group_of_link.size());
      w.group_of_link.push_back(static_cast<int>(g));
      w.body_of_link.push_back(child);
      w.link_type.push_back(tree.groups[g].type);
      queue.push_back(child);
    }
  }

  // Centres of mass and the vertices' frames in their links.
  const std::size_t n = x.size();
  std::vector<Eigen::Vector3d> com(static_cast<std::size_t>(tree.num_bodies), Eigen::Vector3d::Zero());
  std::vector<int> count(static_cast<std::size_t>(tree.num_bodies), 0);
  for (std::size_t v = 0; v < n; ++v) {
    const int b = tree.body_of_vertex[v];
    com[static_cast<std::size_t>(b)] += x[v].translation();
    ++count[static_cast<std::size_t>(b)];
  }
  for (int b = 0; b < tree.num_bodies; ++b) {
    if (count[static_cast<std::size_t>(b)] > 0) com[static_cast<std::size_t>(b)] /= count[static_cast<std::size_t>(b)];
  }
  com[static_cast<std::size_t>(tree.world_body)] = Eigen::Vector3d::Zero();  // the base sits at the W origin
  std::vector<double> radius2(static_cast<std::size_t>(tree.num_bodies), 0.0);
  w.link_of_vertex.assign(n, -1);
  w.X_LV.assign(n, Eigen::Isometry3d::Identity());
  for (std::size_t v = 0; v < n; ++v) {
    const int b = tree.body_of_vertex[v];
    const int l = w.link_of_body[static_cast<std::size_t>(b)];
    w.link_of_vertex[v] = l;
    Eigen::Isometry3d X_WL = Eigen::Isometry3d::Identity();
    X_WL.translation() = com[static_cast<std::size_t>(b)];
    w.X_LV[v] = X_WL.inverse() * x[v];
    radius2[static_cast<std::size_t>(b)] += (x[v].translation() - com[static_cast<std::size_t>(b)]).squaredNorm();
  }
  if (w.group_of_link.empty()) return;  // nothing moves: no physics needed

  static const bool profiler_off = [] {
    btSetCustomEnterProfileZoneFunc(NoProfileEnter);
    btSetCustomLeaveProfileZoneFunc(NoProfileLeave);
    return true;
  }();
  (void)profiler_off;
  // Nothing collides (the limits stand in for contacts), so the collision
  // pools can be tiny; their default size (4096 each) is most of the cost of a
  // world otherwise.
  btDefaultCollisionConstructionInfo pools;
  pools.m_defaultMaxPersistentManifoldPoolSize = 4;
  pools.m_defaultMaxCollisionAlgorithmPoolSize = 4;  // and the broadphase below holds 16 proxies
  w.config = std::make_unique<btDefaultCollisionConfiguration>(pools);
  w.dispatcher = std::make_unique<btCollisionDispatcher>(w.config.get());
  w.broadphase = std::make_unique<btSimpleBroadphase>(/*maxProxies=*/16);
  w.solver = std::make_unique<btMultiBodyConstraintSolver>();
  w.world = std::make_unique<btMultiBodyDynamicsWorld>(w.dispatcher.get(), w.broadphase.get(), w.solver.get(),
                                                       w.config.get());
  w.world->setGravity(ToBt(physics.gravity));
  w.world->getSolverInfo().m_numIterations = kSolverIterations;

  const int links = w.num_links();
  w.body = std::make_unique<btMultiBody>(links, 1.0, btVector3(1, 1, 1), /*fixedBase=*/true, /*canSleep=*/false);
  w.body->setBaseWorldTransform(btTransform::getIdentity());
  w.body->setLinearDamping(0.0);
  w.body->setAngularDamping(0.0);
  w.body->setHasSelfCollision(false);
  const btQuaternion no_rotation(0, 0, 0, 1);
  for (int l = 0; l < links; ++l) {
    const JointGroup& group = tree.groups[static_cast<std::size_t>(w.group_of_link[static_cast<std::size_t>(l)])];
    const int b = w.body_of_link[static_cast<std::size_t>(l)];
    const int parent = w.link_of_body[static_cast<std::size_t>(group.parent_body)];
    const Eigen::Vector3d& c_child = com[static_cast<std::size_t>(b)];
    const Eigen::Vector3d& c_parent = com[static_cast<std::size_t>(group.parent_body)];
    const double mass = physics.body_mass;
    const double r2 = std::max(kMinRadius * kMinRadius, radius2[static_cast<std::size_t>(b)] /
                                                            std::max(1, count[static_cast<std::size_t>(b)]));
    const btVector3 inertia(mass * r2, mass * r2, mass * r2);
    const JointMember& rep = group.members[0];
    const Joint& joint = graph.JointOf(rep.edge, articulated[static_cast<std::size_t>(rep.edge)]);
    const Eigen::Isometry3d& X_WI = x[static_cast<std::size_t>(graph.edges()[rep.edge].from)];
    // A positive Bullet coordinate moves the child as a positive change of the
    // representative edge's coordinate does (kinematic backend: GroupMotion).
    const Eigen::Vector3d axis = group.sign * (X_WI.linear() * joint.axis);
    if (group.type == JointType::kPrismatic) {
      w.body->setupPrismatic(l, mass, inertia, parent, no_rotation, ToBt(axis), ToBt(c_child - c_parent),
                             btVector3(0, 0, 0), true);
    } else {
      const Eigen::Vector3d pivot = X_WI * joint.point;
      w.body->setupRevolute(l, mass, inertia, parent, no_rotation, ToBt(axis), ToBt(pivot - c_parent),
                            ToBt(c_child - pivot), true);
    }
  }
  w.body->finalizeMultiDof();
  w.world->addMultiBody(w.body.get());
  w.shape = std::make_unique<btSphereShape>(0.01);
  for (int l = 0; l < links; ++l) {
    auto collider = std::make_unique<btMultiBodyLinkCollider>(w.body.get(), l);
    collider->setCollisionShape(w.shape.get());
    btTransform X_WL = btTransform::getIdentity();
    X_WL.setOrigin(ToBt(com[static_cast<std::size_t>(w.body_of_link[static_cast<std::size_t>(l)])]));
    collider->setWorldTransform(X_WL);
    collider->setActivationState(DISABLE_DEACTIVATION);
    w.world->addCollisionObject(collider.get(), btBroadphaseProxy::DefaultFilter, 0);
    w.body->getLink(l).m_collider = collider.get();
    w.colliders.push_back(std::move(collider));
  }
  for (int l = 0; l < links; ++l) {
    w.limits.push_back(std::make_unique<btMultiBodyJointLimitConstraint>(w.body.get(), l, 0.0, 0.0));
    const JointPhysics& jp = w.link_type[static_cast<std::size_t>(l)] == JointType::kPrismatic ? physics.prismatic
                                                                                              : physics.revolute;
    // Coulomb friction: a motor holding zero velocity with at most
    // friction × dt of impulse per step.
    w.friction.push_back(
        std::make_unique<btMultiBodyJointMotor>(w.body.get(), l, 0.0, jp.friction * physics.time_step));
    w.limits.back()->finalizeMultiDof();
    w.friction.back()->finalizeMultiDof();
    w.world->addMultiBodyConstraint(w.limits.back().get());
    if (jp.friction > 0.0) w.world->addMultiBodyConstraint(w.friction.back().get());
  }
  w.locked.assign(static_cast<std::size_t>(links), 0);
  w.UpdateModes(/*force=*/true);
}

MechanismWorld::~MechanismWorld() = default;
MechanismWorld::MechanismWorld(MechanismWorld&&) noexcept = default;
MechanismWorld& MechanismWorld::operator=(MechanismWorld&&) noexcept = default;

const State& MechanismWorld::state() const { return impl_->x; }
int MechanismWorld::num_links() const { return impl_->num_links(); }
double MechanismWorld::time() const { return impl_->time; }

std::vector<double> MechanismWorld::joint_positions() const {
  std::vector<double> q;
  for (int l = 0; l < impl_->num_links(); ++l) q.push_back(impl_->body->getJointPos(l));
  return q;
}

PushResult MechanismWorld::Push(int vertex, const Eigen::Vector3d& force, double step) {
  Impl& w = *impl_;
  PushResult out;
  const auto v = static_cast<std::size_t>(vertex);
  const int link = w.link_of_vertex[v];
  const PhysicsSpec& ph = w.physics;
  const Eigen::Vector3d set_point = w.x[v].translation() + step * force;
  out.set_point = set_point;
  if (link < 0 || force.squaredNorm() == 0.0 || step == 0.0) {
    // Nothing can move: the hand stretches its spring all the way.
    out.hand_force = ph.hand_stiffness * step * force;
    out.released = ph.grasp_break_force > 0.0 && out.hand_force.norm() > ph.grasp_break_force;
    out.state = w.x;
    out.X_WG = w.x[v];
    return out;
  }
  const double dt = ph.time_step;
  const int max_steps = std::max(1, static_cast<int>(std::ceil(ph.max_settle_time / dt - 1e-9)));
  const bool dynamic_modes = w.graph->state_dependent();
  State previous = w.x;
  bool holding = true;
  int calm = 0;
  out.settled = false;
  for (int s = 0; s < max_steps; ++s) {
    const Eigen::Vector3d p = w.x[v].translation();
    const Eigen::Vector3d p_dot = s == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d((p - previous[v].translation()) / dt);
    Eigen::Vector3d hand = ph.hand_stiffness * (set_point - p) - ph.hand_damping * p_dot;
    if (holding && ph.grasp_break_force > 0.0 && hand.norm() > ph.grasp_break_force) {
      holding = false;
      out.released = true;
    }
    if (!holding) hand.setZero();
    out.hand_force = hand;
    if (holding) {
      const Eigen::Vector3d com = w.LinkPose(link).translation();
      w.body->addLinkForce(link, ToBt(hand));
      w.body->addLinkTorque(link, ToBt((p - com).cross(hand)));
    }
    for (int l = 0; l < w.num_links(); ++l) {
      const JointPhysics& jp = w.link_type[static_cast<std::size_t>(l)] == JointType::kPrismatic ? ph.prismatic
                                                                                                : ph.revolute;
      w.body->addJointTorque(l, -jp.damping * w.body->getJointVel(l));
    }
    w.world->stepSimulation(dt, 0, dt);
    w.time += dt;
    ++out.steps;
    previous = w.x;
    w.UpdateState();
    bool finite = true;
    for (const Eigen::Isometry3d& X : w.x) finite = finite && X.matrix().allFinite();
    if (!finite) {
      // Validated physics keeps the integration stable; should it still blow
      // up, report the last sound state as unsettled rather than NaN.
      w.x = previous;
      break;
    }
    if (dynamic_modes) w.UpdateModes(/*force=*/false);
    double speed2 = 0.0;
    for (std::size_t k = 0; k < w.x.size(); ++k) {
      speed2 = std::max(speed2, (w.x[k].translation() - previous[k].translation()).squaredNorm());
    }
    calm = std::sqrt(speed2) / dt < ph.settle_speed ? calm + 1 : 0;
    if (calm >= kCalmSteps) {
      out.settled = true;
      break;
    }
  }
  out.state = w.x;
  out.X_WG = w.x[v];
  return out;
}

namespace {

class BulletSimulator final : public Simulator {
 public:
  BulletSimulator(double step, const PhysicsSpec& physics) : step_(step), physics_(physics) {}

  void StepInto(const GkGraph& graph, const State& x, int vertex, const Eigen::Vector3d& force,
                State* y) const override {
    if (force.squaredNorm() == 0.0) {
      *y = x;
      return;
    }
    try {
      MechanismWorld world(graph, x, physics_);
      *y = world.Push(vertex, force, step_).state;
    } catch (const InvalidArgument&) {
      // CheckGraph vetted the graph; what is left is a state whose joints form
      // no tree of bodies, which cannot move consistently.
      *y = x;
    }
  }

  void CheckGraph(const GkGraph& graph, const std::string& path) const override { CheckMechanism(graph, path); }

 private:
  double step_;
  PhysicsSpec physics_;
};

}  // namespace

std::unique_ptr<Simulator> MakeBulletSimulator(double step, const PhysicsSpec& physics) {
  return std::make_unique<BulletSimulator>(step, physics);
}

void RegisterBulletBackend(const PhysicsSpec& physics) {
  RegisterSimulatorBackend(SimBackend::kBullet, [physics](const SimulatorSettings& settings) {
    return MakeBulletSimulator(settings.step, physics);
  });
}

}  // namespace gkplan::bullet
