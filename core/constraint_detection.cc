#include "core/constraint_detection.h"

#include "core/spatial_search.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace brainshift {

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

Eigen::Vector3d probe_face_normal(const Positions& footprint, const Eigen::Vector3d& interior) {
  if (footprint.rows() == 0) throw std::invalid_argument("probe face: no footprint point");
  const Eigen::Vector3d centre = footprint.colwise().mean().transpose();
  if (footprint.rows() < 3) return (interior - centre).normalized();
  std::vector<int> all(footprint.rows());
  for (int i = 0; i < static_cast<int>(all.size()); ++i) all[i] = i;
  Eigen::Vector3d n = plane_normal(footprint, all);
  if (n.dot(interior - centre) < 0) n = -n;
  return n.normalized();
}

ProbeFilterReport detect_probe_contacts(const Triangles& faces, const Positions& x, const Positions& footprint,
                                        const Eigen::Vector3d& beam, const ProbeRowOptions& options,
                                        int vertex_offset, std::vector<int>& contact_nodes,
                                        std::vector<ConstraintRow>& rows) {
  ProbeFilterReport report;
  if (footprint.rows() == 0) return report;
  if (!(std::abs(beam.norm() - 1) < 1e-6)) {
    throw std::invalid_argument("probe contacts: the beam direction has norm " + std::to_string(beam.norm()) +
                                ", expected a unit vector");
  }
  if (!(options.patch_force_bound_n > 0) || !(options.outlier_threshold_mm > 0) || !(options.spacing_mm > 0) ||
      !(options.search_radius_mm > 0) || !(options.face_roughness_limit_mm > 0)) {
    throw std::invalid_argument("probe contacts: force bound " + std::to_string(options.patch_force_bound_n) +
                                " N, outlier threshold " + std::to_string(options.outlier_threshold_mm) +
                                " mm, spacing " + std::to_string(options.spacing_mm) + " mm, search radius " +
                                std::to_string(options.search_radius_mm) + " mm and face roughness limit " +
                                std::to_string(options.face_roughness_limit_mm) + " mm must be > 0");
  }
  // Area-weighted outward normals and a third of the face areas, per boundary node.
  std::map<int, std::pair<Eigen::Vector3d, double>> boundary;  // node -> (normal sum, area)
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = x.row(faces(f, 0)).transpose(), b = x.row(faces(f, 1)).transpose(),
                          c = x.row(faces(f, 2)).transpose();
    const Eigen::Vector3d twice_area_normal = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) {
      auto& [normal, area] = boundary.try_emplace(faces(f, k), Eigen::Vector3d::Zero(), 0.0).first->second;
      normal += twice_area_normal;
      area += twice_area_normal.norm() / 6;
    }
  }
  // A node is shadowed when the ray from it towards the probe crosses a boundary face
  // that is not its own farther than d_t (the depth noise of the face) and within the
  // search radius: brain tissue lies between it and the probe. Nearer faces are those of
  // its own surface cap (thin boundary tets), pressed with it.
  const TriangleSetIndex face_index(x, faces);
  const double reach_mm = options.search_radius_mm;
  const auto shadowed = [&](int node, const Eigen::Vector3d& xb) {
    for (const TriangleHit& hit : face_index.within(xb - 0.5 * reach_mm * beam, 0.5 * reach_mm)) {
      const int f = hit.triangle;
      if (faces(f, 0) == node || faces(f, 1) == node || faces(f, 2) == node) continue;
      double t = 0;
      Eigen::Vector3d w;
      if (line_hits_triangle(xb, -beam, x.row(faces(f, 0)).transpose(), x.row(faces(f, 1)).transpose(),
                             x.row(faces(f, 2)).transpose(), &t, &w) &&
          t > options.outlier_threshold_mm && t <= reach_mm) {
        return true;
      }
    }
    return false;
  };
  // The face as a height field over the plane across the beam: lateral coordinates
  // s = (e1 . p, e2 . p), height n . p.
  const std::array<Eigen::Vector3d, 2> across = orthonormal_complement(beam, Eigen::Vector3d::UnitX());
  const auto lateral = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(across[0].dot(p), across[1].dot(p)); };
  const PointCloudIndex index(footprint);
  const double rim_mm = 0.75 * options.spacing_mm, fit_radius_mm = 1.5 * options.spacing_mm;
  const double spacing2 = options.spacing_mm * options.spacing_mm;
  std::vector<ConstraintRow> candidates;
  for (const auto& [node, normal_area] : boundary) {
    const Eigen::Vector3d xb = x.row(node).transpose();
    const Eigen::Vector2d sb = lateral(xb);
    // The footprint points near the node across the beam.
    std::vector<int> near;
    double nearest_mm = std::numeric_limits<double>::infinity();
    for (int i : index.within(xb, options.search_radius_mm)) {
      const double d = (lateral(footprint.row(i).transpose()) - sb).norm();
      nearest_mm = std::min(nearest_mm, d);
      if (d <= fit_radius_mm) near.push_back(i);
    }
    if (nearest_mm > rim_mm) continue;                                  // beyond the rim of the face
    if (!(normal_area.first.normalized().dot(beam) < -0.5)) continue;  // a side or the far side of the brain
    if (shadowed(node, xb)) continue;                                   // a fold between it and the probe
    ++report.candidates;
    // Face height at the node: the least-squares plane h = c0 + c . (s - sb) through the
    // nearby points, weighted exp(-|s - sb|^2 / (2 h^2)), its slope c damped by two rows
    // (h / 2) sqrt(sum w) c_k = 0: a plane whose points spread less than about h / 2 in a
    // direction (a line of points at the rim) is not trusted to extrapolate across it.
    Eigen::MatrixXd a(near.size() + 2, 3);
    Eigen::VectorXd heights(near.size() + 2);
    double weight_sum = 0;
    for (std::size_t k = 0; k < near.size(); ++k) {
      const Eigen::Vector3d p = footprint.row(near[k]).transpose();
      const Eigen::Vector2d ds = lateral(p) - sb;
      const double w = std::exp(-ds.squaredNorm() / (2 * spacing2));
      const double root_w = std::sqrt(w);
      a.row(k) << root_w, root_w * ds.transpose();
      heights[k] = root_w * beam.dot(p);
      weight_sum += w;
    }
    const double damping = 0.5 * options.spacing_mm * std::sqrt(weight_sum);
    a.row(near.size()) << 0, damping, 0;
    a.row(near.size() + 1) << 0, 0, damping;
    heights.tail<2>().setZero();
    const Eigen::Vector3d plane = a.colPivHouseholderQr().solve(heights);
    // The face's roughness there: the weighted RMS deviation of the points from the plane.
    const Eigen::VectorXd deviations = heights.head(near.size()) - a.topRows(near.size()) * plane;
    if (deviations.squaredNorm() > options.face_roughness_limit_mm * options.face_roughness_limit_mm * weight_sum) {
      ++report.rejected_rough;  // a sulcus or a hole of the footprint: the height at the node is not known
      continue;
    }
    const double face_height_mm = plane[0];
    ConstraintRow row;
    row.kind = ConstraintKind::kProbe;
    row.vertex_count = 1;
    row.vertices = {vertex_offset, 0, 0};  // numbered below
    row.weights = {1, 0, 0};
    row.normal = beam;
    row.violation_mm = beam.dot(xb) - face_height_mm;
    row.lower_force_n = 0;
    row.upper_force_n = options.patch_force_bound_n * normal_area.second / spacing2;
    row.source = node;
    candidates.push_back(row);
  }
  if (candidates.empty()) return report;
  std::vector<double> depths, deviations;
  for (const ConstraintRow& row : candidates) depths.push_back(row.violation_mm);
  report.median_depth_mm = median_of(depths);
  for (double d : depths) deviations.push_back(std::abs(d - report.median_depth_mm));
  const double window_mm = std::max(options.outlier_threshold_mm, 3 * 1.4826 * median_of(deviations));
  for (ConstraintRow& row : candidates) {  // ordered by node (std::map)
    if (std::abs(row.violation_mm - report.median_depth_mm) > window_mm) {
      ++report.rejected_outliers;
      continue;
    }
    row.vertices[0] = vertex_offset + static_cast<int>(contact_nodes.size());
    contact_nodes.push_back(row.source);
    rows.push_back(row);
  }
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
                                          const Positions& us_points, const Positions& edge_normals,
                                          const Positions& pairing_points, double threshold_mm, double max_force_n,
                                          std::vector<ConstraintRow>& rows) {
  VesselFilterReport report;
  if (edge_normals.rows() != 0 && edge_normals.rows() != us_points.rows()) {
    throw std::invalid_argument("vessel contacts: " + std::to_string(edge_normals.rows()) + " edge normals for " +
                                std::to_string(us_points.rows()) + " US vessel points");
  }
  if (us_points.rows() == 0 || mra_rest.edges.rows() == 0) return report;
  const bool rest_frame = pairing_points.rows() != 0;
  if (rest_frame && pairing_points.rows() != us_points.rows()) {
    throw std::invalid_argument("vessel contacts: " + std::to_string(pairing_points.rows()) + " pairing points for " +
                                std::to_string(us_points.rows()) + " US vessel points");
  }
  // Pairs by the closest segment: of the rest skeleton to the mapped point, or of the
  // current skeleton to the US point.
  const SegmentSetIndex index(rest_frame ? mra_rest.points_mm : mra_x, mra_rest.edges);
  std::vector<VesselPairing> pairings(us_points.rows());
  for (Eigen::Index i = 0; i < us_points.rows(); ++i) {
    const Eigen::Vector3d p = (rest_frame ? pairing_points : us_points).row(i).transpose();
    const SegmentHit hit = index.closest(p);
    pairings[i] = {static_cast<int>(i), hit.segment, hit.t, hit.point, hit.distance_mm};
  }
  for (const VesselPairing& pair : filter_vessel_pairings(std::move(pairings), threshold_mm, &report)) {
    const int a = mra_rest.edges(pair.segment, 0), b = mra_rest.edges(pair.segment, 1);
    const Eigen::Vector3d xa = mra_x.row(a).transpose(), xb = mra_x.row(b).transpose();
    Eigen::Vector3d axis = xb - xa;
    axis = axis.norm() > 0 ? Eigen::Vector3d(axis.normalized()) : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d q = (1 - pair.t) * xa + pair.t * xb;  // the paired point, now
    const Eigen::Vector3d p = us_points.row(pair.us_point).transpose();
    // The first normal: along the gap, or across the sweep's edge for a point whose vessel
    // the edge cuts (constraint_detection.h).
    Eigen::Vector3d first = q - p;
    bool edge_cut = false;
    if (edge_normals.rows() != 0) {
      const Eigen::Vector3d e = edge_normals.row(pair.us_point).transpose();
      const Eigen::Vector3d across = e - e.dot(axis) * axis;
      if (across.norm() >= kEdgeAcrossMin) {
        first = across;
        edge_cut = true;
        ++report.edge_one_sided;
      }
    }
    const std::array<Eigen::Vector3d, 2> normals = orthonormal_complement(axis, first);
    for (int k = 0; k < 2; ++k) {
      const bool one_sided = edge_cut && k == 0;  // the vessel beyond the visible centre, not inside it
      const Eigen::Vector3d n = one_sided ? Eigen::Vector3d(-normals[0]) : normals[k];
      ConstraintRow row;
      row.kind = ConstraintKind::kVessel;
      row.vertex_count = 2;
      row.vertices = {offset + a, offset + b, 0};
      row.weights = {1 - pair.t, pair.t, 0};
      row.normal = n;
      row.violation_mm = n.dot(q - p);
      row.lower_force_n = one_sided ? 0.0 : -max_force_n;
      row.upper_force_n = max_force_n;
      row.source = pair.us_point;
      rows.push_back(row);
    }
  }
  return report;
}

}  // namespace brainshift
