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
  if (!grid.matches(map.source_offset_mm) || !grid.matches(map.status) ||
      static_cast<std::int64_t>(map.source_offset_mm.voxels.size()) != grid.voxel_count() ||
      static_cast<std::int64_t>(map.status.voxels.size()) != grid.voxel_count()) {
    const auto& a = grid.size();
    const auto& b = map.source_offset_mm.size;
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
  const Eigen::Matrix3d index_per_mm = grid.X_ijk_ras().topLeftCorner<3, 3>();
  Volume<T> out = make_volume_huge_pages<T>(preop.size, preop.X_ras_ijk, background);
  for_each_voxel(grid, options.thread_count, [&](std::int64_t i, std::int64_t j, std::int64_t k, std::int64_t v) {
    switch (static_cast<BackwardStatus>(map.status.voxels[v])) {
      case BackwardStatus::kOutsideModel:
        out.voxels[v] = preop.voxels[v];
        break;
      case BackwardStatus::kVacated:
        break;  // background
      case BackwardStatus::kMapped: {
        const auto& o = map.source_offset_mm.voxels[v];
        const Eigen::Vector3d q =
            Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)) +
            index_per_mm * Eigen::Vector3d(o[0], o[1], o[2]);
        if (const auto value = sample(preop, q)) out.voxels[v] = *value;
        break;
      }
    }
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

BackwardMap backward_map(const TetMesh& mesh, const Positions& deformed_positions_mm, const VoxelGrid& grid,
                         const ImageUpdateOptions& options) {
  check_inputs(mesh, deformed_positions_mm, options);
  constexpr auto kOutside = static_cast<std::uint8_t>(BackwardStatus::kOutsideModel);
  constexpr auto kMapped = static_cast<std::uint8_t>(BackwardStatus::kMapped);
  constexpr auto kVacated = static_cast<std::uint8_t>(BackwardStatus::kVacated);
  BackwardMap map;
  map.source_offset_mm =
      make_volume_huge_pages<std::array<float, 3>>(grid.size(), grid.X_ras_ijk_row_major(), {0, 0, 0});
  map.status = make_volume_huge_pages<std::uint8_t>(grid.size(), grid.X_ras_ijk_row_major(), kOutside);
  const TetRasterPlan deformed(mesh.tets, deformed_positions_mm, grid);
  deformed.rasterize(options.thread_count, [&](const RasterHit& hit) {
    std::uint8_t& status = map.status.voxels[hit.voxel];
    if (status == kMapped) return;  // a lower-index tet already holds this voxel
    status = kMapped;
    const Eigen::Vector4d w = hit.weights();
    Eigen::Vector3d x0 = Eigen::Vector3d::Zero();
    for (int m = 0; m < 4; ++m) x0 += w[m] * mesh.rest_positions_mm.row(mesh.tets(hit.tet, m)).transpose();
    const Eigen::Vector3d y = grid.ras_of_index(
        Eigen::Vector3d(static_cast<double>(hit.i), static_cast<double>(hit.j), static_cast<double>(hit.k)));
    const Eigen::Vector3d offset = x0 - y;
    map.source_offset_mm.voxels[hit.voxel] = {static_cast<float>(offset[0]), static_cast<float>(offset[1]),
                                              static_cast<float>(offset[2])};
  });
  const TetRasterPlan rest(mesh.tets, mesh.rest_positions_mm, grid);
  rest.rasterize(options.thread_count, [&](const RasterHit& hit) {
    std::uint8_t& status = map.status.voxels[hit.voxel];
    if (status == kOutside) status = kVacated;
  });
  for (const std::uint8_t s : map.status.voxels) {
    map.mapped_count += s == kMapped;
    map.vacated_count += s == kVacated;
  }
  return map;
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
