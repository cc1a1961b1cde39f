#include "core/spatial_search.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

using namespace brainshift;

namespace {

Positions random_points(int n, std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Positions p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) << u(rng), u(rng), u(rng);
  return p;
}

}  // namespace

TEST_CASE("point k-d tree agrees with brute force", "[spatial]") {
  std::mt19937 rng(11);
  const Positions pts = random_points(500, rng, 50);
  const PointCloudIndex index(pts);
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector3d p = random_points(1, rng, 60).row(0).transpose();
    int best = 0;
    for (int i = 1; i < pts.rows(); ++i) {
      if ((pts.row(i).transpose() - p).norm() < (pts.row(best).transpose() - p).norm()) best = i;
    }
    CHECK(index.nearest(p) == best);
    const auto within = index.within(p, 10);
    int count = 0;
    for (int i = 0; i < pts.rows(); ++i) count += (pts.row(i).transpose() - p).norm() <= 10;
    CHECK(static_cast<int>(within.size()) == count);
  }
}

TEST_CASE("closest segment and closest triangle are exact (checked by brute force)", "[spatial]") {
  std::mt19937 rng(5);
  // Segments of very different lengths, so that the nearest centroid is often wrong.
  const Positions pts = random_points(200, rng, 40);
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> edges(150, 2);
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> tris(100, 3);
  for (int e = 0; e < 150; ++e) edges.row(e) << e, e + 1 + (e % 7) * 5;
  for (int t = 0; t < 100; ++t) tris.row(t) << t, t + 30, t + 60 + (t % 3);
  const SegmentSetIndex segments(pts, edges);
  const TriangleSetIndex triangles(pts, tris);
  for (int q = 0; q < 100; ++q) {
    const Eigen::Vector3d p = random_points(1, rng, 50).row(0).transpose();
    double best_segment = 1e300, best_triangle = 1e300;
    for (int e = 0; e < edges.rows(); ++e) {
      const Eigen::Vector3d a = pts.row(edges(e, 0)).transpose(), b = pts.row(edges(e, 1)).transpose();
      const double t = closest_segment_parameter(p, a, b);
      best_segment = std::min(best_segment, (p - ((1 - t) * a + t * b)).norm());
    }
    for (int f = 0; f < tris.rows(); ++f) {
      const Eigen::Vector3d a = pts.row(tris(f, 0)).transpose(), b = pts.row(tris(f, 1)).transpose(),
                            c = pts.row(tris(f, 2)).transpose();
      const Eigen::Vector3d w = closest_triangle_barycentric(p, a, b, c);
      best_triangle = std::min(best_triangle, (p - (w[0] * a + w[1] * b + w[2] * c)).norm());
    }
    CHECK(segments.closest(p).distance_mm == Approx(best_segment).epsilon(1e-12));
    CHECK(triangles.closest(p).distance_mm == Approx(best_triangle).epsilon(1e-12));
  }
}

TEST_CASE("a triangle set with one huge triangle among small ones: closest and within stay exact", "[spatial]") {
  // A 40 x 40 mm grid of 2 mm squares (two triangles each) in z = 0, and one triangle of
  // 200 mm sides above it, as the flat cut face of a decimated hemisphere surface.
  const int n = 20;
  Positions pts((n + 1) * (n + 1) + 3, 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) pts.row(i * (n + 1) + j) << 2.0 * i, 2.0 * j, 0;
  const int big = (n + 1) * (n + 1);
  pts.row(big) << -80, -80, 12;
  pts.row(big + 1) << 120, -80, 12;
  pts.row(big + 2) << -80, 120, 12;
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> tris(2 * n * n + 1, 3);
  int f = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int v = i * (n + 1) + j;
      tris.row(f++) << v, v + n + 1, v + 1;
      tris.row(f++) << v + 1, v + n + 1, v + n + 2;
    }
  }
  tris.row(f) << big, big + 1, big + 2;
  const TriangleSetIndex index(pts, tris);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-20, 60), z(-10, 20);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
    std::vector<double> distance(tris.rows());
    for (int t = 0; t < tris.rows(); ++t) {
      const Eigen::Vector3d a = pts.row(tris(t, 0)).transpose(), b = pts.row(tris(t, 1)).transpose(),
                            c = pts.row(tris(t, 2)).transpose();
      const Eigen::Vector3d w = closest_triangle_barycentric(p, a, b, c);
      distance[t] = (p - (w[0] * a + w[1] * b + w[2] * c)).norm();
    }
    CHECK(index.closest(p).distance_mm == Approx(*std::min_element(distance.begin(), distance.end())).epsilon(1e-12));
    const double radius = 3.0;
    std::vector<int> expected, found;
    for (int t = 0; t < tris.rows(); ++t)
      if (distance[t] <= radius) expected.push_back(t);
    for (const TriangleHit& h : index.within(p, radius)) found.push_back(h.triangle);
    std::sort(found.begin(), found.end());
    CHECK(found == expected);
  }
}

TEST_CASE("closest point on a triangle: interior, edge and vertex regions", "[spatial]") {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  CHECK((closest_triangle_barycentric({0.2, 0.2, 5}, a, b, c) - Eigen::Vector3d(0.6, 0.2, 0.2)).norm() < 1e-12);
  CHECK((closest_triangle_barycentric({0.5, -1, 0}, a, b, c) - Eigen::Vector3d(0.5, 0.5, 0)).norm() < 1e-12);
  CHECK((closest_triangle_barycentric({-1, -1, 1}, a, b, c) - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);
  CHECK((closest_triangle_barycentric({2, 2, 0}, a, b, c) - Eigen::Vector3d(0, 0.5, 0.5)).norm() < 1e-12);
}
