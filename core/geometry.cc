#include "core/geometry.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace brainshift {

double closest_segment_parameter(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return 0.0;
  return std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
}

Eigen::Vector3d closest_triangle_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return {1, 0, 0};  // degenerate triangle: its first vertex
  const double v = vb / denom, w = vc / denom;
  return {1 - v - w, v, w};
}

std::array<Eigen::Vector3d, 2> orthonormal_complement(const Eigen::Vector3d& d,
                                                      const Eigen::Vector3d& preferred) {
  Eigen::Vector3d n1 = preferred - preferred.dot(d) * d;
  if (n1.norm() < 1e-9 * std::max(1.0, preferred.norm())) {
    // any vector not parallel to d
    const Eigen::Vector3d axis = std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    n1 = axis - axis.dot(d) * d;
  }
  n1.normalize();
  return {n1, d.cross(n1).normalized()};
}

}  // namespace brainshift
