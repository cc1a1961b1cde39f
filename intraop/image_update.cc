#include "intraop/image_update.h"

#include "intraop/parallel_for.h"
#include "intraop/tet_rasterizer.h"
#include "intraop/volume_allocation.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

constexpr std::int64_t kRowsPerBlock = 32;  // voxel rows (fixed j, k) per parallel work unit

void check_inputs(const TetMesh& mesh, const Positions& deformed_positions_mm, const ImageUpdateOptions& options) {
  if (deformed_positions_mm.rows() != mesh.node_count()) {
    throw std::invalid_argument("image update: " + std::to_string(deformed_positions_mm.rows()) +
                                " deformed positions for a mesh of " + std::to_string(mesh.node_count()) + " nodes");
  }
  if (options.thread_count < 0) {
    throw std::invalid_argument("image update: thread_count " + std::to_string(options.thread_count) + " < 0");
  }
}

// Calls voxel(i, j, k, linear index) for every voxel, rows in parallel.
template <typename Body>
void for_each_voxel(const VoxelGrid& grid, int thread_count, Body&& voxel) {
  const auto& n = grid.size();
  parallel_for(n[1] * n[2], kRowsPerBlock, thread_count, [&](std::int64_t row_begin, std::int64_t row_end) {
    for (std::int64_t row = row_begin; row < row_end; ++row) {
      const std::int64_t j = row % n[1];
      const std::int64_t k = row / n[1];
      for (std::int64_t i = 0; i < n[0]; ++i) voxel(i, j, k, i + n[0] * row);
    }
  });
}

void check_map_grid(const VoxelGrid& grid, const BackwardMap& map, const char* what) {
  if (!grid.matches(map.source_tet) || static_cast<std::int64_t>(map.source_tet.voxels.size()) != grid.voxel_count()) {
    const auto& a = grid.size();
    const auto& b = map.source_tet.size;
    throw std::invalid_argument(std::string(what) + ": the backward map's grid (" + std::to_string(b[0]) + " x " +
                                std::to_string(b[1]) + " x " + std::to_string(b[2]) +
                                ") is not the volume's own grid (" + std::to_string(a[0]) + " x " +
                                std::to_string(a[1]) + " x " + std::to_string(a[2]) +
                                ", same X_ras_ijk): compute the map on the volume's grid");
  }
}

// Shared body of the two warps: Sample(q) -> std::optional<T> at a continuous index.
template <typename T, typename Sample>
Volume<T> warp(const Volume<T>& preop, const BackwardMap& map, T background, const ImageUpdateOptions& options,
               const char* what, Sample sample) {
  if (options.thread_count < 0) {
    throw std::invalid_argument(std::string(what) + ": thread_count " + std::to_string(options.thread_count) + " < 0");
  }
  check_voxel_count(preop, what);
  const VoxelGrid grid(preop);
  check_map_grid(grid, map, what);
  Volume<T> out = make_volume_huge_pages<T>(preop.size, preop.X_ras_ijk, background);
  for_each_voxel(grid, options.thread_count, [&](std::int64_t i, std::int64_t j, std::int64_t k, std::int64_t v) {
    const std::int32_t t = map.source_tet.voxels[v];
    if (t == BackwardMap::kOutside) {
      out.voxels[v] = preop.voxels[v];
    } else if (t >= 0) {
      if (const auto value = sample(preop, map.source_index(i, j, k))) out.voxels[v] = *value;
    }  // vacated: background
  });
  return out;
}

}  // namespace

ForwardDisplacementField forward_displacement_field(const TetMesh& mesh, const Positions& deformed_positions_mm,
                                                    const VoxelGrid& grid, const ImageUpdateOptions& options) {
  check_inputs(mesh, deformed_positions_mm, options);
  const TetRasterPlan rest(mesh.tets, mesh.rest_positions_mm, grid);
  const Positions node_u_mm = deformed_positions_mm - mesh.rest_positions_mm;
  ForwardDisplacementField field;
  field.displacement_mm =
      make_volume_huge_pages<std::array<float, 3>>(grid.size(), grid.X_ras_ijk_row_major(), {0, 0, 0});
  field.inside = make_volume_huge_pages<std::uint8_t>(grid.size(), grid.X_ras_ijk_row_major(), 0);
  rest.rasterize(options.thread_count, [&](const RasterHit& hit) {
    std::uint8_t& inside = field.inside.voxels[hit.voxel];
    if (inside) return;  // a lower-index tet already holds this voxel
    inside = 1;
    const Eigen::Vector4d w = hit.weights();
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (int m = 0; m < 4; ++m) u += w[m] * node_u_mm.row(mesh.tets(hit.tet, m)).transpose();
    field.displacement_mm.voxels[hit.voxel] = {static_cast<float>(u[0]), static_cast<float>(u[1]),
                                               static_cast<float>(u[2])};
  });
  field.inside_count = std::count(field.inside.voxels.begin(), field.inside.voxels.end(), std::uint8_t{1});
  return field;
}

void extend_outside(ForwardDisplacementField& field, int layers) {
  const auto& size = field.inside.size;
  std::vector<std::uint8_t> valued(field.inside.voxels.begin(), field.inside.voxels.end());
  const auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return i + size[0] * (j + size[1] * k); };
  for (int layer = 0; layer < layers; ++layer) {
    std::vector<std::pair<std::int64_t, std::array<float, 3>>> added;
    for (std::int64_t k = 0; k < size[2]; ++k) {
      for (std::int64_t j = 0; j < size[1]; ++j) {
        for (std::int64_t i = 0; i < size[0]; ++i) {
          if (valued[static_cast<std::size_t>(index(i, j, k))]) continue;
          Eigen::Vector3d sum = Eigen::Vector3d::Zero();
          int count = 0;
          for (std::int64_t dk = -1; dk <= 1; ++dk) {
            for (std::int64_t dj = -1; dj <= 1; ++dj) {
              for (std::int64_t di = -1; di <= 1; ++di) {
                const std::int64_t a = i + di, b = j + dj, c = k + dk;
                if (a < 0 || b < 0 || c < 0 || a >= size[0] || b >= size[1] || c >= size[2]) continue;
                const auto n = static_cast<std::size_t>(index(a, b, c));
                if (!valued[n]) continue;
                const auto& u = field.displacement_mm.voxels[n];
                sum += Eigen::Vector3d(u[0], u[1], u[2]);
                ++count;
              }
            }
          }
          if (count == 0) continue;
          sum /= count;
          added.emplace_back(index(i, j, k), std::array<float, 3>{static_cast<float>(sum[0]), static_cast<float>(sum[1]),
                                                                  static_cast<float>(sum[2])});
        }
      }
    }
    for (const auto& [v, u] : added) {
      field.displacement_mm.voxels[static_cast<std::size_t>(v)] = u;
      valued[static_cast<std::size_t>(v)] = 1;
    }
  }
}

BackwardMap backward_map(const TetMesh& mesh, const Positions& deformed_positions_mm, const VoxelGrid& grid,
                         const ImageUpdateOptions& options) {
  check_inputs(mesh, deformed_positions_mm, options);
  BackwardMap map;
  map.source_tet = make_volume_huge_pages<std::int32_t>(grid.size(), grid.X_ras_ijk_row_major(), BackwardMap::kOutside);
  const TetRasterPlan deformed(mesh.tets, deformed_positions_mm, grid);
  // S_t = X_ijk_ras [X0_t (B_t q + c_t); 1]: rest positions weighted by the deformed
  // barycentric weights, as a continuous index of the same grid.
  const Eigen::Matrix<double, 3, 4> X_ijk_ras = grid.X_ijk_ras().topRows<3>();
  map.source_index_of_index.resize(mesh.tet_count());
  for (int t = 0; t < mesh.tet_count(); ++t) {
    Eigen::Matrix<double, 4, 4> x0_t = Eigen::Matrix4d::Zero();  // rest vertices as columns, last row 1
    for (int m = 0; m < 4; ++m) x0_t.col(m) << mesh.rest_positions_mm.row(mesh.tets(t, m)).transpose(), 1.0;
    const Eigen::Matrix4d X_ras_of_index = x0_t * deformed.barycentric_of_index(t);  // rows: X(q), sum of weights
    map.source_index_of_index[t] = X_ijk_ras * X_ras_of_index;
  }
  deformed.rasterize(options.thread_count, [&](const RasterHit& hit) {
    std::int32_t& owner = map.source_tet.voxels[hit.voxel];
    if (owner < 0) owner = hit.tet;  // else a lower-index tet already holds this voxel
  });
  const TetRasterPlan rest(mesh.tets, mesh.rest_positions_mm, grid);
  rest.rasterize(options.thread_count, [&](const RasterHit& hit) {
    std::int32_t& owner = map.source_tet.voxels[hit.voxel];
    if (owner == BackwardMap::kOutside) owner = BackwardMap::kVacated;
  });
  for (const std::int32_t t : map.source_tet.voxels) {
    map.mapped_count += t >= 0;
    map.vacated_count += t == BackwardMap::kVacated;
  }
  return map;
}

VectorVolume backward_displacement_field(const BackwardMap& map, const ImageUpdateOptions& options) {
  check_voxel_count(map.source_tet, "backward map");
  const VoxelGrid grid(map.source_tet);
  VectorVolume field = make_volume_huge_pages<std::array<float, 3>>(grid.size(), grid.X_ras_ijk_row_major(), {0, 0, 0});
  const Eigen::Matrix3d mm_per_index = grid.X_ras_ijk().topLeftCorner<3, 3>();
  for_each_voxel(grid, options.thread_count, [&](std::int64_t i, std::int64_t j, std::int64_t k, std::int64_t v) {
    if (map.source_tet.voxels[v] < 0) return;
    const Eigen::Vector3d q(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
    const Eigen::Vector3d offset = mm_per_index * (map.source_index(i, j, k) - q);  // X(y) - y
    field.voxels[v] = {static_cast<float>(offset[0]), static_cast<float>(offset[1]), static_cast<float>(offset[2])};
  });
  return field;
}

ScalarVolume warp_scalar(const ScalarVolume& preop, const BackwardMap& map, float background_value,
                         const ImageUpdateOptions& options) {
  return warp(preop, map, background_value, options, "warp_scalar",
              [](const ScalarVolume& v, const Eigen::Vector3d& q) { return sample_trilinear_at_index(v, q); });
}

LabelVolume warp_labels(const LabelVolume& preop, const BackwardMap& map, std::uint16_t background_label,
                        const ImageUpdateOptions& options) {
  return warp(preop, map, background_label, options, "warp_labels",
              [](const LabelVolume& v, const Eigen::Vector3d& q) { return sample_nearest_at_index(v, q); });
}

ScalarVolume warp_scalar(const ScalarVolume& preop, const TetMesh& mesh, const Positions& deformed_positions_mm,
                         float background_value, const ImageUpdateOptions& options) {
  check_voxel_count(preop, "warp_scalar");
  return warp_scalar(preop, backward_map(mesh, deformed_positions_mm, VoxelGrid(preop), options), background_value,
                     options);
}

LabelVolume warp_labels(const LabelVolume& preop, const TetMesh& mesh, const Positions& deformed_positions_mm,
                        std::uint16_t background_label, const ImageUpdateOptions& options) {
  check_voxel_count(preop, "warp_labels");
  return warp_labels(preop, backward_map(mesh, deformed_positions_mm, VoxelGrid(preop), options), background_label,
                     options);
}

}  // namespace brainshift
