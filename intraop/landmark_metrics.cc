#include "intraop/landmark_metrics.h"

#include "core/barycentric_mapping.h"
#include "core/rigid_icp.h"
#include "core/spatial_search.h"
#include "intraop/voxel_grid.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

void check_same_rows(const Positions& a, const Positions& b, const char* a_name, const char* b_name) {
  if (a.rows() != b.rows()) {
    throw std::invalid_argument(std::string(a_name) + " has " + std::to_string(a.rows()) + " points, " + b_name +
                                " has " + std::to_string(b.rows()) + ": landmarks are paired by row");
  }
}

}  // namespace

DistanceStats distance_stats(const std::vector<double>& distances_mm) {
  if (distances_mm.empty()) throw std::invalid_argument("distance statistics of an empty list");
  DistanceStats s;
  s.count = static_cast<int>(distances_mm.size());
  double sum = 0;
  for (std::size_t i = 0; i < distances_mm.size(); ++i) {
    const double d = distances_mm[i];
    if (!std::isfinite(d) || d < 0) {
      throw std::invalid_argument("distance statistics: distance " + std::to_string(i) + " is " + std::to_string(d));
    }
    sum += d;
    s.max_mm = std::max(s.max_mm, d);
  }
  s.mean_mm = sum / s.count;
  if (s.count > 1) {
    double squares = 0;
    for (double d : distances_mm) squares += (d - s.mean_mm) * (d - s.mean_mm);
    s.sd_mm = std::sqrt(squares / (s.count - 1));
  }
  return s;
}

std::vector<double> paired_distances(const Positions& a_mm, const Positions& b_mm) {
  check_same_rows(a_mm, b_mm, "the first point list", "the second");
  std::vector<double> d(a_mm.rows());
  for (Eigen::Index i = 0; i < a_mm.rows(); ++i) d[i] = (a_mm.row(i) - b_mm.row(i)).norm();
  return d;
}

double percent_shift_corrected(double mean_before_mm, double mean_after_mm) {
  if (!(mean_before_mm > 0)) {
    throw std::invalid_argument("% of shift corrected: the mean distance before correction is " +
                                std::to_string(mean_before_mm) + " mm (no shift to correct)");
  }
  return 100.0 * (1.0 - mean_after_mm / mean_before_mm);
}

Positions map_points(const Positions& preop_mm, const ForwardFieldFunction& u) {
  Positions out(preop_mm.rows(), 3);
  for (Eigen::Index i = 0; i < preop_mm.rows(); ++i) {
    const Eigen::Vector3d x = preop_mm.row(i).transpose();
    out.row(i) = (x + u(x)).transpose();
  }
  return out;
}

Positions map_points(const Positions& preop_mm, const VectorVolume& field_mm) {
  check_voxel_count(field_mm, "the displacement field");
  const VoxelGrid grid(field_mm);
  Positions out(preop_mm.rows(), 3);
  for (Eigen::Index i = 0; i < preop_mm.rows(); ++i) {
    const Eigen::Vector3d x = preop_mm.row(i).transpose();
    const auto u = sample_trilinear(field_mm, grid, x);
    if (!u) {
      std::ostringstream msg;
      msg << "landmark " << i << " at (" << x.transpose() << ") mm is outside the displacement field's grid";
      throw std::invalid_argument(msg.str());
    }
    out.row(i) = (x + *u).transpose();
  }
  return out;
}

Positions map_points(const Positions& preop_mm, const TetMesh& mesh, const Positions& deformed_positions_mm) {
  check_same_rows(deformed_positions_mm, mesh.rest_positions_mm, "the deformed positions", "the mesh");
  if (preop_mm.rows() == 0) return Positions(0, 3);
  return BarycentricMapping(mesh, preop_mm).apply(deformed_positions_mm);
}

LandmarkComparison compare_landmarks(const Positions& preop_mm, const Positions& intraop_true_mm,
                                     const Positions& mapped_mm) {
  check_same_rows(preop_mm, intraop_true_mm, "the preop landmarks", "the intraop landmarks");
  check_same_rows(preop_mm, mapped_mm, "the preop landmarks", "the mapped landmarks");
  if (preop_mm.rows() == 0) throw std::invalid_argument("compare landmarks: no landmarks");
  LandmarkComparison c;
  c.before_mm = paired_distances(intraop_true_mm, preop_mm);
  c.after_mm = paired_distances(intraop_true_mm, mapped_mm);
  c.before = distance_stats(c.before_mm);
  c.after = distance_stats(c.after_mm);
  c.percent_shift_corrected = percent_shift_corrected(c.before.mean_mm, c.after.mean_mm);
  if (preop_mm.rows() >= 3) {
    const Positions rigid = fit_rigid(preop_mm, intraop_true_mm).apply(preop_mm);
    c.best_rigid_residual = distance_stats(paired_distances(intraop_true_mm, rigid));
  }
  return c;
}

StructurePairing closest_point_unique_pairing(const Positions& query_mm, const Positions& reference_mm) {
  if (query_mm.rows() == 0 || reference_mm.rows() == 0) {
    throw std::invalid_argument("closest-point pairing: " + std::to_string(query_mm.rows()) + " query and " +
                                std::to_string(reference_mm.rows()) + " reference points (both must be non-empty)");
  }
  const PointCloudIndex index(reference_mm);
  const auto query_count = static_cast<int>(query_mm.rows());
  std::vector<int> nearest(query_count);
  std::vector<double> distance(query_count);
  std::vector<int> owner(reference_mm.rows(), -1);  // the closest query row claiming each reference row
  for (int q = 0; q < query_count; ++q) {
    double d2 = 0;
    nearest[q] = index.nearest(query_mm.row(q).transpose(), &d2);
    distance[q] = std::sqrt(d2);
    int& o = owner[nearest[q]];
    if (o < 0 || distance[q] < distance[o]) o = q;  // strict: a tie keeps the lower row
  }
  StructurePairing p;
  p.reference_of_query.assign(query_count, -1);
  for (int q = 0; q < query_count; ++q) {
    if (owner[nearest[q]] != q) continue;
    p.reference_of_query[q] = nearest[q];
    p.distances_mm.push_back(distance[q]);
  }
  if (!p.distances_mm.empty()) p.stats = distance_stats(p.distances_mm);
  p.percent_associated = 100.0 * static_cast<double>(p.distances_mm.size()) / query_count;
  return p;
}

}  // namespace brainshift
