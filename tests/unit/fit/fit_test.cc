// SPDX-License-Identifier: Apache-2.0
// core/fit on real tracks of the TUM articulation project (a drawer, a
// cabinet door opened by a gripper) against axes computed here from the data
// by other means, and on synthetic tracks with known truth.
#include "core/fit/fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "tests/unit/core/test_problems.h"

namespace gkplan::fit {
namespace {

using ::gkplan::testing::RandomUnit;
using ::testing::HasSubstr;

const std::string kData = GKPLAN_TEST_DATA;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Track Read(const std::string& file, const std::string& format = "tum") {
  std::ifstream in(kData + "/articulation/" + file);
  EXPECT_TRUE(in.good()) << file;
  return ReadTrack(in, format, file);
}

/// [rad] between two lines' directions (either sense).
double LineAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized()))));
}

/// [m] of point q from the line through p along d.
double FromLine(const Eigen::Vector3d& q, const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  const Eigen::Vector3d u = d.normalized();
  const Eigen::Vector3d v = q - p;
  return (v - v.dot(u) * u).norm();
}

// drawer.txt: 19 poses of a drawer's handle. Reference: the first principal
// axis of the positions (PCA with Eigen), through their mean.
TEST(FitRealTrackTest, TheTumDrawerIsPrismaticAlongItsPrincipalLine) {
  const Track t = Read("drawer.txt");
  ASSERT_EQ(t.positions.size(), 19u);
  ASSERT_EQ(t.orientations.size(), 19u) << "9 columns: x y z qx qy qz qw and two extra";
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : t.positions) mean += p;
  mean /= 19.0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : t.positions) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d pca = eig.eigenvectors().col(2);

  const FitResult r = FitArticulation(t);
  ASSERT_EQ(r.model, ModelType::kPrismatic) << "BIC rigid " << r.models[0].bic << ", prismatic " << r.models[1].bic
                                            << ", revolute " << r.models[2].bic;
  const ModelFit& m = r.best();
  EXPECT_LE(LineAngle(m.direction, pca), 10.0 * kDeg) << m.direction.transpose() << " vs " << pca.transpose();
  EXPECT_LE(FromLine(m.point, mean, pca), 0.05);
  EXPECT_LE(FromLine(mean, m.point, m.direction), 0.05);
  // The handle travelled along the line: the range spans most of the spread.
  const double spread = std::sqrt(eig.eigenvalues()(2) / 19.0);
  EXPECT_GE(m.upper - m.lower, 2.0 * spread);
  EXPECT_GE(m.inliers, 0.8);
  // Its orientation stays nearly constant (the prismatic model's own orientation noise).
  EXPECT_LE(m.orientation_noise, 0.1);
}

// tracking-1.log: 32 positions of a gripper opening a cabinet door.
// Reference: the circle through three well-separated points (the means of
// the first, middle and last four rows), its centre and normal.
TEST(FitRealTrackTest, TheTumDoorIsRevoluteWithItsAxisOnTheConcaveSide) {
  const Track t = Read("tracking-1.log");
  ASSERT_EQ(t.positions.size(), 32u);
  ASSERT_TRUE(t.orientations.empty());
  auto mean_of = [&](int first) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int i = first; i < first + 4; ++i) m += t.positions[i];
    return Eigen::Vector3d(m / 4.0);
  };
  const Eigen::Vector3d a = mean_of(0), b = mean_of(14), c = mean_of(28);
  const Eigen::Vector3d ab = b - a, ac = c - a, n = ab.cross(ac);
  const Eigen::Vector3d centre = a + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) /
                                         (2.0 * n.squaredNorm());

  const FitResult r = FitArticulation(t);
  ASSERT_EQ(r.model, ModelType::kRevolute) << "BIC rigid " << r.models[0].bic << ", prismatic " << r.models[1].bic
                                           << ", revolute " << r.models[2].bic;
  const ModelFit& m = r.best();
  EXPECT_LE(LineAngle(m.direction, n), 10.0 * kDeg) << m.direction.transpose() << " vs " << n.normalized().transpose();
  EXPECT_LE(FromLine(centre, m.point, m.direction), 0.05) << "centre " << centre.transpose();
  // Concave side: the axis lies across the chord from the arc's middle.
  const Eigen::Vector3d chord_mid = 0.5 * (a + c);
  EXPECT_LT((m.point - chord_mid).dot(b - chord_mid), 0.0);
  EXPECT_NEAR(m.radius, (a - centre).norm(), 0.05);
  EXPECT_GT(m.upper - m.lower, 20.0 * kDeg);
}

TEST(FitRealTrackTest, ThePositionsOfTheDrawerAloneAreStillPrismatic) {
  EXPECT_EQ(FitArticulation(Read("drawer.txt", "xyz")).model, ModelType::kPrismatic);
}

/// A synthetic track with known truth.
struct Synthetic {
  Track track;
  ModelType truth = ModelType::kRigid;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

/// Rows 15-40, position noise 3 mm per coordinate, orientation noise 0.02 rad
/// per rotation-vector coordinate (when `poses`), in shuffled order for odd
/// k, and 10% outliers 3-8 cm off for every fourth track. Prismatic travel
/// 0.1-0.4 m; revolute 40-90 degrees at a radius of 0.25-0.6 m.
Synthetic MakeTrack(int k, ModelType type, bool poses, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::normal_distribution<double> turn(0.0, 0.02);
  Synthetic s;
  s.truth = type;
  s.axis = RandomUnit(rng);
  const int n = 15 + static_cast<int>(u(rng) * 26);
  const Eigen::Vector3d centre(u(rng), u(rng), u(rng));
  const Eigen::Quaterniond R0(Eigen::AngleAxisd(2.0 * kPi * u(rng), RandomUnit(rng)));
  const Eigen::Vector3d radial = s.axis.unitOrthogonal();
  const double radius = 0.25 + 0.35 * u(rng);
  const double travel = type == ModelType::kPrismatic ? 0.1 + 0.3 * u(rng) : (40.0 + 50.0 * u(rng)) * kDeg;
  s.point = centre;
  for (int i = 0; i < n; ++i) {
    const double q = travel * i / (n - 1);
    Eigen::Vector3d p = centre;
    Eigen::Quaterniond R = R0;
    if (type == ModelType::kPrismatic) p = centre + q * s.axis;
    if (type == ModelType::kRevolute) {
      const Eigen::AngleAxisd rot(q, s.axis);
      p = centre + rot * (radius * radial);
      R = Eigen::Quaterniond(rot) * R0;
    }
    p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (k % 4 == 0 && i % 10 == 5) p += (0.03 + 0.05 * u(rng)) * RandomUnit(rng);
    const Eigen::Vector3d w(turn(rng), turn(rng), turn(rng));
    s.track.positions.push_back(p);
    if (poses) s.track.orientations.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) * R);
  }
  if (k % 2 == 1) {
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    Track shuffled;
    for (int i : order) {
      shuffled.positions.push_back(s.track.positions[i]);
      if (poses) shuffled.orientations.push_back(s.track.orientations[i]);
    }
    s.track = shuffled;
  }
  return s;
}

TEST(FitSyntheticTest, TheRightModelWinsOnAtLeast95PercentOf200TracksWithAxesWithinFiveDegrees) {
  std::mt19937_64 rng(2011);
  int right = 0, hinges = 0, hinge_lines = 0;
  double worst_angle = 0.0, worst_point = 0.0;
  for (int k = 0; k < 200; ++k) {
    const auto type = static_cast<ModelType>(k % 3);
    const Synthetic s = MakeTrack(k, type, (k / 3) % 2 == 0, rng);
    const FitResult r = FitArticulation(s.track);
    if (r.model != s.truth) {
      std::printf("track %d: %s for %s (BIC %.1f, %.1f, %.1f)\n", k, ToString(r.model), ToString(s.truth),
                  r.models[0].bic, r.models[1].bic, r.models[2].bic);
      continue;
    }
    ++right;
    if (type == ModelType::kRigid) continue;
    const double angle = LineAngle(r.best().direction, s.axis);
    EXPECT_LE(angle, 5.0 * kDeg) << "track " << k << " " << ToString(type);
    worst_angle = std::max(worst_angle, angle);
    if (type == ModelType::kRevolute) {
      const double d = FromLine(s.point, r.best().point, r.best().direction);
      ++hinges;
      if (d <= 0.02) ++hinge_lines;
      worst_point = std::max(worst_point, d);
    }
  }
  std::printf("synthetic: %d of 200 right, worst axis %.2f deg, hinge line within 2 cm %d of %d (worst %.1f mm)\n",
              right, worst_angle / kDeg, hinge_lines, hinges, worst_point * 1000.0);
  EXPECT_GE(right, 190);
  // The hinge line (its distance from the true centre) is within 2 cm for
  // most: a short arc leaves the radius, so the centre, less certain.
  EXPECT_GE(hinge_lines, 0.8 * hinges) << hinge_lines << " of " << hinges;
}

TEST(FitSyntheticTest, TwoPosesThatTurnDetermineAHinge) {
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ(), centre(0.1, 0.2, 0.3);
  Track t;
  for (double q : {0.0, 0.3}) {
    const Eigen::AngleAxisd rot(q, axis);
    t.positions.push_back(centre + rot * Eigen::Vector3d(0.4, 0.0, 0.0));
    t.orientations.emplace_back(rot);
  }
  const FitResult r = FitArticulation(t);
  ASSERT_EQ(r.model, ModelType::kRevolute);
  EXPECT_NEAR(r.best().direction.z(), 1.0, 1e-6) << "turned +0.3 rad about +z";
  EXPECT_LE(FromLine(centre, r.best().point, r.best().direction), 1e-6);
  EXPECT_NEAR(r.best().upper, 0.3, 1e-6);
  EXPECT_NEAR(JointCoordinate(r.best(), t.positions[1]), 0.3, 1e-6);
  EXPECT_NEAR(PathDistance(r.best(), centre + Eigen::Vector3d(0.0, 0.4, 0.0)), 0.0, 1e-6);
}

TEST(FitSyntheticTest, TwoPosesThatDoNotTurnAreASlide) {
  Track t;
  t.positions = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.05, 0, 0)};
  t.orientations = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  const FitResult r = FitArticulation(t);
  EXPECT_EQ(r.model, ModelType::kPrismatic);
  EXPECT_FALSE(r.models[2].fitted) << "no turn, no hinge";
  EXPECT_TRUE(std::isinf(r.models[2].bic));
}

TEST(FitErrorTest, TooFewRowsAreRefusedWithTheCount) {
  Track t;
  t.positions = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};
  EXPECT_THAT([&] { FitArticulation(t); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("track: 2 rows (expected at least 3")));
  t.orientations = {Eigen::Quaterniond::Identity()};
  EXPECT_THAT([&] { FitArticulation(t); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("track.orientations: 1 rows for 2 positions")));
}

Track ReadText(const std::string& text, const std::string& format = "tum") {
  std::istringstream in(text);
  return ReadTrack(in, format, "t.txt");
}

TEST(FitErrorTest, BadTrackFilesNameTheLine) {
  EXPECT_THAT([] { ReadText("# only a comment\n\n"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t.txt: no rows")));
  EXPECT_THAT([] { ReadText("1 2 3\n4 5 6\n7 8\n"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t.txt: line 3: 2 columns, the first row has 3")));
  EXPECT_THAT([] { ReadText("1 2 3\n4 x 6\n"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t.txt: line 2: \"x\" is not a finite number")));
  EXPECT_THAT([] { ReadText("1 2\n"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t.txt: line 1: 2 columns (expected at least 3")));
  EXPECT_THAT([] { ReadText("1 2 3\n", "xyzq"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("line 1: 3 columns (expected at least 7")));
  EXPECT_THAT([] { ReadText("1 2 3 0 0 0 0\n"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t.txt: line 1: zero quaternion")));
  EXPECT_THAT([] { ReadText("1 2 3\n", "csv"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("\"csv\" (expected xyz, xyzq or tum)")));
}

TEST(FitErrorTest, ExtraColumnsAndCommentsAreIgnored) {
  const Track t = ReadText("# x y z qx qy qz qw a b\n1 2 3 0 0 0 1 9 9\n\n4 5 6 0 0 0 1 9 9\n");
  ASSERT_EQ(t.positions.size(), 2u);
  EXPECT_EQ(t.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(t.lines, (std::vector<int>{2, 4}));
  EXPECT_EQ(ReadText("1 2 3 0 0 0 1\n", "xyz").orientations.size(), 0u);
}

}  // namespace
}  // namespace gkplan::fit
