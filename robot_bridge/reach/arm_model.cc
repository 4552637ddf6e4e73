// SPDX-License-Identifier: Apache-2.0
// ArmModel (robot_bridge/reach/arm_model.h): urdfdom reads the file,
// kdl_parser builds the KDL tree, KDL's LMA solver does the inverse
// kinematics; everything KDL stays in this file.
#include "robot_bridge/reach/arm_model.h"

#include <console_bridge/console.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <sstream>
#include <utility>

#include "core/gkgraph/types.h"
#include "core/util/format.h"

namespace gkplan::reach {

struct ArmModel::Chain {
  std::string urdf_path;
  std::string base_link;
  std::string tip_link;
  KDL::Chain kdl;
  std::vector<ArmJoint> joints;
  Eigen::Vector3d p_B_first_joint = Eigen::Vector3d::Zero();  ///< [m] in the base link's frame
  double reach_bound = std::numeric_limits<double>::infinity();  ///< [m]
};

namespace {

constexpr double kLimitSlack = 1e-9;       // [rad or m] rounding allowed at a joint limit
constexpr double kRotationCheck = 1e-6;    // largest |RᵀR − I| entry accepted as a rotation
constexpr double kLmaEps = 1e-3;           // KDL LMA stop: weighted error norm, per unit of position tolerance
constexpr double kLmaEpsJoints = 1e-15;    // KDL LMA stop: joint increment [rad]
constexpr double kPi = 3.14159265358979323846;

// "+ 0.0" prints −0 as 0.
std::string Vec(const Eigen::Vector3d& v) { return Format("({}, {}, {})", v.x() + 0.0, v.y() + 0.0, v.z() + 0.0); }

/// Roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) [rad], the URDF convention.
Eigen::Vector3d Rpy(const Eigen::Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)), std::atan2(R(1, 0), R(0, 0))};
}

std::string PoseText(const Eigen::Isometry3d& X) {
  return Format("p_W = {} m, rpy = {} rad", Vec(X.translation()), Vec(Rpy(X.linear())));
}

/// Throws unless X is finite with an orthonormal, right-handed rotation.
void CheckPose(const Eigen::Isometry3d& X, std::string_view field) {
  if (!X.matrix().allFinite()) {
    throw InvalidArgument(Format("{}: not finite (translation {})", field, Vec(X.translation())));
  }
  const double off = (X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > kRotationCheck || X.linear().determinant() < 0) {
    throw InvalidArgument(Format("{}: rotation is not orthonormal and right-handed (|RᵀR − I| = {}, det = {})", field,
                                 off, X.linear().determinant()));
  }
}

KDL::Frame ToKdl(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d& R = X.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    KDL::Vector(X.translation().x(), X.translation().y(), X.translation().z()));
}

Eigen::Isometry3d FromKdl(const KDL::Frame& F) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = F.M(r, c);
    X.translation()(r) = F.p(r);
  }
  return X;
}

/// urdfdom reports why a file does not parse through console_bridge; this
/// catches those lines while one parse runs, so the exception can carry them.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() {
    Mutex().lock();
    console_bridge::useOutputHandler(this);
  }
  ~CapturedLog() override {
    console_bridge::restorePreviousOutputHandler();
    Mutex().unlock();
  }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) text_ += (text_.empty() ? "" : "; ") + text;
  }
  const std::string& text() const { return text_; }

 private:
  // The output handler is process-wide: one capture at a time.
  static std::mutex& Mutex() {
    static std::mutex m;
    return m;
  }
  std::string text_;
};

std::string LinkNames(const urdf::ModelInterface& model) {
  std::string out;
  for (const auto& [name, link] : model.links_) out += (out.empty() ? "" : ", ") + name;
  return out;
}

std::string JointNames(const std::vector<ArmJoint>& joints) {
  std::string out;
  for (const ArmJoint& j : joints) out += (out.empty() ? "" : ", ") + j.name;
  return out.empty() ? "none" : out;
}

urdf::ModelInterfaceSharedPtr ReadUrdf(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw InvalidArgument(Format("urdf_path: '{}' does not exist", path));
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InvalidArgument(Format("urdf_path: '{}' is not a regular file", path));
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream xml;
  xml << in.rdbuf();
  if (!in) throw InvalidArgument(Format("urdf_path: '{}' could not be read", path));
  urdf::ModelInterfaceSharedPtr model;
  std::string why;
  {
    CapturedLog log;
    model = urdf::parseURDF(xml.str());
    why = log.text();
  }
  if (!model) {
    throw InvalidArgument(
        Format("urdf_path: '{}' is not a valid URDF: {}", path, why.empty() ? "urdfdom rejected it" : why));
  }
  return model;
}

/// The moving joints from base_link down to tip_link, with their URDF limits,
/// in chain order. Throws for a joint type the chain cannot carry.
std::vector<ArmJoint> PathJoints(const urdf::ModelInterface& model, const std::string& path,
                                 const std::string& base_link, const std::string& tip_link) {
  std::vector<ArmJoint> joints;
  urdf::LinkConstSharedPtr link = model.getLink(tip_link);
  while (link && link->name != base_link) {
    const urdf::JointConstSharedPtr& j = link->parent_joint;
    if (!j) {
      throw InvalidArgument(Format("tip_link: '{}' is not below base_link '{}' in '{}' (its root is '{}')", tip_link,
                                   base_link, path, link->name));
    }
    ArmJoint a;
    a.name = j->name;
    switch (j->type) {
      case urdf::Joint::FIXED: break;
      case urdf::Joint::CONTINUOUS:
        a.type = ArmJointType::kContinuous;
        a.lower = -std::numeric_limits<double>::infinity();
        a.upper = std::numeric_limits<double>::infinity();
        joints.push_back(a);
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::PRISMATIC:
        a.type = j->type == urdf::Joint::REVOLUTE ? ArmJointType::kRevolute : ArmJointType::kPrismatic;
        if (!j->limits || !(j->limits->lower <= j->limits->upper)) {
          throw InvalidArgument(Format("urdf_path: '{}': joint '{}' has no valid <limit lower upper> (expected lower "
                                       "<= upper)",
                                       path, j->name));
        }
        a.lower = j->limits->lower;
        a.upper = j->limits->upper;
        joints.push_back(a);
        break;
      default:
        throw InvalidArgument(Format("urdf_path: '{}': joint '{}' between '{}' and '{}' is floating or planar; an arm "
                                     "chain takes revolute, continuous, prismatic and fixed joints",
                                     path, j->name, j->parent_link_name, j->child_link_name));
    }
    link = model.getLink(j->parent_link_name);
  }
  std::reverse(joints.begin(), joints.end());
  return joints;
}

/// p_B of each moving joint's origin and of the tip at q = 0; the distances
/// between consecutive ones do not change with q for revolute joints (both
/// points are fixed in the link between them), so their sum bounds the reach.
void MeasureChain(ArmModel::Chain& c) {
  KDL::Frame T = KDL::Frame::Identity();
  std::vector<Eigen::Vector3d> points;
  bool prismatic = false;
  for (const KDL::Segment& s : c.kdl.segments) {
    const KDL::Joint& j = s.getJoint();
    if (j.getType() != KDL::Joint::None) {
      const KDL::Vector o = T * j.JointOrigin();
      points.emplace_back(o.x(), o.y(), o.z());
      prismatic = prismatic || j.getType() == KDL::Joint::TransAxis || j.getType() == KDL::Joint::TransX ||
                  j.getType() == KDL::Joint::TransY || j.getType() == KDL::Joint::TransZ;
    }
    T = T * s.pose(0.0);
  }
  points.emplace_back(T.p.x(), T.p.y(), T.p.z());
  c.p_B_first_joint = points.front();
  double sum = 0.0;
  for (std::size_t k = 1; k < points.size(); ++k) sum += (points[k] - points[k - 1]).norm();
  c.reach_bound = prismatic ? std::numeric_limits<double>::infinity() : sum;
}

double AngleBetween(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

/// Uniform in [0, 1) from the top 53 bits (portable across standard libraries).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Brings revolute angles into their range by whole turns, preferring the turn
/// nearest `ref` (the seed) so consecutive solutions stay close.
void WrapAngles(const std::vector<ArmJoint>& joints, const Eigen::VectorXd& ref, Eigen::VectorXd& q) {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const ArmJoint& j = joints[i];
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    if (j.type == ArmJointType::kPrismatic) continue;
    if (j.type == ArmJointType::kContinuous) {
      q(k) -= 2 * kPi * std::round((q(k) - ref(k)) / (2 * kPi));
      continue;
    }
    if (q(k) >= j.lower - kLimitSlack && q(k) <= j.upper + kLimitSlack) continue;
    // The turns that land inside [lower, upper], if any; the one nearest ref.
    const double first = std::ceil((j.lower - kLimitSlack - q(k)) / (2 * kPi));
    const double last = std::floor((j.upper + kLimitSlack - q(k)) / (2 * kPi));
    if (first > last) continue;
    double best = q(k) + 2 * kPi * first;
    for (double n = first + 1; n <= last; ++n) {
      const double v = q(k) + 2 * kPi * n;
      if (std::abs(v - ref(k)) < std::abs(best - ref(k))) best = v;
    }
    q(k) = best;
  }
}

/// The first joint outside its limits, or -1.
int FirstOutOfLimits(const std::vector<ArmJoint>& joints, const Eigen::VectorXd& q) {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const double v = q(static_cast<Eigen::Index>(i));
    if (v < joints[i].lower - kLimitSlack || v > joints[i].upper + kLimitSlack) return static_cast<int>(i);
  }
  return -1;
}

std::string ToleranceText(const IkOptions& o) {
  if (o.orientation == OrientationMode::kPositionOnly) {
    return Format("tolerance {} mm, orientation free", o.position_tolerance * 1e3);
  }
  return Format("tolerance {} mm, {} deg", o.position_tolerance * 1e3, o.orientation_tolerance * 180.0 / kPi);
}

}  // namespace

std::string_view OrientationModeName(OrientationMode mode) {
  return mode == OrientationMode::kFull ? "full" : "position-only";
}

OrientationMode ParseOrientationMode(std::string_view text, std::string_view field) {
  if (text == "full") return OrientationMode::kFull;
  if (text == "position-only") return OrientationMode::kPositionOnly;
  throw InvalidArgument(Format("{}: '{}' is not an orientation mode (expected 'full' or 'position-only')", field, text));
}

void ValidateIkOptions(const IkOptions& o) {
  if (!(o.position_tolerance > 0)) {
    throw InvalidArgument(Format("options.position_tolerance: {} m, expected > 0", o.position_tolerance));
  }
  if (!(o.orientation_tolerance > 0)) {
    throw InvalidArgument(Format("options.orientation_tolerance: {} rad, expected > 0", o.orientation_tolerance));
  }
  if (o.random_seeds < 0) throw InvalidArgument(Format("options.random_seeds: {}, expected >= 0", o.random_seeds));
  if (o.max_iterations <= 0) {
    throw InvalidArgument(Format("options.max_iterations: {}, expected > 0", o.max_iterations));
  }
}

ArmModel::ArmModel(std::shared_ptr<const Chain> chain, const Eigen::Isometry3d& X_W_base)
    : chain_(std::move(chain)), X_W_base_(X_W_base) {}

ArmModel ArmModel::Load(const std::string& urdf_path, const std::string& base_link, const std::string& tip_link,
                        const Eigen::Isometry3d& X_W_base, int expected_joints) {
  CheckPose(X_W_base, "X_W_base");
  if (expected_joints <= 0) throw InvalidArgument(Format("expected_joints: {}, expected > 0", expected_joints));
  const urdf::ModelInterfaceSharedPtr model = ReadUrdf(urdf_path);
  if (!model->getLink(base_link)) {
    throw InvalidArgument(
        Format("base_link: no link '{}' in '{}' (links: {})", base_link, urdf_path, LinkNames(*model)));
  }
  if (!model->getLink(tip_link)) {
    throw InvalidArgument(Format("tip_link: no link '{}' in '{}' (links: {})", tip_link, urdf_path, LinkNames(*model)));
  }
  auto chain = std::make_shared<Chain>();
  chain->urdf_path = urdf_path;
  chain->base_link = base_link;
  chain->tip_link = tip_link;
  chain->joints = PathJoints(*model, urdf_path, base_link, tip_link);
  if (static_cast<int>(chain->joints.size()) != expected_joints) {
    throw InvalidArgument(Format("base_link, tip_link: the chain '{}' -> '{}' in '{}' has {} moving joints ({}), "
                                 "expected {}",
                                 base_link, tip_link, urdf_path, chain->joints.size(), JointNames(chain->joints),
                                 expected_joints));
  }
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*model, tree)) {
    throw InvalidArgument(Format("urdf_path: '{}': kdl_parser could not build a kinematic tree from it", urdf_path));
  }
  if (!tree.getChain(base_link, tip_link, chain->kdl)) {
    throw InvalidArgument(
        Format("base_link, tip_link: KDL found no chain '{}' -> '{}' in '{}'", base_link, tip_link, urdf_path));
  }
  // kdl_parser and the URDF walk above must agree joint for joint; they read
  // the same model, so a mismatch is a bug here, not bad input.
  std::size_t k = 0;
  for (const KDL::Segment& s : chain->kdl.segments) {
    if (s.getJoint().getType() == KDL::Joint::None) continue;
    if (k >= chain->joints.size() || s.getJoint().getName() != chain->joints[k].name) std::abort();
    ++k;
  }
  if (k != chain->joints.size()) std::abort();
  MeasureChain(*chain);
  return ArmModel(std::move(chain), X_W_base);
}

ArmModel ArmModel::MovedTo(const Eigen::Isometry3d& X_W_base) const {
  CheckPose(X_W_base, "X_W_base");
  return ArmModel(chain_, X_W_base);
}

int ArmModel::num_joints() const { return static_cast<int>(chain_->joints.size()); }
const std::vector<ArmJoint>& ArmModel::joints() const { return chain_->joints; }
const std::string& ArmModel::urdf_path() const { return chain_->urdf_path; }
const std::string& ArmModel::base_link() const { return chain_->base_link; }
const std::string& ArmModel::tip_link() const { return chain_->tip_link; }
Eigen::Vector3d ArmModel::p_W_first_joint() const { return X_W_base_ * chain_->p_B_first_joint; }
double ArmModel::reach_bound() const { return chain_->reach_bound; }

bool ArmModel::WithinLimits(const Eigen::VectorXd& q) const {
  return q.size() == num_joints() && FirstOutOfLimits(chain_->joints, q) < 0;
}

Eigen::Isometry3d ArmModel::CalcTipPose(const Eigen::VectorXd& q) const {
  if (q.size() != num_joints()) {
    throw InvalidArgument(Format("q: {} joint values, expected {} ({})", q.size(), num_joints(),
                                 JointNames(chain_->joints)));
  }
  if (!q.allFinite()) throw InvalidArgument("q: not finite");
  KDL::ChainFkSolverPos_recursive fk(chain_->kdl);
  KDL::JntArray jq(static_cast<unsigned int>(q.size()));
  jq.data = q;
  KDL::Frame F;
  if (fk.JntToCart(jq, F) < 0) std::abort();  // sizes checked above; KDL fails on nothing else
  return X_W_base_ * FromKdl(F);
}

Reach ArmModel::Solve(const Eigen::Isometry3d& X_W_hand, const Seed& seed, const IkOptions& options) const {
  CheckPose(X_W_hand, "X_W_hand");
  ValidateIkOptions(options);
  const int n = num_joints();
  if (seed.q.size() != 0 && seed.q.size() != n) {
    throw InvalidArgument(Format("seed.q: {} joint values, expected {} or none", seed.q.size(), n));
  }
  if (seed.q.size() != 0 && !seed.q.allFinite()) throw InvalidArgument("seed.q: not finite");
  const std::vector<ArmJoint>& joints = chain_->joints;
  const bool full = options.orientation == OrientationMode::kFull;

  Reach reach;
  reach.position_error = std::numeric_limits<double>::infinity();
  reach.orientation_error = std::numeric_limits<double>::infinity();
  const std::string pose = PoseText(X_W_hand);
  const double distance = (X_W_hand.translation() - p_W_first_joint()).norm();
  if (distance > chain_->reach_bound + options.position_tolerance) {
    reach.message = Format("unreachable: hand at {} is {} m from {} at p_W = {} m; the arm reaches at most {} m", pose,
                           distance, joints.front().name, Vec(p_W_first_joint()), chain_->reach_bound);
    return reach;
  }

  // The orientation's weight makes its tolerance count as much as the
  // position's: errors at the two tolerances weigh the same in LMA's norm.
  Eigen::Matrix<double, 6, 1> L;
  const double w = full ? options.position_tolerance / options.orientation_tolerance : 0.0;
  L << 1.0, 1.0, 1.0, w, w, w;
  KDL::ChainIkSolverPos_LMA lma(chain_->kdl, L, kLmaEps * options.position_tolerance, options.max_iterations,
                                kLmaEpsJoints);
  const KDL::Frame target = ToKdl(X_W_base_.inverse() * X_W_hand);

  // Seeds: the caller's, the middle of the ranges, then random ones.
  std::vector<Eigen::VectorXd> seeds;
  if (seed.q.size() == n) seeds.push_back(seed.q);
  Eigen::VectorXd mid(n);
  for (int i = 0; i < n; ++i) {
    const ArmJoint& j = joints[static_cast<std::size_t>(i)];
    mid(i) = j.type == ArmJointType::kContinuous ? 0.0 : (j.lower + j.upper) / 2;
  }
  seeds.push_back(mid);
  std::mt19937_64 rng(options.rng_seed);
  for (int s = 0; s < options.random_seeds; ++s) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) {
      const ArmJoint& j = joints[static_cast<std::size_t>(i)];
      const double lo = j.type == ArmJointType::kContinuous ? -kPi : j.lower;
      const double hi = j.type == ArmJointType::kContinuous ? kPi : j.upper;
      q(i) = lo + (hi - lo) * Uniform01(rng);
    }
    seeds.push_back(std::move(q));
  }

  // The best solution within the limits, and whether some solution met the
  // tolerances only outside them (which joint, at what value).
  double best_score = std::numeric_limits<double>::infinity();
  int outside_joint = -1;
  double outside_value = 0.0;
  KDL::JntArray q_init(static_cast<unsigned int>(n));
  KDL::JntArray q_out(static_cast<unsigned int>(n));
  for (const Eigen::VectorXd& s : seeds) {
    ++reach.attempts;
    q_init.data = s;
    lma.CartToJnt(q_init, target, q_out);  // the outcome is judged below, whatever LMA's code
    Eigen::VectorXd q = q_out.data;
    if (!q.allFinite()) continue;
    WrapAngles(joints, s, q);
    const Eigen::Isometry3d X_W_tip = CalcTipPose(q);
    const double e_p = (X_W_tip.translation() - X_W_hand.translation()).norm();
    const double e_r = AngleBetween(X_W_tip.linear(), X_W_hand.linear());
    const bool close = e_p <= options.position_tolerance && (!full || e_r <= options.orientation_tolerance);
    // LMA knows no limits: a solution outside them is one the arm cannot take.
    // (Re-solving from it clamped into the limits was tried: it returned to
    // the same solution; a fresh seed is what finds another branch.)
    const int out = FirstOutOfLimits(joints, q);
    if (out >= 0) {
      if (close && outside_joint < 0) {
        outside_joint = out;
        outside_value = q(out);
      }
      continue;
    }
    const double score = e_p / options.position_tolerance + (full ? e_r / options.orientation_tolerance : 0.0);
    if (score < best_score) {
      best_score = score;
      reach.q = q;
      reach.position_error = e_p;
      reach.orientation_error = e_r;
    }
    if (close) {
      reach.reachable = true;
      reach.message = Format("reachable: hand at {}; position error {} mm, orientation error {} deg ({}; seed {} of {})",
                             pose, e_p * 1e3, e_r * 180.0 / kPi, OrientationModeName(options.orientation),
                             reach.attempts, seeds.size());
      return reach;
    }
  }

  if (outside_joint >= 0) {
    const ArmJoint& j = joints[static_cast<std::size_t>(outside_joint)];
    reach.message = Format("unreachable: hand at {}: the only solutions found put {} at {}, outside its limits [{}, {}] "
                           "({} seeds, {})",
                           pose, j.name, outside_value, j.lower, j.upper, reach.attempts, ToleranceText(options));
  } else if (reach.q.size() == n) {
    reach.message = Format("unreachable: hand at {}: no joint vector within the limits reaches it after {} seeds; best "
                           "position error {} mm, orientation error {} deg ({})",
                           pose, reach.attempts, reach.position_error * 1e3, reach.orientation_error * 180.0 / kPi,
                           ToleranceText(options));
  } else {
    reach.message = Format("unreachable: hand at {}: no joint vector within the limits found after {} seeds ({})", pose,
                           reach.attempts, ToleranceText(options));
  }
  return reach;
}

}  // namespace gkplan::reach
