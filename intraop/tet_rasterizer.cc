#include "intraop/tet_rasterizer.h"

#include <Eigen/LU>

#include <stdexcept>
#include <string>

namespace brainshift {

TetRasterPlan::TetRasterPlan(const TetIndices& tets, const Positions& node_positions_mm, const VoxelGrid& grid)
    : size_(grid.size()) {
  const int tet_count = static_cast<int>(tets.rows());
  const int node_count = static_cast<int>(node_positions_mm.rows());
  const auto& n = size_;
  barycentric_of_index_.assign(tet_count, Eigen::Matrix4d::Zero());
  boxes_.assign(tet_count, Box{});

  for (int t = 0; t < tet_count; ++t) {
    Eigen::Matrix<double, 3, 4> v;  // vertices in index space
    for (int m = 0; m < 4; ++m) {
      const int node = tets(t, m);
      if (node < 0 || node >= node_count) {
        throw std::invalid_argument("rasterize tets: tet " + std::to_string(t) + " has node " + std::to_string(node) +
                                    " outside [0, " + std::to_string(node_count) + ")");
      }
      v.col(m) = grid.index_of_ras(node_positions_mm.row(node).transpose());
    }
    Eigen::Matrix3d edges;
    edges << v.col(1) - v.col(0), v.col(2) - v.col(0), v.col(3) - v.col(0);
    double longest = 0;
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) longest = std::max(longest, (v.col(a) - v.col(b)).norm());
    }
    const double det = edges.determinant();
    if (!std::isfinite(det) || std::abs(det) <= kDegenerateVolume * longest * longest * longest) continue;
    const Eigen::Matrix3d inv = edges.inverse();  // (b1, b2, b3) = inv (q - v0)
    Eigen::Matrix4d& map = barycentric_of_index_[t];
    map.block<3, 3>(1, 0) = inv;
    map.block<3, 1>(1, 3) = -inv * v.col(0);
    map.row(0) = -map.block<3, 4>(1, 0).colwise().sum();
    map(0, 3) += 1.0;
    Box& box = boxes_[t];
    box.skip = false;
    for (int a = 0; a < 3; ++a) {
      const double lo = std::ceil(v.row(a).minCoeff() - kIndexSnap);
      const double hi = std::floor(v.row(a).maxCoeff() + kIndexSnap);
      if (lo > static_cast<double>(n[a] - 1) || hi < 0) {
        box.skip = true;
        break;
      }
      box.lo[a] = static_cast<std::int64_t>(std::max(lo, 0.0));
      box.hi[a] = static_cast<std::int64_t>(std::min(hi, static_cast<double>(n[a] - 1)));
      if (box.lo[a] > box.hi[a]) {
        box.skip = true;
        break;
      }
    }
  }

  // Tets per slab, in increasing tet order (counting sort).
  const std::int64_t slabs = (n[2] + kSlabThickness - 1) / kSlabThickness;
  slab_begin_.assign(slabs + 1, 0);
  for (const Box& b : boxes_) {
    if (b.skip) continue;
    for (std::int64_t s = b.lo[2] / kSlabThickness; s <= b.hi[2] / kSlabThickness; ++s) ++slab_begin_[s + 1];
  }
  for (std::int64_t s = 0; s < slabs; ++s) slab_begin_[s + 1] += slab_begin_[s];
  slab_tets_.resize(slab_begin_[slabs]);
  std::vector<std::int64_t> fill(slab_begin_.begin(), slab_begin_.end() - 1);
  for (int t = 0; t < tet_count; ++t) {
    const Box& b = boxes_[t];
    if (b.skip) continue;
    for (std::int64_t s = b.lo[2] / kSlabThickness; s <= b.hi[2] / kSlabThickness; ++s) slab_tets_[fill[s]++] = t;
  }
}

}  // namespace brainshift
