#include "core/rigid_icp.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <random>

using namespace brainshift;

namespace {

// A curved vessel-like tree: three helical branches sampled every 0.5 mm.
VesselSkeleton tree() {
  VesselSkeleton s;
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::array<int, 2>> edges;
  for (int b = 0; b < 3; ++b) {
    for (int i = 0; i < 120; ++i) {
      const double t = 0.05 * i;
      pts.emplace_back(10 * std::cos(t + 2 * b) + 3 * b, 10 * std::sin(1.3 * t + b), 4 * t - 5 * b);
      if (i > 0) edges.push_back({static_cast<int>(pts.size()) - 2, static_cast<int>(pts.size()) - 1});
    }
  }
  s.points_mm.resize(pts.size(), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) s.points_mm.row(i) = pts[i].transpose();
  s.edges.resize(edges.size(), 2);
  for (std::size_t e = 0; e < edges.size(); ++e) s.edges.row(e) << edges[e][0], edges[e][1];
  return s;
}

}  // namespace

TEST_CASE("Kabsch fit recovers an exact rigid motion", "[icp]") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-20, 20);
  Positions src(30, 3);
  for (int i = 0; i < 30; ++i) src.row(i) << u(rng), u(rng), u(rng);
  RigidTransform x;
  x.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -1, 2).normalized()).toRotationMatrix();
  x.translation_mm = Eigen::Vector3d(3, -4, 5);
  const RigidTransform fit = fit_rigid(src, x.apply(src));
  CHECK((fit.rotation - x.rotation).norm() < 1e-12);
  CHECK((fit.translation_mm - x.translation_mm).norm() < 1e-10);
  CHECK(fit.rotation.determinant() == Approx(1.0));
}

TEST_CASE("trimmed ICP recovers a known rigid motion with 30% outliers", "[icp]") {
  const VesselSkeleton target = tree();
  RigidTransform truth;  // source -> target
  truth.rotation = Eigen::AngleAxisd(0.12, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  truth.translation_mm = Eigen::Vector3d(2.5, -1.5, 3.0);
  // 70 inliers: target points moved back by the inverse motion, with 0.2 mm noise;
  // 30 outliers: a spurious vessel 8-15 mm away.
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(target.points_mm.rows()) - 1);
  std::normal_distribution<double> noise(0, 0.2);
  std::uniform_real_distribution<double> far(8, 15);
  Positions source(100, 3);
  const RigidTransform back = truth.inverse();
  for (int i = 0; i < 70; ++i) {
    const Eigen::Vector3d p = target.points_mm.row(pick(rng)).transpose();
    source.row(i) = (back.apply(p) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))).transpose();
  }
  for (int i = 70; i < 100; ++i) {
    const Eigen::Vector3d p = target.points_mm.row(pick(rng)).transpose();
    source.row(i) = back.apply(Eigen::Vector3d(p + Eigen::Vector3d(far(rng), 0, far(rng)))).transpose();
  }
  const IcpResult r = trimmed_icp(source, closest_on_curves(target));
  CAPTURE(r.lts_ratio, r.mean_distance_all_mm, r.iterations);
  CHECK(r.lts_ratio <= 0.8);  // the rule picked a ratio that drops the outliers
  CHECK((r.transform.translation_mm - truth.translation_mm).norm() < 0.3);
  CHECK(Eigen::AngleAxisd(r.transform.rotation.transpose() * truth.rotation).angle() < 0.01);
  // Untrimmed ICP is pulled off by the outliers.
  IcpOptions plain;
  plain.lts_ratios = {1.0};
  const IcpResult untrimmed = trimmed_icp(source, closest_on_curves(target), plain);
  CHECK((untrimmed.transform.translation_mm - truth.translation_mm).norm() >
        (r.transform.translation_mm - truth.translation_mm).norm());
}

TEST_CASE("ICP refuses unusable input", "[icp]") {
  const VesselSkeleton target = tree();
  CHECK_THROWS_WITH(trimmed_icp(Positions::Zero(2, 3), closest_on_curves(target)), Catch::Contains("at least 3"));
  IcpOptions bad;
  bad.lts_ratios = {1.5};
  CHECK_THROWS_WITH(trimmed_icp(target.points_mm, closest_on_curves(target), bad), Catch::Contains("1.5"));
  CHECK_THROWS_WITH(closest_on_curves(VesselSkeleton{}), Catch::Contains("no segment"));
}
