// SPDX-License-Identifier: Apache-2.0
// Articulation models fitted to the track of a moving vertex, chosen by BIC
// (Sturm, Stachniss and Burgard, "A Probabilistic Framework for Learning
// Kinematic Models of Articulated Objects", JAIR 41, 2011). docs/fit.md.
//
// Frames: every pose of a track is X_FV, the moving vertex V in the frame F of
// the fixed body (W in the executive). Lengths in metres, angles in radians.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "core/gkgraph/types.h"

namespace gkplan::fit {

enum class ModelType { kRigid, kPrismatic, kRevolute };

/// "RIGID", "PRISMATIC", "REVOLUTE".
const char* ToString(ModelType type);

/// The observed poses of one moving vertex. `orientations` is empty (positions
/// only) or has one unit quaternion per position.
struct Track {
  std::vector<Eigen::Vector3d> positions;        ///< p_FV [m]
  std::vector<Eigen::Quaterniond> orientations;  ///< R_FV, or empty
  std::vector<int> lines;  ///< the source line of each row (ReadTrack); may be empty
};

struct FitOptions {
  /// Minimal samples drawn per model; when the track has fewer distinct
  /// minimal samples than this, every one is tried (deterministic).
  int ransac_samples = 400;
  std::uint64_t seed = 1;  ///< of the sample draw
  /// [m] and [rad] floors of the estimated noise: a track without noise (a
  /// robot's joint encoders) would otherwise give an infinite likelihood.
  double min_position_noise = 1e-4;
  double min_orientation_noise = 1e-3;
  /// A point is an inlier when its residual is below this many robust
  /// standard deviations (from the least median of squares).
  double inlier_sigmas = 3.0;
};

/// One fitted model.
struct ModelFit {
  ModelType type = ModelType::kRigid;
  bool fitted = false;  ///< false when the track has too few (or degenerate) rows for it
  /// Unit axis direction in F (prismatic: the direction of travel; revolute:
  /// the rotation axis, right-handed with the observed motion); zero for rigid.
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  /// [m] in F: rigid the mean position; prismatic the line's point nearest
  /// the track's centroid; revolute the axis point nearest the centroid.
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double radius = 0.0;  ///< [m] revolute: the circle's radius
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  ///< [m] the first row's position: coordinate 0
  /// Joint coordinate range over the inliers [m or rad], 0 at the first row;
  /// with `direction` oriented so that the last row's coordinate is >= 0.
  double lower = 0.0;
  double upper = 0.0;
  double position_noise = 0.0;     ///< [m] ML standard deviation per residual coordinate (inliers)
  double orientation_noise = 0.0;  ///< [rad] per rotation-vector coordinate; 0 without orientations
  double inliers = 0.0;            ///< fraction of the rows in [0, 1]
  int parameters = 0;              ///< free parameters counted by the BIC
  double log_likelihood = 0.0;     ///< over all rows (outliers at the inlier bound's density)
  double bic = 0.0;                ///< −2 log L + parameters · ln n; +inf when not fitted
};

struct FitResult {
  ModelType model = ModelType::kRigid;  ///< the lowest BIC
  std::vector<ModelFit> models;         ///< rigid, prismatic, revolute in that order
  int rows = 0;
  const ModelFit& best() const { return models[static_cast<int>(model)]; }
};

/// Fits rigid, prismatic and revolute models to `track`: each by RANSAC
/// hypotheses from minimal samples (1, 2 and 3 positions; 2 poses that
/// rotate, for a revolute track with orientations) scored by the least median
/// of squared residuals, then least squares on the inliers (PCA line; plane,
/// algebraic circle and Gauss–Newton on the geometric distance); the noise is
/// the ML estimate on the inliers; the model with the lowest BIC wins.
/// A model the track cannot determine is returned with fitted = false and an
/// infinite BIC. The latent joint coordinate of each row is integrated out as
/// uniform over the observed range, so models with and without one compare.
/// @throws InvalidArgument when the track has fewer rows than the revolute
///   model needs (3 positions, or 2 poses), a non-finite value, or
///   orientations of another count than the positions (the message names the
///   row or the count).
FitResult FitArticulation(const Track& track, const FitOptions& options = {});

/// The joint coordinate of position `p` [m] under `fit` (0 at the fit's
/// first row): metres along a prismatic axis, radians about a revolute one;
/// 0 for rigid.
double JointCoordinate(const ModelFit& fit, const Eigen::Vector3d& p);

/// The distance [m] of `p` from the path of `fit` (the line, the circle, the
/// rigid point).
double PathDistance(const ModelFit& fit, const Eigen::Vector3d& p);

/// Reads a track in the TUM articulation project's whitespace format: one row
/// per line, "x y z" or "x y z qx qy qz qw" followed by optional extra columns
/// (ignored); blank lines and lines starting with '#' are skipped. `format`
/// is "xyz" (positions only, extra columns ignored), "xyzq" (poses) or "tum"
/// (poses when the first row has at least 7 columns, else positions).
/// @throws InvalidArgument naming `name`, the line number and what is
///   wrong: no rows, a non-number, a row with fewer columns than the format
///   needs, ragged rows (another column count than the first row), a zero
///   quaternion, or an unknown format.
Track ReadTrack(std::istream& in, const std::string& format, const std::string& name);

}  // namespace gkplan::fit
