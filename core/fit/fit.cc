// SPDX-License-Identifier: Apache-2.0
// Articulation model fitting (docs/fit.md). Frames: F the fixed body, V the
// moving vertex; every position is p_FV [m].
#include "core/fit/fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <sstream>

#include "core/util/format.h"

namespace gkplan::fit {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A model hypothesis: what each model needs to compute residuals.
struct Hypothesis {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      // rigid: the position; prismatic: on the line; revolute: centre
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // prismatic: along; revolute: the normal
  double radius = 0.0;
};

double Residual(ModelType type, const Hypothesis& h, const Eigen::Vector3d& p) {
  const Eigen::Vector3d v = p - h.point;
  switch (type) {
    case ModelType::kRigid: return v.norm();
    case ModelType::kPrismatic: return (v - v.dot(h.direction) * h.direction).norm();
    case ModelType::kRevolute: {
      const double along = v.dot(h.direction);
      const double rho = (v - along * h.direction).norm();
      return std::hypot(rho - h.radius, along);
    }
  }
  return kInf;
}

/// Dimensions of the residual the Gaussian is over (the latent coordinate
/// takes up one for the articulated models).
int ResidualDims(ModelType type) { return type == ModelType::kRigid ? 3 : 2; }
/// The free parameters of the path (the noise adds one more, orientation two).
int PathParameters(ModelType type) {
  switch (type) {
    case ModelType::kRigid: return 3;
    case ModelType::kPrismatic: return 4;
    case ModelType::kRevolute: return 6;
  }
  return 0;
}
int MinimalSample(ModelType type) {
  switch (type) {
    case ModelType::kRigid: return 1;
    case ModelType::kPrismatic: return 2;
    case ModelType::kRevolute: return 3;
  }
  return 1;
}

double Median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The circle through three points; false when they are (nearly) collinear.
bool CircleThrough(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, Hypothesis* h) {
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const Eigen::Vector3d n = ab.cross(ac);
  const double n2 = n.squaredNorm();
  if (n2 <= 1e-12 * ab.squaredNorm() * ac.squaredNorm() || n2 <= 1e-30) return false;
  const Eigen::Vector3d centre = a + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) / (2.0 * n2);
  h->point = centre;
  h->direction = n.normalized();
  h->radius = (a - centre).norm();
  return std::isfinite(h->radius);
}

/// The revolute axis that turns pose i into pose j; false when they hardly rotate.
bool AxisBetween(const Eigen::Vector3d& pi, const Eigen::Quaterniond& qi, const Eigen::Vector3d& pj,
                 const Eigen::Quaterniond& qj, Hypothesis* h) {
  const Eigen::AngleAxisd rel(qj * qi.conjugate());
  if (std::abs(rel.angle()) < 0.035) return false;
  const Eigen::Matrix3d R = rel.toRotationMatrix();
  const Eigen::Vector3d n = rel.axis();
  Eigen::Vector3d c = (Eigen::Matrix3d::Identity() - R).completeOrthogonalDecomposition().solve(pj - R * pi);
  c += n * n.dot(pi - c);
  h->point = c;
  h->direction = n;
  h->radius = (pi - c).norm();
  return c.allFinite();
}

/// The principal axes of a point set: mean, eigenvectors by ascending eigenvalue.
void Principal(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d* mean, Eigen::Matrix3d* axes,
               Eigen::Vector3d* values) {
  *mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) *mean += p;
  *mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - *mean) * (p - *mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  *axes = eig.eigenvectors();
  *values = eig.eigenvalues();
}

/// The algebraic (Kåsa) circle of the points projected on the plane through
/// their mean with normal n; false when it is degenerate.
bool KasaInPlane(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& n, Hypothesis* h) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  const Eigen::Vector3d e1 = n.unitOrthogonal();
  const Eigen::Vector3d e2 = n.cross(e1);
  Eigen::MatrixXd A(pts.size(), 3);
  Eigen::VectorXd b(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double u = (pts[i] - mean).dot(e1);
    const double v = (pts[i] - mean).dot(e2);
    A.row(static_cast<Eigen::Index>(i)) << 2.0 * u, 2.0 * v, 1.0;
    b(static_cast<Eigen::Index>(i)) = u * u + v * v;
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  const double r2 = s(2) + s(0) * s(0) + s(1) * s(1);
  if (!s.allFinite() || !(r2 > 0.0)) return false;
  h->point = mean + s(0) * e1 + s(1) * e2;
  h->direction = n;
  h->radius = std::sqrt(r2);
  return true;
}

/// The rotation axis common to the orientations (relative to the first),
/// each weighted by its angle and turned to agree with `hint`; false when
/// they hardly turn.
bool RotationAxis(const std::vector<Eigen::Quaterniond>& q, const Eigen::Vector3d& hint, Eigen::Vector3d* axis) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double turned = 0.0;
  for (const auto& r : q) {
    const Eigen::AngleAxisd rel(r * q.front().conjugate());
    const Eigen::Vector3d w = rel.angle() * rel.axis();
    sum += w.dot(hint) < 0.0 ? Eigen::Vector3d(-w) : w;
    turned = std::max(turned, std::abs(rel.angle()));
  }
  if (turned < 0.1 || sum.norm() < 1e-9) return false;
  *axis = sum.normalized();
  return true;
}

/// Least squares on the inliers: PCA line; for a circle the best plane, the
/// algebraic (Kåsa) circle in it, then Gauss–Newton on the geometric residual.
Hypothesis Refine(ModelType type, const std::vector<Eigen::Vector3d>& pts, const Hypothesis& start) {
  Eigen::Vector3d mean;
  Eigen::Matrix3d axes;
  Eigen::Vector3d values;
  Principal(pts, &mean, &axes, &values);
  Hypothesis h = start;
  if (type == ModelType::kRigid) {
    h.point = mean;
    return h;
  }
  if (type == ModelType::kPrismatic) {
    if (pts.size() < 2) return h;
    h.point = mean;
    h.direction = axes.col(2);
    return h;
  }
  if (pts.size() < 3 || values(1) <= 1e-12 * std::max(values(2), 1e-30)) return h;  // collinear: keep the sample's
  Eigen::Vector3d n = axes.col(0);
  if (n.dot(start.direction) < 0.0) n = -n;
  if (!KasaInPlane(pts, n, &h)) h = start;
  // Gauss–Newton (damped) on the geometric residuals (rho - r, along) over
  // centre, two tilts of the normal and radius, with a numeric Jacobian.
  auto residuals = [&](const Eigen::Matrix<double, 6, 1>& x, const Eigen::Vector3d& n0, const Eigen::Vector3d& t1,
                       const Eigen::Vector3d& t2) {
    const Eigen::Vector3d c = x.head<3>();
    const Eigen::Vector3d nn = (n0 + x(3) * t1 + x(4) * t2).normalized();
    Eigen::VectorXd r(2 * pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3d v = pts[i] - c;
      const double along = v.dot(nn);
      r(static_cast<Eigen::Index>(2 * i)) = (v - along * nn).norm() - x(5);
      r(static_cast<Eigen::Index>(2 * i + 1)) = along;
    }
    return r;
  };
  double lambda = 1e-3;
  for (int iter = 0; iter < 30; ++iter) {
    const Eigen::Vector3d n0 = h.direction;
    const Eigen::Vector3d t1 = n0.unitOrthogonal();
    const Eigen::Vector3d t2 = n0.cross(t1);
    Eigen::Matrix<double, 6, 1> x;
    x << h.point, 0.0, 0.0, h.radius;
    const Eigen::VectorXd r0 = residuals(x, n0, t1, t2);
    Eigen::MatrixXd J(r0.size(), 6);
    const double scale = std::max(h.radius, 1e-3);
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> xk = x;
      const double d = (k == 3 || k == 4) ? 1e-7 : 1e-7 * scale;
      xk(k) += d;
      J.col(k) = (residuals(xk, n0, t1, t2) - r0) / d;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r0;
    Eigen::MatrixXd H = JtJ;
    H.diagonal() += lambda * (JtJ.diagonal().array() + 1e-12).matrix();
    const Eigen::VectorXd dx = H.ldlt().solve(-g);
    if (!dx.allFinite()) break;
    const Eigen::Matrix<double, 6, 1> x1 = x + dx;
    const Eigen::VectorXd r1 = residuals(x1, n0, t1, t2);
    if (r1.squaredNorm() < r0.squaredNorm()) {
      h.point = x1.head<3>();
      h.direction = (n0 + x1(3) * t1 + x1(4) * t2).normalized();
      h.radius = std::abs(x1(5));
      lambda = std::max(lambda * 0.3, 1e-9);
      if (dx.norm() < 1e-12 * scale) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  return h;
}

/// Mean rotation (the normalised sum of sign-aligned quaternions).
Eigen::Quaterniond MeanRotation(const std::vector<Eigen::Quaterniond>& q) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (const auto& r : q) {
    const Eigen::Vector4d c = r.coeffs();
    sum += c.dot(q.front().coeffs()) < 0.0 ? Eigen::Vector4d(-c) : c;
  }
  Eigen::Quaterniond m;
  m.coeffs() = sum.normalized();
  return m;
}

/// The signed joint coordinate of p under hypothesis h of `type`, 0 at `start`.
double Coordinate(ModelType type, const Hypothesis& h, const Eigen::Vector3d& start, const Eigen::Vector3d& p) {
  if (type == ModelType::kPrismatic) return (p - start).dot(h.direction);
  if (type != ModelType::kRevolute) return 0.0;
  const Eigen::Vector3d n = h.direction;
  Eigen::Vector3d a = start - h.point;
  a -= a.dot(n) * n;
  Eigen::Vector3d b = p - h.point;
  b -= b.dot(n) * n;
  return std::atan2(a.cross(b).dot(n), a.dot(b));
}

/// Samples of `k` distinct row indices out of n: every one when there are at
/// most `budget`, else `budget` random draws.
std::vector<std::vector<int>> Samples(int n, int k, int budget, std::mt19937_64& rng) {
  std::vector<std::vector<int>> out;
  double total = 1.0;
  for (int i = 0; i < k; ++i) total = total * (n - i) / (i + 1);
  if (total <= budget) {
    std::vector<int> idx(k);
    for (int i = 0; i < k; ++i) idx[i] = i;
    while (true) {
      out.push_back(idx);
      int i = k - 1;
      while (i >= 0 && idx[i] == n - k + i) --i;
      if (i < 0) break;
      ++idx[i];
      for (int j = i + 1; j < k; ++j) idx[j] = idx[j - 1] + 1;
    }
    return out;
  }
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int s = 0; s < budget; ++s) {
    std::vector<int> idx;
    while (static_cast<int>(idx.size()) < k) {
      const int c = pick(rng);
      if (std::find(idx.begin(), idx.end(), c) == idx.end()) idx.push_back(c);
    }
    out.push_back(idx);
  }
  return out;
}

ModelFit FitModel(ModelType type, const Track& track, const FitOptions& options) {
  const auto& P = track.positions;
  const bool poses = !track.orientations.empty();
  const int n = static_cast<int>(P.size());
  ModelFit fit;
  fit.type = type;
  fit.bic = kInf;
  fit.log_likelihood = -kInf;
  fit.start = P.front();
  std::mt19937_64 rng(options.seed + static_cast<std::uint64_t>(type));

  std::vector<Hypothesis> hypotheses;
  int minimal = MinimalSample(type);
  if (n >= minimal) {
    for (const auto& s : Samples(n, minimal, options.ransac_samples, rng)) {
      Hypothesis h;
      if (type == ModelType::kRigid) {
        h.point = P[s[0]];
      } else if (type == ModelType::kPrismatic) {
        const Eigen::Vector3d d = P[s[1]] - P[s[0]];
        if (d.norm() <= 1e-9) continue;
        h.point = P[s[0]];
        h.direction = d.normalized();
      } else if (!CircleThrough(P[s[0]], P[s[1]], P[s[2]], &h)) {
        continue;
      }
      hypotheses.push_back(h);
    }
  }
  if (type == ModelType::kRevolute && poses) {
    for (const auto& s : Samples(n, 2, options.ransac_samples, rng)) {
      Hypothesis h;
      if (AxisBetween(P[s[0]], track.orientations[s[0]], P[s[1]], track.orientations[s[1]], &h)) {
        hypotheses.push_back(h);
      }
    }
    minimal = std::min(minimal, 2);
  }
  if (hypotheses.empty()) return fit;

  // Least median of squares: the hypothesis that the median row fits best.
  std::vector<double> r2(n);
  double best_median = kInf;
  Hypothesis best;
  for (const Hypothesis& h : hypotheses) {
    for (int i = 0; i < n; ++i) r2[i] = std::pow(Residual(type, h, P[i]), 2);
    const double m = Median(r2);
    if (m < best_median) {
      best_median = m;
      best = h;
    }
  }
  // Rousseeuw's robust scale, with the small-sample correction.
  const double dof = std::max(1, n - minimal);
  const double robust =
      std::max(options.min_position_noise, 1.4826 * (1.0 + 5.0 / dof) * std::sqrt(best_median));
  const double bound = options.inlier_sigmas * robust;
  std::vector<Eigen::Vector3d> inlier_pts;
  for (int i = 0; i < n; ++i) {
    if (Residual(type, best, P[i]) <= bound) inlier_pts.push_back(P[i]);
  }
  Hypothesis h = inlier_pts.size() >= static_cast<std::size_t>(minimal) ? Refine(type, inlier_pts, best) : best;
  // The refinement may have moved away from the sample; recompute the inliers once.
  std::vector<int> in;
  for (int i = 0; i < n; ++i) {
    if (Residual(type, h, P[i]) <= bound) in.push_back(i);
  }
  if (in.empty()) {
    h = best;
    for (int i = 0; i < n; ++i) {
      if (Residual(type, h, P[i]) <= bound) in.push_back(i);
    }
  }
  if (in.empty()) return fit;

  auto finish = [&](Hypothesis h, const std::vector<int>& in) {
    // Orient the axis so that the last row's coordinate is >= 0.
    if (type != ModelType::kRigid && Coordinate(type, h, P.front(), P.back()) < 0.0) h.direction = -h.direction;

    const int d = ResidualDims(type);
    double ss = 0.0;
    for (int i : in) ss += std::pow(Residual(type, h, P[i]), 2);
    const double sigma = std::max(options.min_position_noise, std::sqrt(ss / (d * static_cast<double>(in.size()))));

    double lo = kInf, hi = -kInf;
    for (int i : in) {
      const double q = Coordinate(type, h, P.front(), P[i]);
      lo = std::min(lo, q);
      hi = std::max(hi, q);
    }
    // The latent coordinate, uniform over the observed path blurred by the
    // noise: its length plus the width of a Gaussian of the noise
    // (sqrt(2 pi e) sigma, the width of equal entropy), so that a track that
    // does not move pays for the coordinate it does not use.
    double path_length = 0.0;
    if (type == ModelType::kPrismatic) path_length = hi - lo;
    if (type == ModelType::kRevolute) path_length = h.radius * (hi - lo);
    const double blur = std::sqrt(2.0 * kPi * std::exp(1.0)) * sigma;
    const double log_latent = type == ModelType::kRigid ? 0.0 : -std::log(path_length + blur);

    const double clamp2 = std::pow(options.inlier_sigmas * sigma, 2);
    double ll = 0.0;
    for (int i = 0; i < n; ++i) {
      const double e2 = std::min(std::pow(Residual(type, h, P[i]), 2), clamp2);
      ll += -0.5 * d * std::log(2.0 * kPi * sigma * sigma) - 0.5 * e2 / (sigma * sigma) + log_latent;
    }
    int parameters = PathParameters(type) + 1;

    double orientation_sigma = 0.0;
    if (poses) {
      // Rigid and prismatic: one constant orientation; revolute: a reference
      // orientation turned about the axis by each row's angle.
      auto expected = [&](int i, const Eigen::Quaterniond& ref) {
        if (type != ModelType::kRevolute) return ref;
        return Eigen::Quaterniond(Eigen::AngleAxisd(Coordinate(type, h, P.front(), P[i]), h.direction)) * ref;
      };
      std::vector<Eigen::Quaterniond> unturned;
      for (int i : in) {
        const Eigen::Quaterniond& q = track.orientations[i];
        unturned.push_back(type == ModelType::kRevolute
                               ? Eigen::Quaterniond(Eigen::AngleAxisd(-Coordinate(type, h, P.front(), P[i]),
                                                                      h.direction)) *
                                     q
                               : q);
      }
      const Eigen::Quaterniond ref = MeanRotation(unturned);
      double sa = 0.0;
      for (int i : in) sa += std::pow(expected(i, ref).angularDistance(track.orientations[i]), 2);
      orientation_sigma = std::max(options.min_orientation_noise, std::sqrt(sa / (3.0 * static_cast<double>(in.size()))));
      const double clamp_a = std::pow(options.inlier_sigmas * orientation_sigma, 2);
      for (int i = 0; i < n; ++i) {
        const double a2 = std::min(std::pow(expected(i, ref).angularDistance(track.orientations[i]), 2), clamp_a);
        ll += -1.5 * std::log(2.0 * kPi * orientation_sigma * orientation_sigma) -
              0.5 * a2 / (orientation_sigma * orientation_sigma);
      }
      parameters += 3 + 1;
    }
    fit.fitted = true;
    fit.direction = type == ModelType::kRigid ? Eigen::Vector3d::Zero() : h.direction;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int i : in) centroid += P[i];
    centroid /= static_cast<double>(in.size());
    if (type == ModelType::kRigid) {
      fit.point = h.point;
    } else {
      fit.point = h.point + h.direction * h.direction.dot(centroid - h.point);
    }
    fit.radius = type == ModelType::kRevolute ? h.radius : 0.0;
    fit.lower = type == ModelType::kRigid ? 0.0 : lo;
    fit.upper = type == ModelType::kRigid ? 0.0 : hi;
    fit.position_noise = sigma;
    fit.orientation_noise = orientation_sigma;
    fit.inliers = static_cast<double>(in.size()) / n;
    fit.parameters = parameters;
    fit.log_likelihood = ll;
    fit.bic = -2.0 * ll + parameters * std::log(static_cast<double>(n));
    return fit;
  };
  ModelFit out = finish(h, in);
  // A track of poses that turn: the rotation axis of the orientations is a
  // second estimate of the hinge's direction, far better than the plane of a
  // short arc; the circle in its plane competes on the whole likelihood.
  Eigen::Vector3d n_o;
  std::vector<Eigen::Quaterniond> turning;
  std::vector<Eigen::Vector3d> in_pts;
  for (int i : in) {
    if (poses) turning.push_back(track.orientations[i]);
    in_pts.push_back(P[i]);
  }
  Hypothesis by_rotation;
  if (type == ModelType::kRevolute && poses && in_pts.size() >= 3 && RotationAxis(turning, h.direction, &n_o) &&
      KasaInPlane(in_pts, n_o, &by_rotation)) {
    std::vector<int> in_o;
    for (int i = 0; i < n; ++i) {
      if (Residual(type, by_rotation, P[i]) <= bound) in_o.push_back(i);
    }
    if (!in_o.empty()) {
      ModelFit alternative = finish(by_rotation, in_o);
      if (alternative.log_likelihood > out.log_likelihood) out = alternative;
    }
  }
  return out;
}

}  // namespace

const char* ToString(ModelType type) {
  switch (type) {
    case ModelType::kRigid: return "RIGID";
    case ModelType::kPrismatic: return "PRISMATIC";
    case ModelType::kRevolute: return "REVOLUTE";
  }
  return "UNKNOWN";
}

FitResult FitArticulation(const Track& track, const FitOptions& options) {
  const std::size_t n = track.positions.size();
  if (!track.orientations.empty() && track.orientations.size() != n) {
    throw InvalidArgument(Format("track.orientations: {} rows for {} positions (expected one per position or none)",
                                 track.orientations.size(), n));
  }
  const std::size_t needed = track.orientations.empty() ? 3 : 2;
  if (n < needed) {
    throw InvalidArgument(Format("track: {} rows (expected at least {}: a revolute fit needs {} {})", n, needed,
                                 needed, track.orientations.empty() ? "positions" : "poses"));
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!track.positions[i].allFinite()) throw InvalidArgument(Format("track.positions[{}]: not finite", i));
    if (!track.orientations.empty() && !track.orientations[i].coeffs().allFinite()) {
      throw InvalidArgument(Format("track.orientations[{}]: not finite", i));
    }
  }
  Track t = track;
  for (auto& q : t.orientations) q.normalize();
  FitResult out;
  out.rows = static_cast<int>(n);
  for (ModelType type : {ModelType::kRigid, ModelType::kPrismatic, ModelType::kRevolute}) {
    out.models.push_back(FitModel(type, t, options));
  }
  out.model = ModelType::kRigid;
  for (const ModelFit& m : out.models) {
    if (m.fitted && m.bic < out.best().bic) out.model = m.type;
  }
  return out;
}

double JointCoordinate(const ModelFit& fit, const Eigen::Vector3d& p) {
  Hypothesis h;
  h.point = fit.point;
  h.direction = fit.direction;
  h.radius = fit.radius;
  return Coordinate(fit.type, h, fit.start, p);
}

double PathDistance(const ModelFit& fit, const Eigen::Vector3d& p) {
  Hypothesis h;
  h.point = fit.point;
  h.direction = fit.direction;
  h.radius = fit.radius;
  return Residual(fit.type, h, p);
}

Track ReadTrack(std::istream& in, const std::string& format, const std::string& name) {
  if (format != "xyz" && format != "xyzq" && format != "tum") {
    throw InvalidArgument(Format("--format: \"{}\" (expected xyz, xyzq or tum)", format));
  }
  Track track;
  std::string line;
  int number = 0;
  int columns = -1;
  bool poses = format == "xyzq";
  while (std::getline(in, line)) {
    ++number;
    std::istringstream words(line);
    std::vector<double> row;
    std::string word;
    while (words >> word) {
      if (row.empty() && word[0] == '#') break;
      char* end = nullptr;
      const double v = std::strtod(word.c_str(), &end);
      if (end != word.c_str() + word.size() || !std::isfinite(v)) {
        throw InvalidArgument(Format("{}: line {}: \"{}\" is not a finite number", name, number, word));
      }
      row.push_back(v);
    }
    if (row.empty()) continue;
    if (columns < 0) {
      columns = static_cast<int>(row.size());
      if (format == "tum") poses = columns >= 7;
    } else if (static_cast<int>(row.size()) != columns) {
      throw InvalidArgument(Format("{}: line {}: {} columns, the first row has {} (ragged rows)", name, number,
                                   row.size(), columns));
    }
    const int needed = poses ? 7 : 3;
    if (static_cast<int>(row.size()) < needed) {
      throw InvalidArgument(Format("{}: line {}: {} columns (expected at least {}: {})", name, number, row.size(),
                                   needed, poses ? "x y z qx qy qz qw" : "x y z"));
    }
    track.positions.emplace_back(row[0], row[1], row[2]);
    track.lines.push_back(number);
    if (poses) {
      const Eigen::Quaterniond q(row[6], row[3], row[4], row[5]);
      if (q.norm() < 1e-9) throw InvalidArgument(Format("{}: line {}: zero quaternion", name, number));
      track.orientations.push_back(q.normalized());
    }
  }
  if (track.positions.empty()) throw InvalidArgument(Format("{}: no rows (expected \"x y z\" per line)", name));
  return track;
}

}  // namespace gkplan::fit
