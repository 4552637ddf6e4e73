// SPDX-License-Identifier: Apache-2.0
// A rotation matrix about an axis, for the kinematic SIM's many small turns.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstddef>

namespace gkplan {

// The rotation by `angle` [rad] about the unit `axis` (Rodrigues). SIM's
// sub-steps turn a joint by a few hundredths of a radian, millions of times a
// plan: below 0.5 rad sin and 1 − cos come from their Taylor series, to the
// x¹⁵ and x¹⁶ terms (the first term left out is below 2⁻⁶⁴ of the result, so
// they are within a few ulps of the library's; 1 − cos without the
// cancellation), odd and even as the functions are, so mirrored motions stay
// mirrored bit for bit.
inline Eigen::Matrix3d RotationAbout(const Eigen::Vector3d& axis, double angle) {
  // sin x = x Σ_k kSin[k] x^2k, 1 − cos x = x² Σ_k kVersine[k] x^2k.
  static constexpr std::array<double, 8> kSin = {1.0,
                                                 -1.0 / 6.0,
                                                 1.0 / 120.0,
                                                 -1.0 / 5040.0,
                                                 1.0 / 362880.0,
                                                 -1.0 / 39916800.0,
                                                 1.0 / 6227020800.0,
                                                 -1.0 / 1307674368000.0};
  static constexpr std::array<double, 8> kVersine = {
      1.0 / 2.0,       -1.0 / 24.0,        1.0 / 720.0,         -1.0 / 40320.0,
      1.0 / 3628800.0, -1.0 / 479001600.0, 1.0 / 87178291200.0, -1.0 / 20922789888000.0};
  double s = 0.0;
  double versine = 0.0;
  if (std::abs(angle) < 0.5) {
    const double x2 = angle * angle;
    double ps = kSin.back();
    double pv = kVersine.back();
    for (std::size_t k = kSin.size() - 1; k-- > 0;) {
      ps = ps * x2 + kSin[k];
      pv = pv * x2 + kVersine[k];
    }
    s = angle * ps;
    versine = x2 * pv;
  } else {
    s = std::sin(angle);
    versine = 1.0 - std::cos(angle);
  }
  const double c = 1.0 - versine;
  const double x = axis.x(), y = axis.y(), z = axis.z();
  // Each product once, so that R(−angle) is R(angle)ᵀ exactly.
  const double xy = versine * (x * y), xz = versine * (x * z), yz = versine * (y * z);
  const double sx = s * x, sy = s * y, sz = s * z;
  Eigen::Matrix3d R;
  R << c + versine * (x * x), xy - sz, xz + sy,  //
      xy + sz, c + versine * (y * y), yz - sx,   //
      xz - sy, yz + sx, c + versine * (z * z);
  return R;
}

}  // namespace gkplan
