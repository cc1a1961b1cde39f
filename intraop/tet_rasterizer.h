// Rasterization of a tetrahedral mesh over a voxel grid: every (voxel centre, tet) pair
// with the centre inside the tet, with the centre's barycentric weights in it. The image
// update (§6.3, DESIGN.md §4) runs it on the rest mesh (forward field, "inside the
// model") and on the deformed mesh (backward map). Each tet visits only the voxel rows
// of its own bounding box, entering and leaving each row at the voxels solved from its
// four barycentric planes, so the cost is the covered voxel count, not voxels x tets,
// and no per-voxel scratch memory is used (the caller writes its outputs directly).
//
// Containment: voxel centre q (a continuous index) is in tet t when its four
// barycentric weights are all >= -kContainmentTolerance, so a centre on a face shared
// by several tets (or covered by overlapping, inverted deformed tets) is visited once per
// tet; the visits of one voxel come from one thread in increasing tet order, so "the
// lowest-index tet wins" (the rule of the image update) is one test in the visitor and
// does not depend on the thread count. Tets whose volume in index space is below
// kDegenerateVolume times the cube of their longest edge are skipped (they cover no
// voxel). Weights are affine in the index:
//     b(t, q) = B_t q + c_t,   sum_m b_m = 1,   sum_m b_m v_m = q   (v_m: vertices in index space).
#pragma once

#include "core/geometry.h"
#include "intraop/parallel_for.h"
#include "intraop/voxel_grid.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace brainshift {

inline constexpr double kContainmentTolerance = 1e-9;  // on barycentric weights (dimensionless)
inline constexpr double kDegenerateVolume = 1e-12;     // x (longest edge)^3, in index space

using TetIndices = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;  // #T x 4

// One visit: voxel (i, j, k), linear index `voxel` (Volume layout, i fastest), inside `tet`.
struct RasterHit {
  std::int64_t voxel, i, j, k;
  int tet;
  const Eigen::Matrix4d* barycentric_of_index;  // [B_t | c_t]
  Eigen::Vector4d weights() const {
    return barycentric_of_index->leftCols<3>() *
               Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)) +
           barycentric_of_index->col(3);
  }
};

// The per-tet preparation of a rasterization: barycentric maps, voxel boxes, tets per
// slab of k slices (in increasing tet order).
class TetRasterPlan {
 public:
  static constexpr std::int64_t kSlabThickness = 2;  // k slices per work unit

  // tets: #T x 4 node indices; node_positions_mm: #N x 3 RAS mm. Throws
  // std::invalid_argument on a node index outside [0, #N), naming the tet.
  TetRasterPlan(const TetIndices& tets, const Positions& node_positions_mm, const VoxelGrid& grid);

  // Calls visit(const RasterHit&) for every (voxel, tet) containment pair, slabs in
  // parallel on resolve_thread_count(thread_count) threads.
  template <typename Visit>
  void rasterize(int thread_count, Visit&& visit) const;

  int tet_count() const { return static_cast<int>(boxes_.size()); }
  // [B_t | c_t] of tet t (zero for a skipped tet, which is never visited).
  const Eigen::Matrix4d& barycentric_of_index(int t) const { return barycentric_of_index_[t]; }

 private:
  struct Box {
    bool skip = true;
    std::int64_t lo[3], hi[3];  // inclusive voxel index ranges
  };
  std::array<std::int64_t, 3> size_;
  std::vector<Eigen::Matrix4d> barycentric_of_index_;  // per tet
  std::vector<Box> boxes_;                             // per tet
  std::vector<std::int64_t> slab_begin_;               // #slabs + 1 offsets into slab_tets_
  std::vector<std::int32_t> slab_tets_;
};

template <typename Visit>
void TetRasterPlan::rasterize(int thread_count, Visit&& visit) const {
  const auto& n = size_;
  const auto slabs = static_cast<std::int64_t>(slab_begin_.size()) - 1;
  parallel_for(slabs, 1, thread_count, [&](std::int64_t s_begin, std::int64_t s_end) {
    for (std::int64_t s = s_begin; s < s_end; ++s) {
      const std::int64_t k_first = s * kSlabThickness;
      const std::int64_t k_last = std::min(n[2], k_first + kSlabThickness) - 1;
      for (std::int64_t e = slab_begin_[s]; e < slab_begin_[s + 1]; ++e) {
        const int t = slab_tets_[e];
        const Box& b = boxes_[t];
        const Eigen::Matrix4d& map = barycentric_of_index_[t];
        // Along a row b_m(i) = c_m + d_m i, and b_m >= -tol bounds i on one side:
        // i >= (-tol - c_m) / d_m for d_m > 0, i <= (-tol - c_m) / d_m for d_m < 0.
        double inv_d[4];
        for (int m = 0; m < 4; ++m) inv_d[m] = map(m, 0) != 0.0 ? 1.0 / map(m, 0) : 0.0;
        for (std::int64_t k = std::max(k_first, b.lo[2]); k <= std::min(k_last, b.hi[2]); ++k) {
          double c_k[4];
          for (int m = 0; m < 4; ++m) c_k[m] = map(m, 2) * static_cast<double>(k) + map(m, 3);
          for (std::int64_t j = b.lo[1]; j <= b.hi[1]; ++j) {
            double lo = static_cast<double>(b.lo[0]);
            double hi = static_cast<double>(b.hi[0]);
            for (int m = 0; m < 4; ++m) {
              const double bound = -kContainmentTolerance - (c_k[m] + map(m, 1) * static_cast<double>(j));
              if (map(m, 0) > 0) {
                lo = std::max(lo, bound * inv_d[m]);
              } else if (map(m, 0) < 0) {
                hi = std::min(hi, bound * inv_d[m]);
              } else if (bound > 0) {
                hi = lo - 1;
              }
            }
            lo = std::ceil(lo);  // the box bounds are integers: one rounding per row suffices
            hi = std::floor(hi);
            if (lo > hi) continue;
            const std::int64_t row = n[0] * (j + n[1] * k);
            for (auto i = static_cast<std::int64_t>(lo); i <= static_cast<std::int64_t>(hi); ++i) {
              visit(RasterHit{row + i, i, j, k, t, &map});
            }
          }
        }
      }
    }
  });
}

}  // namespace brainshift
