// Spatial search on points and on sets of primitives (segments, triangles), on
// nanoflann k-d trees. Coordinates in mm, any frame (the caller's).
//
// Primitive queries are exact: the nearest primitive centroid gives an upper bound d
// on the closest distance, and every primitive that could be closer has its centroid
// within d + r_max (r_max = largest centroid-to-vertex distance of the set), so a
// radius search of that size followed by exact distances finds the true closest one.
// A triangle set indexes sample points instead of centroids: a triangle larger than the
// median one is split by midpoints until its pieces are not (each split halves the
// centroid-to-vertex distance), and the pieces' centroids stand for it. Every point of
// a triangle is then within r_max <= the median radius of one of its samples, and one
// large triangle no longer widens every search (the decimated colin27 dura, whose flat
// cut face has r = 35 mm against a median of a few mm: 220 candidates a query before).
#pragma once

#include "core/geometry.h"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace brainshift {

class PointCloudIndex {
 public:
  explicit PointCloudIndex(std::vector<Eigen::Vector3d> points);
  explicit PointCloudIndex(const Positions& points);
  ~PointCloudIndex();
  PointCloudIndex(PointCloudIndex&&) noexcept;
  PointCloudIndex& operator=(PointCloudIndex&&) noexcept;

  int size() const;
  // Index of the nearest point (-1 when empty) and its squared distance (mm^2).
  int nearest(const Eigen::Vector3d& p, double* squared_distance_mm2 = nullptr) const;
  // The k nearest points, nearest first.
  std::vector<int> k_nearest(const Eigen::Vector3d& p, int k) const;
  // All points within radius_mm of p, nearest first.
  std::vector<int> within(const Eigen::Vector3d& p, double radius_mm) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SegmentHit {
  int segment = -1;       // row of the edge list
  double t = 0;           // q = (1 - t) a + t b
  Eigen::Vector3d point;  // q, mm
  double distance_mm = 0;
};

class SegmentSetIndex {
 public:
  // points: #P x 3; edges: #E x 2 indices into points.
  SegmentSetIndex(const Positions& points, const Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>& edges);
  SegmentHit closest(const Eigen::Vector3d& p) const;
  bool empty() const { return edges_.rows() == 0; }

 private:
  Positions points_;
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> edges_;
  double max_radius_mm_;  // declared before centroids_, which computes it
  PointCloudIndex centroids_;
};

struct TriangleHit {
  int triangle = -1;
  Eigen::Vector3d barycentric;  // weights of the triangle's 3 vertices
  Eigen::Vector3d point;        // mm
  double distance_mm = 0;
};

class TriangleSetIndex {
 public:
  TriangleSetIndex(const Positions& vertices,
                   const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>& triangles);
  TriangleHit closest(const Eigen::Vector3d& p) const;
  // Every triangle whose closest point is within radius_mm of p.
  std::vector<TriangleHit> within(const Eigen::Vector3d& p, double radius_mm) const;
  bool empty() const { return triangles_.rows() == 0; }

 private:
  TriangleHit hit(int triangle, const Eigen::Vector3d& p) const;
  // The triangles of the samples in `samples` (nearest first), each once, in that order.
  std::vector<int> triangles_of(const std::vector<int>& samples) const;
  Positions vertices_;
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> triangles_;
  double max_radius_mm_;            // of a sample; declared before samples_, which sets it
  std::vector<int> sample_triangle_;  // sample -> its triangle
  PointCloudIndex samples_;
};

}  // namespace brainshift
