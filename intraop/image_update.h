// Update of the preoperative images from the deformed FE mesh (§6.3, DESIGN.md §4
// "Displacement fields"). Positions and vectors are patient RAS millimetres.
//
// Forward field (what the product outputs, what landmarks and targets need): at every
// voxel centre x of the MRI grid that lies inside the REST mesh, in rest tet t with
// barycentric weights b,
//     u(x) = sum_m b_m (x_m - x0_m)        (x node positions deformed, x0 at rest),
// which carries x to x + u(x) in the intraop brain. Outside the rest mesh u = 0: the
// model says nothing there and the tissue around the brain (skull, background) does not
// move; `inside` marks the voxels where u comes from the mesh.
//
// Backward map (what resampling needs, computed exactly through the deformed mesh, not
// by inverting u): at every voxel centre y of the output grid,
//   kMapped        y is in deformed tet t with weights b: X(y) = sum_m b_m x0_m, the
//                  preop position whose tissue is now at y; the output samples the preop
//                  image at X(y);
//   kVacated       y is in no deformed tet but inside the rest mesh: the brain has left
//                  y (e.g. sagged away from the craniotomy); the output is the background
//                  value (what fills that space, CSF or air, is not modelled);
//   kOutsideModel  y is in neither mesh: identity, X(y) = y, the output keeps the preop
//                  value (tissue outside the model is unchanged).
// A voxel is "in" a mesh by the rule of intraop/tet_rasterizer.h (lowest-index tet on
// shared faces and overlaps). The output grid of a warp is the warped volume's own grid,
// whatever it is (the MRI, a label map, an MRA on another grid): the backward map is
// always evaluated on the grid of the volume it resamples.
//
// Interpolation: intensities trilinear (voxel_grid.h: a sample at a voxel centre, up to
// round-off, returns that voxel exactly), labels nearest neighbour (a label is never
// blended). A mapped position X(y) outside the input grid's box of voxel centres gives
// the background value.
//
// Threads: std::thread (intraop/parallel_for.h); outputs are bit-identical for any
// thread count.
#pragma once

#include "core/geometry.h"
#include "core/tet_mesh.h"
#include "core/volume.h"
#include "intraop/voxel_grid.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace brainshift {

struct ImageUpdateOptions {
  int thread_count = 0;  // worker threads, >= 0; 0 = std::thread::hardware_concurrency()
};

struct ForwardDisplacementField {
  VectorVolume displacement_mm;   // u(x), RAS components, mm; the grid it was asked on
  Volume<std::uint8_t> inside;    // 1 where x is inside the rest mesh, else 0
  std::int64_t inside_count = 0;  // voxels with inside == 1
};

enum class BackwardStatus : std::uint8_t { kOutsideModel, kMapped, kVacated };

// The backward map on a grid, compactly: per output voxel the deformed tet that holds it,
// and per tet the affine map that its barycentric weights make of X, composed with
// the grid's RAS-to-index matrix, so that the source of a mapped voxel (i, j, k) in tet t
// is the continuous index
//     q_src = S_t (i, j, k, 1)^T,   X(y) = X_ras_ijk q_src        (S_t: 3 x 4).
// 4 bytes per voxel instead of the 13 of a stored float vector field and status: first
// touching memory is the dominant cost here (volume_allocation.h).
// backward_displacement_field() gives the field itself when it must be exported.
struct BackwardMap {
  static constexpr std::int32_t kOutside = -1;  // source_tet of a voxel outside both meshes
  static constexpr std::int32_t kVacated = -2;  // source_tet of a voxel the brain has left

  Volume<std::int32_t> source_tet;                                 // >= 0: the containing deformed tet
  std::vector<Eigen::Matrix<double, 3, 4>> source_index_of_index;  // S_t per tet
  std::int64_t mapped_count = 0;
  std::int64_t vacated_count = 0;

  BackwardStatus status(std::int64_t voxel) const {
    const std::int32_t t = source_tet.voxels[voxel];
    return t >= 0 ? BackwardStatus::kMapped : t == kVacated ? BackwardStatus::kVacated : BackwardStatus::kOutsideModel;
  }
  // q_src of a mapped voxel (its source_tet >= 0).
  Eigen::Vector3d source_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const Eigen::Matrix<double, 3, 4>& S = source_index_of_index[source_tet.at(i, j, k)];
    return S.leftCols<3>() * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)) +
           S.col(3);
  }
};

// u on `grid`. deformed_positions_mm: #N x 3 (mesh.node_count() rows). Throws
// std::invalid_argument on a row count mismatch or a bad thread count, naming them.
ForwardDisplacementField forward_displacement_field(const TetMesh& mesh, const Positions& deformed_positions_mm,
                                                    const VoxelGrid& grid, const ImageUpdateOptions& options = {});

// Extends u by `layers` voxels beyond the rest mesh: each layer gives every outside voxel
// with an already valued neighbour (26-connectivity) the mean u of those neighbours, and
// `inside` is left as it was. A field on a grid coarser than the MRI then samples
// trilinearly, at the voxels inside the brain near its surface, from values that continue
// the brain's motion rather than from the zeros outside it (measured: tests/intraop/
// field_spacing_bench.cc). Points outside the brain within `layers` voxels move with it.
void extend_outside(ForwardDisplacementField& field, int layers);

// X on `grid` (see the header comment). Same preconditions.
BackwardMap backward_map(const TetMesh& mesh, const Positions& deformed_positions_mm, const VoxelGrid& grid,
                         const ImageUpdateOptions& options = {});

// The backward displacement field X(y) - y (RAS components, mm; 0 where not mapped) on the
// map's grid: the field an ITK/Slicer resampling transform takes (output point to
// input point), in RAS (convert to LPS at the file boundary, DESIGN.md section 4).
VectorVolume backward_displacement_field(const BackwardMap& map, const ImageUpdateOptions& options = {});

// The preop volume resampled through `map`, which must be on the volume's own grid
// (throws std::invalid_argument otherwise, naming both sizes). Vacated voxels and
// samples outside the volume take background_value / background_label.
ScalarVolume warp_scalar(const ScalarVolume& preop, const BackwardMap& map, float background_value = 0.0f,
                         const ImageUpdateOptions& options = {});
LabelVolume warp_labels(const LabelVolume& preop, const BackwardMap& map, std::uint16_t background_label = 0,
                        const ImageUpdateOptions& options = {});

// Convenience: backward_map on the volume's own grid, then the warp.
ScalarVolume warp_scalar(const ScalarVolume& preop, const TetMesh& mesh, const Positions& deformed_positions_mm,
                         float background_value = 0.0f, const ImageUpdateOptions& options = {});
LabelVolume warp_labels(const LabelVolume& preop, const TetMesh& mesh, const Positions& deformed_positions_mm,
                        std::uint16_t background_label = 0, const ImageUpdateOptions& options = {});

}  // namespace brainshift
