// Rasterization of a tetrahedral mesh over a voxel grid: for every voxel centre, the
// tet that contains it and that point's barycentric weights in it. The image update
// (§6.3, DESIGN.md §4) runs it on the rest mesh (forward field, "inside the model") and
// on the deformed mesh (backward map): each tet visits only the voxel rows of its own
// bounding box, with the exact entry and exit voxel of each row solved from its
// barycentric planes, so the cost is the covered voxel count, not voxels x tets.
//
// Containment: voxel centre q (a continuous index) is in tet t when its four
// barycentric weights are all >= -kContainmentTolerance. A centre on a face shared by
// several tets (or covered by overlapping, inverted deformed tets) belongs to the
// lowest-index tet that contains it. Tets whose volume in index space is below
// kDegenerateVolume times the cube of their longest edge are skipped (they cover no
// voxel). Weights are affine in the index, so they are computed in voxel units:
//     b(t, q) = B_t q + c_t,  sum_m b_m = 1,  sum_m b_m v_m = q  (v_m the tet's vertices in index space).
// Results do not depend on the thread count: each voxel slab is rasterized by one thread
// visiting its tets in increasing index order.
#pragma once

#include "core/geometry.h"
#include "intraop/voxel_grid.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace brainshift {

inline constexpr double kContainmentTolerance = 1e-9;  // on barycentric weights (dimensionless)
inline constexpr double kDegenerateVolume = 1e-12;     // x (longest edge)^3, in index space

using TetIndices = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;  // #T x 4

class TetRaster {
 public:
  // tets: #T x 4 node indices; node_positions_mm: #N x 3 RAS mm. Throws
  // std::invalid_argument on a node index outside [0, #N), naming the tet.
  TetRaster(const TetIndices& tets, const Positions& node_positions_mm, const VoxelGrid& grid, int thread_count);

  // Containing tet of voxel linear index v (Volume layout, i fastest), -1 when none.
  std::int32_t containing_tet(std::int64_t v) const { return containing_tet_[v]; }
  const std::vector<std::int32_t>& containing_tets() const { return containing_tet_; }
  std::int64_t inside_count() const { return inside_count_; }
  // Barycentric weights of the continuous index q in tet t (t not degenerate).
  Eigen::Vector4d weights(int t, const Eigen::Vector3d& q) const {
    return barycentric_of_index_[t].leftCols<3>() * q + barycentric_of_index_[t].col(3);
  }

 private:
  std::vector<Eigen::Matrix4d> barycentric_of_index_;  // per tet: [B_t | c_t]
  std::vector<std::int32_t> containing_tet_;
  std::int64_t inside_count_ = 0;
};

}  // namespace brainshift
