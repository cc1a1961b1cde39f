#include "core/mesh_quality.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

namespace brainshift {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Dihedral angle at edge (a, b) between faces (a, b, c) and (a, b, d), radians.
double dihedral(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Eigen::Vector3d& d) {
  const Eigen::Vector3d e = (b - a).normalized();
  const Eigen::Vector3d u = (c - a) - (c - a).dot(e) * e;
  const Eigen::Vector3d v = (d - a) - (d - a).dot(e) * e;
  return std::acos(std::clamp(u.normalized().dot(v.normalized()), -1.0, 1.0));
}

// 3 r_in / r_circ of the tet (a, b, c, d).
double radius_ratio(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& d) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ad = d - a;
  const double six_volume = std::abs(ab.dot(ac.cross(ad)));
  const double area = 0.5 * (ab.cross(ac).norm() + ab.cross(ad).norm() + ac.cross(ad).norm() +
                             (c - b).cross(d - b).norm());
  const double r_in = six_volume / (2.0 * area);  // 3 V / A
  // Circumcentre offset from a: (|ab|^2 ac x ad + |ac|^2 ad x ab + |ad|^2 ab x ac) / (2 * 6V signed).
  const double signed_six_volume = ab.dot(ac.cross(ad));
  if (signed_six_volume == 0) return 0;
  const Eigen::Vector3d o = (ab.squaredNorm() * ac.cross(ad) + ac.squaredNorm() * ad.cross(ab) +
                             ad.squaredNorm() * ab.cross(ac)) / (2.0 * signed_six_volume);
  return 3.0 * r_in / o.norm();
}

constexpr std::array<std::array<int, 4>, 6> kEdges = {
    {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}, {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}}};

}  // namespace

double min_dihedral_deg(const std::array<Eigen::Vector3d, 4>& p) {
  double angle = 180;
  for (const auto& e : kEdges) angle = std::min(angle, dihedral(p[e[0]], p[e[1]], p[e[2]], p[e[3]]) * 180.0 / kPi);
  return angle;
}

double radius_ratio(const std::array<Eigen::Vector3d, 4>& p) { return radius_ratio(p[0], p[1], p[2], p[3]); }

double min_dihedral_deg(const TetMesh& mesh, int t) {
  std::array<Eigen::Vector3d, 4> p;
  for (int c = 0; c < 4; ++c) p[c] = mesh.rest_positions_mm.row(mesh.tets(t, c)).transpose();
  return min_dihedral_deg(p);
}

MeshQuality mesh_quality(const TetMesh& mesh) {
  MeshQuality q;
  q.nodes = mesh.node_count();
  q.tets = mesh.tet_count();
  if (q.tets == 0) return q;
  q.min_dihedral_deg = std::numeric_limits<double>::infinity();
  q.min_radius_ratio = std::numeric_limits<double>::infinity();
  q.min_edge_mm = std::numeric_limits<double>::infinity();
  double edge_sum = 0, ratio_sum = 0;
  for (int t = 0; t < q.tets; ++t) {
    std::array<Eigen::Vector3d, 4> p;
    for (int c = 0; c < 4; ++c) p[c] = mesh.rest_positions_mm.row(mesh.tets(t, c)).transpose();
    double tet_min = 180;
    for (const auto& e : kEdges) {
      const double angle = dihedral(p[e[0]], p[e[1]], p[e[2]], p[e[3]]) * 180.0 / kPi;
      tet_min = std::min(tet_min, angle);
      q.max_dihedral_deg = std::max(q.max_dihedral_deg, angle);
      const double length = (p[e[0]] - p[e[1]]).norm();
      edge_sum += length;
      q.min_edge_mm = std::min(q.min_edge_mm, length);
      q.max_edge_mm = std::max(q.max_edge_mm, length);
    }
    q.min_dihedral_deg = std::min(q.min_dihedral_deg, tet_min);
    q.tets_below_5_deg += tet_min < 5.0;
    const double ratio = radius_ratio(p[0], p[1], p[2], p[3]);
    q.min_radius_ratio = std::min(q.min_radius_ratio, ratio);
    ratio_sum += ratio;
    q.volume_mm3 += std::abs(mesh.signed_volume(t, mesh.rest_positions_mm));
  }
  q.mean_edge_mm = edge_sum / (6.0 * q.tets);
  q.mean_radius_ratio = ratio_sum / q.tets;
  return q;
}

std::string to_string(const MeshQuality& q) {
  std::ostringstream s;
  s.precision(3);
  s << q.nodes << " nodes, " << q.tets << " tets, dihedral " << q.min_dihedral_deg << "-"
    << q.max_dihedral_deg << " deg (" << q.tets_below_5_deg << " tets under 5 deg), radius ratio min "
    << q.min_radius_ratio << " mean " << q.mean_radius_ratio << ", edges " << q.min_edge_mm << "-"
    << q.max_edge_mm << " mm (mean " << q.mean_edge_mm << "), volume " << q.volume_mm3 / 1000.0 << " cm^3";
  return s.str();
}

}  // namespace brainshift
