// A procedural brain-like registration scene for the engine's tests and benchmark:
// a hemi-ellipsoid brain (radii 70 x 85 x 60 mm, midline at x = 0, boundary snapped
// onto the ellipsoid) with a stiffer
// spherical tumor, fixed nodes at the base near the midline (the brainstem), a
// collision / dura surface that is the FE boundary or, standing in for the paper's
// decimation, the boundary of a coarser mesh of the same shape (Omega on the midline
// disc, Psi elsewhere), a vessel tree under a craniotomy at the top, and intraop targets made
// from a known smooth sag at the craniotomy:
//     u(x) = -s exp(-|x - c|^2 / (2 sigma^2)) e_z     (s = sag_mm, sigma = 30 mm)
// US vessel points are the sagged tree inside the US field of view, decimated at the
// vessel sampling and perturbed by seeded noise; the footprint is the sagged surface
// inside the craniotomy, decimated at the footprint sampling. The prescribed sag is
// not an elastic solution: it is a target the registration must approach, not
// reproduce exactly. Units mm, frame RAS-like (x lateral, y anterior, z superior).
#pragma once

#include "core/registration_engine.h"

#include <cstdint>

namespace brainshift {

struct SyntheticSceneOptions {
  double fe_spacing_mm = 6.0;         // FE grid spacing (node count ~ 7.5e5 / spacing^3)
  double surface_spacing_mm = 6.0;    // collision surface: the boundary of a mesh of this spacing
                                      // (the FE boundary itself when <= fe_spacing_mm)
  double sag_mm = 6.0;                // s: shift at the craniotomy centre
  double vessel_noise_mm = 0.3;       // per-axis uniform noise on US vessel points
  double vessel_sampling_mm = 2.5;    // decimation of the US vessel points
  double footprint_sampling_mm = 10;  // decimation of the footprint
  std::uint32_t seed = 1;
};

struct SyntheticScene {
  BrainModel model;
  IntraopTargets targets;
  Eigen::Vector3d craniotomy_centre_mm;
  Positions true_vessel_positions_mm;  // the MRA skeleton points moved by u (ground truth)
};

SyntheticScene make_synthetic_scene(const SyntheticSceneOptions& options, const MaterialParameters& material);

// The prescribed sag u(x) of the scene.
Eigen::Vector3d synthetic_sag_mm(const Eigen::Vector3d& x_mm, const Eigen::Vector3d& centre_mm, double sag_mm);

}  // namespace brainshift
