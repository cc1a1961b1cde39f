#include "core/spatial_search.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace brainshift {

struct PointCloudIndex::Impl {
  // nanoflann dataset adaptor over the owned points.
  struct Dataset {
    std::vector<Eigen::Vector3d> points;
    std::size_t kdtree_get_point_count() const { return points.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return points[i][dim]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Dataset>,
                                                   Dataset, 3, unsigned>;
  Dataset dataset;
  std::unique_ptr<Tree> tree;

  explicit Impl(std::vector<Eigen::Vector3d> pts) {
    dataset.points = std::move(pts);
    tree = std::make_unique<Tree>(3, dataset, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
};

PointCloudIndex::PointCloudIndex(std::vector<Eigen::Vector3d> points)
    : impl_(std::make_unique<Impl>(std::move(points))) {}

PointCloudIndex::PointCloudIndex(const Positions& points) : PointCloudIndex([&] {
    std::vector<Eigen::Vector3d> v(points.rows());
    for (Eigen::Index i = 0; i < points.rows(); ++i) v[i] = points.row(i).transpose();
    return v;
  }()) {}

PointCloudIndex::~PointCloudIndex() = default;
PointCloudIndex::PointCloudIndex(PointCloudIndex&&) noexcept = default;
PointCloudIndex& PointCloudIndex::operator=(PointCloudIndex&&) noexcept = default;

int PointCloudIndex::size() const { return static_cast<int>(impl_->dataset.points.size()); }

int PointCloudIndex::nearest(const Eigen::Vector3d& p, double* squared_distance_mm2) const {
  if (size() == 0) return -1;
  unsigned index = 0;
  double d2 = 0;
  nanoflann::KNNResultSet<double, unsigned> result(1);
  result.init(&index, &d2);
  impl_->tree->findNeighbors(result, p.data(), nanoflann::SearchParams());
  if (squared_distance_mm2) *squared_distance_mm2 = d2;
  return static_cast<int>(index);
}

std::vector<int> PointCloudIndex::k_nearest(const Eigen::Vector3d& p, int k) const {
  k = std::min(k, size());
  if (k <= 0) return {};
  std::vector<unsigned> index(k);
  std::vector<double> d2(k);
  const auto found = impl_->tree->knnSearch(p.data(), k, index.data(), d2.data());
  return std::vector<int>(index.begin(), index.begin() + found);
}

std::vector<int> PointCloudIndex::within(const Eigen::Vector3d& p, double radius_mm) const {
  std::vector<std::pair<unsigned, double>> hits;
  nanoflann::SearchParams params;
  params.sorted = true;
  impl_->tree->radiusSearch(p.data(), radius_mm * radius_mm, hits, params);
  std::vector<int> out(hits.size());
  for (std::size_t i = 0; i < hits.size(); ++i) out[i] = static_cast<int>(hits[i].first);
  return out;
}

namespace {

template <int K>
std::vector<Eigen::Vector3d> centroids_of(const Positions& points,
                                          const Eigen::Matrix<int, Eigen::Dynamic, K, Eigen::RowMajor>& prims,
                                          double* max_radius_mm) {
  std::vector<Eigen::Vector3d> c(prims.rows());
  *max_radius_mm = 0;
  for (Eigen::Index i = 0; i < prims.rows(); ++i) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int k = 0; k < K; ++k) {
      const int v = prims(i, k);
      if (v < 0 || v >= points.rows()) {
        throw std::invalid_argument("primitive " + std::to_string(i) + " refers to vertex " +
                                    std::to_string(v) + " outside [0, " + std::to_string(points.rows()) + ")");
      }
      s += points.row(v).transpose();
    }
    c[i] = s / K;
    for (int k = 0; k < K; ++k) {
      *max_radius_mm = std::max(*max_radius_mm, (points.row(prims(i, k)).transpose() - c[i]).norm());
    }
  }
  return c;
}

// The samples of a triangle set (header comment): the centroids of each triangle's
// pieces after k midpoint splits (4^k pieces), k the least with r / 2^k <= the median r.
std::vector<Eigen::Vector3d> triangle_samples(const Positions& points,
                                              const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>& triangles,
                                              double* max_radius_mm, std::vector<int>* sample_triangle) {
  constexpr int kMaxSplits = 6;  // 4096 pieces: a triangle 64 times the median one
  double ignored = 0;
  const std::vector<Eigen::Vector3d> centroids = centroids_of<3>(points, triangles, &ignored);
  std::vector<double> radius(centroids.size());
  for (std::size_t t = 0; t < centroids.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      radius[t] = std::max(radius[t], (points.row(triangles(t, k)).transpose() - centroids[t]).norm());
    }
  }
  std::vector<double> sorted = radius;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  // (A set of degenerate triangles, median 0, is not split.)
  const double median = sorted.empty() ? 0 : sorted[sorted.size() / 2];
  const double target = median > 0 ? median : HUGE_VAL;
  std::vector<Eigen::Vector3d> samples;
  *max_radius_mm = 0;
  for (std::size_t t = 0; t < centroids.size(); ++t) {
    int splits = 0;
    while (splits < kMaxSplits && radius[t] > target * static_cast<double>(1 << splits)) ++splits;
    const int n = 1 << splits;
    const double piece_radius = radius[t] / n;
    *max_radius_mm = std::max(*max_radius_mm, piece_radius);
    const Eigen::Vector3d a = points.row(triangles(t, 0)).transpose();
    const Eigen::Vector3d ab = points.row(triangles(t, 1)).transpose() - a;
    const Eigen::Vector3d ac = points.row(triangles(t, 2)).transpose() - a;
    // Pieces (i, j) with i + j < n point up, their centroid at ((i + 1/3) / n, (j + 1/3) / n)
    // in (ab, ac); those with i + j < n - 1 also have a piece pointing down at (+1/3, +1/3).
    for (int i = 0; i < n; ++i) {
      for (int j = 0; i + j < n; ++j) {
        samples.push_back(a + ((i + 1.0 / 3) * ab + (j + 1.0 / 3) * ac) / n);
        sample_triangle->push_back(static_cast<int>(t));
        if (i + j < n - 1) {
          samples.push_back(a + ((i + 2.0 / 3) * ab + (j + 2.0 / 3) * ac) / n);
          sample_triangle->push_back(static_cast<int>(t));
        }
      }
    }
  }
  return samples;
}

}  // namespace

SegmentSetIndex::SegmentSetIndex(const Positions& points,
                                 const Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>& edges)
    : points_(points), edges_(edges), max_radius_mm_(0), centroids_(centroids_of<2>(points, edges, &max_radius_mm_)) {}

SegmentHit SegmentSetIndex::closest(const Eigen::Vector3d& p) const {
  SegmentHit best;
  if (empty()) return best;
  auto evaluate = [&](int s) {
    const Eigen::Vector3d a = points_.row(edges_(s, 0)).transpose();
    const Eigen::Vector3d b = points_.row(edges_(s, 1)).transpose();
    const double t = closest_segment_parameter(p, a, b);
    const Eigen::Vector3d q = (1 - t) * a + t * b;
    const double d = (p - q).norm();
    if (best.segment < 0 || d < best.distance_mm) best = {s, t, q, d};
  };
  evaluate(centroids_.nearest(p));
  for (int s : centroids_.within(p, best.distance_mm + max_radius_mm_)) evaluate(s);
  return best;
}

TriangleSetIndex::TriangleSetIndex(const Positions& vertices,
                                   const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>& triangles)
    : vertices_(vertices),
      triangles_(triangles),
      max_radius_mm_(0),
      samples_(triangle_samples(vertices, triangles, &max_radius_mm_, &sample_triangle_)) {}

std::vector<int> TriangleSetIndex::triangles_of(const std::vector<int>& samples) const {
  std::vector<int> out;
  for (int s : samples) {
    const int t = sample_triangle_[s];
    if (std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
  }
  return out;
}

TriangleHit TriangleSetIndex::hit(int t, const Eigen::Vector3d& p) const {
  const Eigen::Vector3d a = vertices_.row(triangles_(t, 0)).transpose();
  const Eigen::Vector3d b = vertices_.row(triangles_(t, 1)).transpose();
  const Eigen::Vector3d c = vertices_.row(triangles_(t, 2)).transpose();
  const Eigen::Vector3d w = closest_triangle_barycentric(p, a, b, c);
  const Eigen::Vector3d q = w[0] * a + w[1] * b + w[2] * c;
  return {t, w, q, (p - q).norm()};
}

TriangleHit TriangleSetIndex::closest(const Eigen::Vector3d& p) const {
  TriangleHit best;
  if (empty()) return best;
  best = hit(sample_triangle_[samples_.nearest(p)], p);
  for (int t : triangles_of(samples_.within(p, best.distance_mm + max_radius_mm_))) {
    const TriangleHit h = hit(t, p);
    if (h.distance_mm < best.distance_mm) best = h;
  }
  return best;
}

std::vector<TriangleHit> TriangleSetIndex::within(const Eigen::Vector3d& p, double radius_mm) const {
  std::vector<TriangleHit> out;
  for (int t : triangles_of(samples_.within(p, radius_mm + max_radius_mm_))) {
    const TriangleHit h = hit(t, p);
    if (h.distance_mm <= radius_mm) out.push_back(h);
  }
  return out;
}

}  // namespace brainshift
