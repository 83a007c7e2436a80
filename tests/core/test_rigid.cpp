#include <gtest/gtest.h>

#include <random>

#include "fingertrack/core/rigid.h"

using namespace ft;

namespace {
Pose some_pose() {
  return {Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())), Vec3(0.3, 1.1, -0.4)};
}
const std::vector<Vec3> kBody{{0.028, 0, -0.014}, {-0.024, 0, -0.019}, {-0.016, 0.004, 0.021}, {0.016, 0.008, 0.024}};
}  // namespace

TEST(RigidFit, RecoversAKnownPoseExactly) {
  const Pose t = some_pose();
  std::vector<Vec3> w;
  for (const auto& p : kBody) w.push_back(t * p);
  const auto fit = fit_rigid(kBody, w);
  ASSERT_TRUE(fit.ok);
  EXPECT_LT(fit.rms, 1e-12);
  EXPECT_LT((fit.world_T_body.t - t.t).norm(), 1e-12);
  EXPECT_LT(fit.world_T_body.q.angularDistance(t.q), 1e-9);
}

TEST(RigidFit, ResidualReflectsNoiseAndMissingMarkersAreSkipped) {
  const Pose t = some_pose();
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, 0.001);
  std::vector<Vec3> w;
  for (const auto& p : kBody) w.push_back(t * p + Vec3(n(rng), n(rng), n(rng)));
  w[2] = nan_vec();
  const auto fit = fit_rigid(kBody, w);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.used, 3);
  EXPECT_GT(fit.rms, 1e-5);
  EXPECT_LT(fit.rms, 0.004);
}

TEST(RigidFit, RefusesTooFewOrCollinearMarkers) {
  std::vector<Vec3> w{{0, 0, 0}, {1, 0, 0}, nan_vec(), nan_vec()};
  EXPECT_FALSE(fit_rigid(kBody, w).ok);
  const std::vector<Vec3> line{{0, 0, 0}, {0.01, 0, 0}, {0.02, 0, 0}};
  EXPECT_FALSE(fit_rigid(line, line).ok);
}

TEST(RigidFit, NeverReturnsAReflection) {
  // Mirrored points: the best proper rotation, not det = -1.
  std::vector<Vec3> w;
  for (const auto& p : kBody) w.push_back(Vec3(p.x(), p.y(), -p.z()));
  const auto fit = fit_rigid(kBody, w);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.world_T_body.rotation().determinant(), 1.0, 1e-9);
}

TEST(SolveRigidBody, FromNamedMarkersOfATake) {
  Take t;
  t.frames = 50;
  t.rate = 100;
  const std::vector<std::string> names{"hand_a", "hand_b", "hand_c", "hand_d"};
  for (const auto& n : names) t.markers.push_back({n, true, {}});
  for (size_t f = 0; f < t.frames; ++f) {
    const Pose p{Quat(Eigen::AngleAxisd(0.02 * f, Vec3::UnitY())), Vec3(0.01 * f, 1, 0)};
    for (size_t k = 0; k < 4; ++k) t.markers[k].p.push_back(p * kBody[k]);
  }
  t.markers[1].p.set(10, nan_vec());
  t.markers[2].p.set(10, nan_vec());
  const auto body = solve_rigid_body(t, "Hand", names);
  EXPECT_EQ(body.valid_frames(), 49u);
  EXPECT_FALSE(body.valid[10]);
  for (size_t f = 0; f < t.frames; ++f)
    if (body.valid[f]) { EXPECT_LT(body.mean_error[f], 1e-9); }
  // Relative motion is right whatever body frame was chosen.
  const Pose rel = body.world_T_body[0].inverse() * body.world_T_body[20];
  EXPECT_NEAR(rel.q.angularDistance(Quat::Identity()), 0.4, 1e-9);
  EXPECT_THROW(solve_rigid_body(t, "Hand", {"hand_a", "hand_b", "nope"}), std::invalid_argument);
}
