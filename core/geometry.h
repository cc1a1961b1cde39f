// Small geometric kernels shared by the engine: closest points on a segment and on a
// triangle, in millimetres, in whatever frame the inputs share.
#pragma once

#include <Eigen/Core>

#include <array>

namespace brainshift {

using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;  // #P x 3, mm

// Closest point of segment [a, b] to p: returns t in [0, 1] with q = (1 - t) a + t b.
double closest_segment_parameter(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b);

// Closest point of triangle (a, b, c) to p, as barycentric weights (wa, wb, wc),
// each >= 0 and summing to 1 (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closest_triangle_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Two unit vectors orthogonal to each other and to the unit vector d; n1 is the
// component of `preferred` orthogonal to d when that is not ~0.
std::array<Eigen::Vector3d, 2> orthonormal_complement(const Eigen::Vector3d& d,
                                                      const Eigen::Vector3d& preferred);

}  // namespace brainshift
