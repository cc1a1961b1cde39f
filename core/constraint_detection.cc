#include "core/constraint_detection.h"

#include "core/spatial_search.h"

#include <algorithm>
#include <map>

namespace brainshift {

void detect_dura_contacts(const PnTriangleSurface& dura, const Positions& x, const std::vector<int>& vertices,
                          ConstraintKind kind, std::vector<ConstraintRow>& rows) {
  for (int v : vertices) {
    const Eigen::Vector3d xj = x.row(v).transpose();
    const SurfaceProjection proj = dura.project(xj);
    ConstraintRow row;
    row.kind = kind;
    row.vertex_count = 1;
    row.vertices = {v, 0, 0};
    row.weights = {1, 0, 0};
    row.normal = -proj.outward_normal;
    row.violation_mm = row.normal.dot(xj - proj.point);
    if (kind == ConstraintKind::kDuraUnilateral) row.lower_force_n = 0;
    row.source = v;
    rows.push_back(row);
  }
}

void detect_probe_contacts(const Triangles& triangles, const Positions& x, const Positions& footprint,
                           std::vector<ConstraintRow>& rows) {
  if (footprint.rows() == 0) return;
  const TriangleSetIndex index(x, triangles);
  const Positions normals = vertex_normals(SurfaceMesh{x, triangles});
  for (Eigen::Index i = 0; i < footprint.rows(); ++i) {
    const Eigen::Vector3d p = footprint.row(i).transpose();
    const TriangleHit hit = index.closest(p);
    ConstraintRow row;
    row.kind = ConstraintKind::kProbe;
    row.vertex_count = 3;
    for (int a = 0; a < 3; ++a) {
      row.vertices[a] = triangles(hit.triangle, a);
      row.weights[a] = hit.barycentric[a];
    }
    // The surface normal interpolated from the vertex normals at q: continuous from
    // one triangle to the next, so a footprint point sliding across an edge does not
    // flip its force direction between steps (the paper uses the flat normal).
    Eigen::Vector3d smooth = Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a) smooth += hit.barycentric[a] * normals.row(triangles(hit.triangle, a)).transpose();
    row.normal = smooth.norm() > 0 ? Eigen::Vector3d(-smooth.normalized())
                                   : Eigen::Vector3d(-triangle_normal(triangles, hit.triangle, x));
    row.violation_mm = row.normal.dot(hit.point - p);
    row.lower_force_n = 0;
    row.source = static_cast<int>(i);
    rows.push_back(row);
  }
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
    std::sort(d.begin(), d.end());
    const std::size_t n = d.size();
    r.median_distance_mm = n % 2 ? d[n / 2] : 0.5 * (d[n / 2 - 1] + d[n / 2]);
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
