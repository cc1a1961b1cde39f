// Poses matched by time stamp (reconstruction/pose_history.h): interpolation between two
// known poses, the gap and span rules, time order and the capacity.
#include "reconstruction/pose_history.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>

using namespace brainshift;

namespace {

// Rotation about z by angle_deg, then translation t.
Matrix4Rows pose(double angle_deg, double tx, double ty, double tz) {
  const double a = angle_deg * M_PI / 180;
  return {std::cos(a), -std::sin(a), 0, tx, std::sin(a), std::cos(a), 0, ty, 0, 0, 1, tz, 0, 0, 0, 1};
}

void require_near(const Matrix4Rows& a, const Matrix4Rows& b, double tolerance) {
  for (int i = 0; i < 16; ++i) REQUIRE(a[i] == Approx(b[i]).margin(tolerance));
}

}  // namespace

TEST_CASE("between two poses: translation linear in time, rotation along the arc", "[reconstruction]") {
  PoseHistory history(10);
  REQUIRE(history.add(1.0, pose(0, 0, 0, 0)));
  REQUIRE(history.add(1.1, pose(30, 10, -4, 2)));
  require_near(*history.at(1.0, 0.5), pose(0, 0, 0, 0), 1e-12);         // at a recorded pose: that pose
  require_near(*history.at(1.025, 0.5), pose(7.5, 2.5, -1, 0.5), 1e-9);  // a quarter of the way
  require_near(*history.at(1.1, 0.5), pose(30, 10, -4, 2), 1e-12);
  // The interpolated rotation stays a rotation.
  const Matrix4Rows m = *history.at(1.07, 0.5);
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  CHECK((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK(r.determinant() == Approx(1.0));
}

TEST_CASE("no pose outside the recorded span or across a gap longer than allowed", "[reconstruction]") {
  PoseHistory history(10);
  history.add(0.0, pose(0, 0, 0, 0));
  history.add(0.1, pose(0, 1, 0, 0));
  history.add(0.5, pose(0, 5, 0, 0));  // 0.4 s without tracking before this one
  CHECK_FALSE(history.at(-0.01, 1.0));
  CHECK_FALSE(history.at(0.51, 1.0));
  CHECK(history.at(0.05, 0.06));
  CHECK_FALSE(history.at(0.3, 0.15));   // 0.2 s from either neighbour
  CHECK((*history.at(0.3, 0.25))[3] == Approx(3.0));
}

TEST_CASE("poses out of time order are refused, the oldest go beyond the capacity", "[reconstruction]") {
  PoseHistory history(3);
  CHECK(history.add(1.0, pose(0, 1, 0, 0)));
  CHECK_FALSE(history.add(0.5, pose(0, 9, 0, 0)));
  CHECK(history.add(1.0, pose(0, 2, 0, 0)));  // same time: replaces
  CHECK(history.size() == 1);
  CHECK((*history.at(1.0, 0.1))[3] == 2.0);
  history.add(2.0, pose(0, 3, 0, 0));
  history.add(3.0, pose(0, 4, 0, 0));
  history.add(4.0, pose(0, 5, 0, 0));
  CHECK(history.size() == 3);
  CHECK_FALSE(history.at(1.5, 10));  // dropped with the pose at 1.0
  CHECK(history.at(2.5, 10));
  CHECK_THROWS_WITH(PoseHistory(1), Catch::Contains("capacity 1 < 2"));
}
