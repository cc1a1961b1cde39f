// The ground-truth brain shift (DESIGN.md §6), made by a model that differs from the one
// that registers it (no inverse crime): its own finer voxel Kuhn mesh (voxel_tet_mesh.h)
// of the tumor's hemisphere, small-strain linear elasticity (the registration uses
// corotational elements), a perturbed stiffness, buoyancy-loss body forces, the skull and
// dura by penalty springs, and no imposed displacement.
//
// Patient positioned with the craniotomy up: gravity points along -n (n the outward
// normal at the craniotomy centre c). CSF drains through the craniotomy down to a drain
// level; tissue above it loses its buoyancy and carries its weight, tissue below still
// floats:   b(x) = rho_g w(x) (-n),  w = 1 for (x - c).n > -drain_depth_mm, 0 below,
// linear over 5 mm (rho_g = 1.0e-5 N/mm^3: brain density 1.04e-6 kg/mm^3 times g).
// Stiffness: E(x) = E0 (1 + a clamp(f(x), -1, 1)), f a sum of 6 seeded plane waves of
// wavelength ~stiffness_wavelength_mm scaled to unit sd (a = stiffness_perturbation);
// E0 = brain or tumor modulus (N/mm^2), nu uniform.
// Boundary: the nodes of brainstem tets within fixed_base_mm of its lowest point are
// fixed (the base). Every other surface node outside the craniotomy (|x0 - c| >
// craniotomy_radius_mm) is held by the skull, the falx and the tentorium, to which the
// arachnoid tethers it: a spring along its rest outward normal m (smoothed over 2.5
// cells of the staircase), f = -k (m.(x - x0)) m with k = contact_stiffness_factor * E0 * h,
// so it slides along the wall but neither leaves nor enters it. Under the craniotomy the
// dura is open and the surface is free (the midline face stays on the falx): the brain sags there, most at the surface and
// less in depth. Solve: (K0 + sum k m m^T) u = f_ext by one CHOLMOD factorization.
#pragma once

#include "core/geometry.h"
#include "core/volume.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/tumor.h"
#include "preop/phantom/voxel_tet_mesh.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace brainshift {

// The opening of the phantom's truth (intraop/craniotomy.h's Craniotomy is the one the
// registration localizes; one name each, both types live in one program).
struct TrueCraniotomy {
  std::array<double, 3> centre_ras_mm{};   // on the rest brain surface above the tumor
  std::array<double, 3> outward_normal{};  // unit, RAS, out of the head ("up" on the table)
  double radius_mm = 0;
};

struct GroundTruthOptions {
  double mesh_spacing_mm = 3.0;
  double brain_youngs_n_per_mm2 = 1.5e-3;
  double tumor_youngs_n_per_mm2 = 1.0e-2;
  double poisson_ratio = 0.45;
  double stiffness_perturbation = 0.25;  // a, in [0, 0.9]
  double stiffness_wavelength_mm = 50;
  double rho_g_n_per_mm3 = 1.0e-5;
  double drain_depth_mm = 65;        // CSF drains this far below the craniotomy centre
  double craniotomy_radius_mm = 30;
  double contact_stiffness_factor = 300;
  double fixed_base_mm = 4;
  double amplitude_mm = 0;  // > 0: the solution scaled to this largest node displacement; in [0, 20]
};

struct GroundTruthReport {
  int nodes = 0, tets = 0;
  int fixed_nodes = 0, contact_nodes = 0;  // fixed base; springs of the skull and dura
  int inverted_elements = 0;               // tets with signed volume <= 0 after the shift
  double max_displacement_mm = 0;
  double max_displacement_gradient = 0;    // largest spectral norm of grad u over the tets
  double relative_residual = 0;            // |f_ext - K u| / |f_ext| on the free DOFs (0: no solve)
};

class GroundTruth {
 public:
  GroundTruth(std::unique_ptr<VoxelTetMesh> mesh, Positions deformed_mm, TrueCraniotomy craniotomy, GroundTruthReport report);

  const VoxelTetMesh& mesh() const { return *mesh_; }
  const Positions& deformed_positions_mm() const { return deformed_mm_; }  // #N x 3
  const TrueCraniotomy& craniotomy() const { return craniotomy_; }
  const GroundTruthReport& report() const { return report_; }

  // The forward map x -> x + u(x) (DESIGN.md §4): barycentric interpolation of the node
  // displacements in the rest tet containing x (or the clamped nearest tet just outside
  // the staircase); x itself when no tet is within two cells or x lies in the other
  // hemisphere (held still by the falx).
  Eigen::Vector3d forward(const Eigen::Vector3d& p_ras) const;
  std::array<double, 3> forward(const std::array<double, 3>& p_ras) const;

  // The true forward displacement field u (RAS mm) at the voxel centres of a grid: the
  // forward map above minus x where a tet is within two cells, 0 elsewhere (the other
  // hemisphere, held by the falx, and everything outside the brain).
  VectorVolume displacement_field(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk) const;

  // The backward map on a grid (DESIGN.md §6.3): for each voxel centre y, the rest
  // position x with x + u(x) = y, found exactly by rasterizing the deformed tets
  // (barycentric weights in the deformed tet that contains y applied to its rest nodes).
  // Voxels outside the deformed mesh get inside = 0 and rest position y itself.
  struct BackwardMap {
    std::vector<std::array<float, 3>> rest_ras_mm;  // per voxel, Volume layout
    std::vector<std::uint8_t> inside;               // 1 when y lies in the deformed mesh
  };
  BackwardMap backward_map(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk) const;

 private:
  std::unique_ptr<VoxelTetMesh> mesh_;
  Positions deformed_mm_;
  TrueCraniotomy craniotomy_;
  GroundTruthReport report_;
};

// The truth mesh's surface: its nodes, their rest outward area normals summed over the
// boundary faces within 2.5 cells, and the craniotomy above the tumor (centre: the tumor's
// cortex point; outward normal: the mean of those normals within 12 mm of it).
struct TruthSurface {
  std::vector<bool> on_surface;  // per node
  Positions normal_sum;          // #N x 3, not normalized; 0 off the surface
  TrueCraniotomy craniotomy;
};
TruthSurface truth_surface(const TetMesh& mesh, const Tumor& tumor, double spacing_mm, double craniotomy_radius_mm);

// The deformation x0 -> x of a mesh, per tet: the largest spectral norm of grad u and the
// smallest det(I + grad u).
struct DeformationCheck {
  double max_gradient_norm = 0;
  double min_jacobian = 1;
};
DeformationCheck check_deformation(const TetMesh& mesh, const Positions& deformed_mm);

// Throws std::invalid_argument on options out of range, std::runtime_error when the
// Newton solve produces non-finite forces.
GroundTruth simulate_brain_shift(const Anatomy& anatomy, const Tumor& tumor, const GroundTruthOptions& options,
                                 std::uint64_t seed);

}  // namespace brainshift
