// The ground truth's own finite-element mesh (DESIGN.md §6: a finer, independent mesh,
// not the CGAL Mesh_3 mesh the registration uses): a regular grid of cubic cells of edge
// spacing_mm over the label volume, a cell kept when the label at its centre is tissue
// (label_numbers.h is_tissue) on one side of the mid-sagittal plane, each cell cut into
// six Kuhn tetrahedra (as core/procedural_mesh.h). Only the largest face-connected set of
// cells is kept (DESIGN.md §8: stray pieces make K singular). The staircase surface is
// left as it is: the grid is what makes point location exact and O(1).
//
// Frames: RAS mm. The grid is axis-aligned; one cell face lies on x = midline, so no cell
// straddles the falx. Tet labels: kTumor cells are TissueLabel::kTumor, all others kBrain;
// cell_labels keeps the phantom label of each tet's cell.
#pragma once

#include "core/tet_mesh.h"
#include "preop/phantom/anatomy.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace brainshift {

struct TetLocation {
  int tet = -1;                   // -1 when no tet is near
  Eigen::Vector4d barycentric;    // weights of the tet's 4 nodes, >= 0, summing to 1
  bool inside = false;            // false: p lies outside the mesh, the weights are clamped
};

class VoxelTetMesh {
 public:
  // side: +1 keeps x > midline, -1 keeps x < midline. Throws std::invalid_argument on a
  // non-positive spacing or when no cell is tissue.
  VoxelTetMesh(const Anatomy& anatomy, double spacing_mm, int side);

  const TetMesh& mesh() const { return mesh_; }
  TetMesh& mesh() { return mesh_; }
  const std::vector<std::uint16_t>& tet_phantom_labels() const { return tet_phantom_labels_; }
  double spacing_mm() const { return spacing_mm_; }
  int side() const { return side_; }                   // +1: x > midline kept, -1: x < midline
  double midline_x_mm() const { return midline_x_mm_; }

  // The tet containing p (rest frame), else the nearest tet within two cells with its
  // barycentric weights clamped to >= 0 and renormalized (a continuous extension just
  // outside the staircase), else tet -1.
  TetLocation locate(const Eigen::Vector3d& p_ras) const;

 private:
  std::int64_t cell_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + dims_[0] * (j + dims_[1] * k);
  }
  Eigen::Vector4d barycentric(int tet, const Eigen::Vector3d& p) const;

  TetMesh mesh_;
  std::vector<std::uint16_t> tet_phantom_labels_;  // #T
  double spacing_mm_;
  int side_;
  double midline_x_mm_;
  Eigen::Vector3d origin_;               // corner of cell (0, 0, 0)
  std::array<std::int64_t, 3> dims_{};   // cells per axis
  std::vector<int> cell_first_tet_;      // first of the cell's 6 consecutive tets, or -1
};

}  // namespace brainshift
