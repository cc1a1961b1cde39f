#include "core/constraint_detection.h"

#include "core/spatial_search.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace brainshift {

// How far beyond the nearest surface point the beam search looks for triangles (mm).
constexpr double kBeamSearchMarginMm = 15.0;

void detect_dura_contacts(const PnTriangleSurface& dura, const Positions& rest_normals, const Positions& x,
                          const std::vector<int>& vertices, ConstraintKind kind, std::vector<ConstraintRow>& rows) {
  for (int v : vertices) {
    const Eigen::Vector3d xj = x.row(v).transpose();
    const SurfaceProjection proj = dura.project(xj);
    ConstraintRow row;
    row.kind = kind;
    row.vertex_count = 1;
    row.vertices = {v, 0, 0};
    row.weights = {1, 0, 0};
    row.normal = -rest_normals.row(v).transpose();
    row.violation_mm = row.normal.dot(xj - proj.point);
    if (kind == ConstraintKind::kDuraUnilateral) row.lower_force_n = 0;
    row.source = v;
    rows.push_back(row);
  }
}

namespace {

// Normal of the least-squares plane through the given points (smallest principal axis).
Eigen::Vector3d plane_normal(const Positions& points, const std::vector<int>& subset) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : subset) mean += points.row(i).transpose();
  mean /= static_cast<double>(subset.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int i : subset) {
    const Eigen::Vector3d d = points.row(i).transpose() - mean;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  return eigen.eigenvectors().col(0);  // eigenvalues ascending
}

// Line-triangle intersection (Moller-Trumbore): the parameter t of p + t n on the
// triangle and the barycentric weights, or false when the line misses it.
bool line_hits_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, const Eigen::Vector3d& c, double* t, Eigen::Vector3d* weights) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = n.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-12 * e1.norm() * e2.norm()) return false;  // line parallel to the triangle
  const Eigen::Vector3d s = p - a;
  const double u = s.dot(h) / det;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = n.dot(q) / det;
  if (u < 0 || v < 0 || u + v > 1) return false;
  *t = e2.dot(q) / det;
  *weights = Eigen::Vector3d(1 - u - v, u, v);
  return true;
}

// Median of a non-empty list.
double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

Positions probe_beam_directions(const Positions& footprint, const Eigen::Vector3d& interior, double radius_mm) {
  Positions directions(footprint.rows(), 3);
  if (footprint.rows() == 0) return directions;
  std::vector<int> all(footprint.rows());
  for (int i = 0; i < static_cast<int>(all.size()); ++i) all[i] = i;
  const Eigen::Vector3d global = footprint.rows() >= 3 ? plane_normal(footprint, all) : Eigen::Vector3d::UnitZ();
  const PointCloudIndex index(footprint);
  for (Eigen::Index i = 0; i < footprint.rows(); ++i) {
    const Eigen::Vector3d p = footprint.row(i).transpose();
    const std::vector<int> near = index.within(p, radius_mm);
    Eigen::Vector3d n = near.size() >= 3 ? plane_normal(footprint, near) : global;
    if (n.dot(interior - p) < 0) n = -n;
    directions.row(i) = n.normalized().transpose();
  }
  return directions;
}

ProbeFilterReport detect_probe_contacts(const Triangles& triangles, const Positions& x, const Positions& footprint,
                                        const Positions& beams, const ProbeRowOptions& options,
                                        std::vector<ConstraintRow>& rows) {
  ProbeFilterReport report;
  report.candidates = static_cast<int>(footprint.rows());
  if (footprint.rows() == 0) return report;
  if (beams.rows() != footprint.rows()) {
    throw std::invalid_argument("probe contacts: " + std::to_string(beams.rows()) + " beam directions for " +
                                std::to_string(footprint.rows()) + " footprint points");
  }
  if (!(options.max_force_n > 0) || !(options.outlier_threshold_mm > 0)) {
    throw std::invalid_argument("probe contacts: force bound " + std::to_string(options.max_force_n) +
                                " N and outlier threshold " + std::to_string(options.outlier_threshold_mm) +
                                " mm must be > 0");
  }
  const TriangleSetIndex index(x, triangles);
  // The deepest row per triangle (ties: lowest footprint index).
  std::map<int, ConstraintRow> per_triangle;
  for (Eigen::Index i = 0; i < footprint.rows(); ++i) {
    const Eigen::Vector3d p = footprint.row(i).transpose();
    const Eigen::Vector3d beam = beams.row(i).transpose();
    // The beam line meets the surface in a triangle near p: within the nearest
    // distance plus kBeamSearchMarginMm.
    TriangleHit hit = index.closest(p);
    double best_t = std::numeric_limits<double>::infinity();
    for (const TriangleHit& candidate : index.within(p, hit.distance_mm + kBeamSearchMarginMm)) {
      const int f = candidate.triangle;
      double t = 0;
      Eigen::Vector3d w;
      if (line_hits_triangle(p, beam, x.row(triangles(f, 0)).transpose(), x.row(triangles(f, 1)).transpose(),
                             x.row(triangles(f, 2)).transpose(), &t, &w) &&
          std::abs(t) < std::abs(best_t)) {
        best_t = t;
        hit.triangle = f;
        hit.barycentric = w;
        hit.point = p + t * beam;
      }
    }
    ConstraintRow row;
    row.kind = ConstraintKind::kProbe;
    row.vertex_count = 3;
    for (int a = 0; a < 3; ++a) {
      row.vertices[a] = triangles(hit.triangle, a);
      row.weights[a] = hit.barycentric[a];
    }
    row.normal = beam;
    row.violation_mm = row.normal.dot(hit.point - p);
    row.lower_force_n = 0;
    row.upper_force_n = options.max_force_n;
    row.source = static_cast<int>(i);
    auto [it, inserted] = per_triangle.emplace(hit.triangle, row);
    if (!inserted) {
      ++report.merged_same_triangle;
      if (row.violation_mm < it->second.violation_mm) it->second = row;
    }
  }
  std::vector<double> depths, deviations;
  for (const auto& [f, row] : per_triangle) depths.push_back(row.violation_mm);
  report.median_depth_mm = median_of(depths);
  for (double d : depths) deviations.push_back(std::abs(d - report.median_depth_mm));
  const double window_mm = std::max(options.outlier_threshold_mm, 3 * 1.4826 * median_of(deviations));
  std::vector<ConstraintRow> kept;
  for (const auto& [f, row] : per_triangle) {
    if (std::abs(row.violation_mm - report.median_depth_mm) <= window_mm) {
      kept.push_back(row);
    } else {
      ++report.rejected_outliers;
    }
  }
  std::sort(kept.begin(), kept.end(), [](const ConstraintRow& a, const ConstraintRow& b) { return a.source < b.source; });
  rows.insert(rows.end(), kept.begin(), kept.end());
  return report;
}

std::vector<VesselPairing> filter_vessel_pairings(std::vector<VesselPairing> pairings, double threshold_mm,
                                                  VesselFilterReport* report) {
  VesselFilterReport r;
  r.candidates = static_cast<int>(pairings.size());
  // One pairing per MRA segment: the nearest US point (ties: lowest US index).
  std::map<int, VesselPairing> per_segment;
  for (const VesselPairing& p : pairings) {
    auto [it, inserted] = per_segment.emplace(p.segment, p);
    if (!inserted) {
      const VesselPairing& held = it->second;
      if (p.distance_mm < held.distance_mm || (p.distance_mm == held.distance_mm && p.us_point < held.us_point)) {
        it->second = p;
      }
      ++r.rejected_same_segment;
    }
  }
  std::vector<VesselPairing> unique;
  for (const auto& [segment, p] : per_segment) unique.push_back(p);
  std::vector<VesselPairing> kept;
  if (!unique.empty()) {
    std::vector<double> d(unique.size());
    for (std::size_t i = 0; i < unique.size(); ++i) d[i] = unique[i].distance_mm;
    r.median_distance_mm = median_of(std::move(d));
    for (const VesselPairing& p : unique) {
      if (p.distance_mm >= r.median_distance_mm - threshold_mm && p.distance_mm <= r.median_distance_mm + threshold_mm) {
        kept.push_back(p);
      } else {
        ++r.rejected_distance;
      }
    }
  }
  std::sort(kept.begin(), kept.end(), [](const VesselPairing& a, const VesselPairing& b) { return a.us_point < b.us_point; });
  if (report) *report = r;
  return kept;
}

VesselFilterReport detect_vessel_contacts(const VesselSkeleton& mra_rest, const Positions& mra_x, int offset,
                                          const Positions& us_points, double threshold_mm, double max_force_n,
                                          std::vector<ConstraintRow>& rows) {
  VesselFilterReport report;
  if (us_points.rows() == 0 || mra_rest.edges.rows() == 0) return report;
  const SegmentSetIndex index(mra_x, mra_rest.edges);
  std::vector<VesselPairing> pairings(us_points.rows());
  for (Eigen::Index i = 0; i < us_points.rows(); ++i) {
    const Eigen::Vector3d p = us_points.row(i).transpose();
    const SegmentHit hit = index.closest(p);
    pairings[i] = {static_cast<int>(i), hit.segment, hit.t, hit.point, hit.distance_mm};
  }
  for (const VesselPairing& pair : filter_vessel_pairings(std::move(pairings), threshold_mm, &report)) {
    const int a = mra_rest.edges(pair.segment, 0), b = mra_rest.edges(pair.segment, 1);
    const Eigen::Vector3d xa = mra_x.row(a).transpose(), xb = mra_x.row(b).transpose();
    Eigen::Vector3d axis = xb - xa;
    axis = axis.norm() > 0 ? Eigen::Vector3d(axis.normalized()) : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d p = us_points.row(pair.us_point).transpose();
    for (const Eigen::Vector3d& n : orthonormal_complement(axis, pair.q_mm - p)) {
      ConstraintRow row;
      row.kind = ConstraintKind::kVessel;
      row.vertex_count = 2;
      row.vertices = {offset + a, offset + b, 0};
      row.weights = {1 - pair.t, pair.t, 0};
      row.normal = n;
      row.violation_mm = n.dot(pair.q_mm - p);
      row.lower_force_n = -max_force_n;
      row.upper_force_n = max_force_n;
      row.source = pair.us_point;
      rows.push_back(row);
    }
  }
  return report;
}

}  // namespace brainshift
