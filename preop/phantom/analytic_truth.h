// A second ground-truth family (issue 13): a brain shift in closed form, unrelated to any
// finite-element model, so that a registration is not scored only on the kind of model
// that registers it. On the truth mesh of the tumor's hemisphere (voxel_tet_mesh.h, the
// FE family's mesh and craniotomy: truth_surface in ground_truth_simulation.h), with c
// the craniotomy centre, n its outward normal, depth d(x) = max(0, (c - x) . n) and
// lateral distance r(x) = |(x - c) - ((x - c) . n) n|:
//   sag       u_s(x) = -A n exp(-d / lambda) exp(-r^2 / (2 sigma^2))
//   rotation  u_r(x) = theta (a x (x - c)), a unit axis perpendicular to n (seeded), theta
//             seeded in +-rotation_deg (the small rotation of the shift's rigid part),
//   u(x) = w(x) (u_s(x) + u_r(x)),
// attenuated near the structures that hold the brain, each by 1 - exp(-(delta / L)^2) for
// its distance delta: the falx (the mid-sagittal plane), the tentorium and the brainstem
// (their labelled voxels). The mesh's node displacements define the truth, interpolated
// in the tets as for the FE family, and zero on the other hemisphere. The deformation
// is checked on every tet: max ||grad u|| <= 0.5 and det(I + grad u) > 0, or the
// generation fails with the measured values. Lengths in mm, angles in degrees, RAS.
#pragma once

#include "preop/phantom/anatomy.h"
#include "preop/phantom/ground_truth_simulation.h"
#include "preop/phantom/tumor.h"

#include <cstdint>

namespace brainshift {

struct AnalyticTruthOptions {
  double amplitude_mm = 10;       // A, the sag at the craniotomy centre; in [0.5, 15]
  double depth_decay_mm = 60;     // lambda, > 0
  double lateral_sigma_mm = 35;   // sigma, > 0
  double attenuation_mm = 25;     // L, > 0
  double rotation_deg = 1.5;      // |theta| bound, in [0, 5]
};

// mesh_spacing_mm and craniotomy_radius_mm come from `mesh`; the report gives nodes,
// tets, inverted elements (0), the largest displacement and gradient, and no solve.
// Throws std::invalid_argument on options out of range or a deformation that breaks the
// bounds above (naming the value).
GroundTruth analytic_brain_shift(const Anatomy& anatomy, const Tumor& tumor, const GroundTruthOptions& mesh,
                                 const AnalyticTruthOptions& options, std::uint64_t seed);

}  // namespace brainshift
