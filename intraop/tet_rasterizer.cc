#include "intraop/tet_rasterizer.h"

#include "intraop/parallel_for.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

constexpr std::int64_t kSlabThickness = 2;  // k slices per work unit

struct TetBox {
  bool skip = true;
  std::int64_t lo[3], hi[3];  // inclusive voxel index range
};

}  // namespace

TetRaster::TetRaster(const TetIndices& tets, const Positions& node_positions_mm, const VoxelGrid& grid,
                     int thread_count) {
  const int tet_count = static_cast<int>(tets.rows());
  const int node_count = static_cast<int>(node_positions_mm.rows());
  const auto& n = grid.size();
  barycentric_of_index_.assign(tet_count, Eigen::Matrix4d::Zero());
  std::vector<TetBox> boxes(tet_count);

  // Per tet: vertices in index space, barycentric map, voxel bounding box.
  for (int t = 0; t < tet_count; ++t) {
    Eigen::Matrix<double, 3, 4> v;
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
    TetBox& box = boxes[t];
    box.skip = false;
    for (int a = 0; a < 3; ++a) {
      const double lo = std::ceil(v.row(a).minCoeff() - kIndexSnap);
      const double hi = std::floor(v.row(a).maxCoeff() + kIndexSnap);
      box.lo[a] = static_cast<std::int64_t>(std::max(lo, 0.0));
      box.hi[a] = static_cast<std::int64_t>(std::min(hi, static_cast<double>(n[a] - 1)));
      if (lo > static_cast<double>(n[a] - 1) || hi < 0 || box.lo[a] > box.hi[a]) box.skip = true;
    }
  }

  // Tets per slab of k slices, in increasing tet order (counting sort).
  const std::int64_t slabs = (n[2] + kSlabThickness - 1) / kSlabThickness;
  std::vector<std::int64_t> slab_begin(slabs + 1, 0);
  for (const TetBox& b : boxes) {
    if (b.skip) continue;
    for (std::int64_t s = b.lo[2] / kSlabThickness; s <= b.hi[2] / kSlabThickness; ++s) ++slab_begin[s + 1];
  }
  for (std::int64_t s = 0; s < slabs; ++s) slab_begin[s + 1] += slab_begin[s];
  std::vector<std::int32_t> slab_tets(slab_begin[slabs]);
  {
    std::vector<std::int64_t> fill(slab_begin.begin(), slab_begin.end() - 1);
    for (int t = 0; t < tet_count; ++t) {
      const TetBox& b = boxes[t];
      if (b.skip) continue;
      for (std::int64_t s = b.lo[2] / kSlabThickness; s <= b.hi[2] / kSlabThickness; ++s) slab_tets[fill[s]++] = t;
    }
  }

  containing_tet_.assign(static_cast<std::size_t>(grid.voxel_count()), -1);
  std::vector<std::int64_t> slab_inside(slabs, 0);
  parallel_for(slabs, 1, thread_count, [&](std::int64_t s_begin, std::int64_t s_end) {
    for (std::int64_t s = s_begin; s < s_end; ++s) {
      const std::int64_t k_begin = s * kSlabThickness;
      const std::int64_t k_end = std::min(n[2], k_begin + kSlabThickness);  // exclusive
      std::int64_t inside = 0;
      for (std::int64_t e = slab_begin[s]; e < slab_begin[s + 1]; ++e) {
        const int t = slab_tets[e];
        const TetBox& b = boxes[t];
        const Eigen::Matrix4d& map = barycentric_of_index_[t];
        for (std::int64_t k = std::max(k_begin, b.lo[2]); k <= std::min(k_end - 1, b.hi[2]); ++k) {
          for (std::int64_t j = b.lo[1]; j <= b.hi[1]; ++j) {
            // Along the row, b_m(i) = c_m + d_m i >= -tol bounds i on one side.
            double lo = static_cast<double>(b.lo[0]);
            double hi = static_cast<double>(b.hi[0]);
            for (int m = 0; m < 4 && lo <= hi; ++m) {
              const double c = map(m, 1) * j + map(m, 2) * k + map(m, 3);
              const double d = map(m, 0);
              const double bound = (-kContainmentTolerance - c);
              if (d > 0) {
                lo = std::max(lo, std::ceil(bound / d));
              } else if (d < 0) {
                hi = std::min(hi, std::floor(bound / d));
              } else if (c < -kContainmentTolerance) {
                hi = lo - 1;
              }
            }
            if (lo > hi) continue;
            const std::int64_t row = n[0] * (j + n[1] * k);
            for (auto i = static_cast<std::int64_t>(lo); i <= static_cast<std::int64_t>(hi); ++i) {
              std::int32_t& owner = containing_tet_[row + i];
              if (owner < 0) {
                owner = t;
                ++inside;
              }
            }
          }
        }
      }
      slab_inside[s] = inside;
    }
  });
  for (std::int64_t c : slab_inside) inside_count_ += c;
}

}  // namespace brainshift
