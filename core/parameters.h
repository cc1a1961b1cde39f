// Parameters of the registration: Table 4 of Morin et al. 2017 and the solver's own.
//
// One struct, in-class defaults, documented units and safe ranges. The same keys
// appear in config/brainshift.yaml; every subcommand loads that file (or the one
// given with --config) and command-line flags override single keys with
// `--set key=value`. validate() refuses out-of-range values with a message that
// names the key and the value.
//
// Units: millimetres, newtons, seconds; stress in N/mm^2 (1.5 kPa = 1.5e-3).
#pragma once

#include <string>
#include <vector>

namespace brainshift {

struct MaterialParameters {
  double youngs_modulus_brain_n_per_mm2 = 1.5e-3;  // E brain, 1.5 kPa (§6.1); > 0
  double youngs_modulus_tumor_n_per_mm2 = 1.0e-2;  // E tumor, 10 kPa (§6.1); > 0
  double poisson_ratio = 0.45;                      // nu, in (-1, 0.5) exclusive
};

struct ConstraintParameters {
  double vessel_decimation_mm = 2.5;      // US skeleton sampling, 1 point / 2.5 mm (§5.2.3); > 0
  double footprint_decimation_mm = 2.0;   // footprint sampling (paper §5.2.3: 10 mm; 5 measured better than 10 in
                                          // issue 5, 2 better than 5 on the suite in issue 14); > 0
  double outlier_threshold_mm = 1.5;      // d_t of eq. 24; > 0
  double max_vessel_force_n = 0;          // f_max of eq. 25, per Phi row; >= 0; 0: derived, the force that
                                          // drags a patch of one vessel step inside the tissue by d_t
                                          // (core/contact_force_bound.h: inclusion_force_bound_n)
  double probe_max_indentation_mm = 10.0; // d_max: deepest local dent one probe row may make on its own; its
                                          // force bound f_beta follows (core/contact_force_bound.h); in (0, 20]
  double probe_face_roughness_mm = 2.5;   // no beta row where the footprint near the node deviates from its local
                                          // plane by more than this (weighted RMS, mm): it dips into a sulcus or
                                          // a hole there (core/constraint_detection.h); chosen on the suite in
                                          // issue 12 among 1.5-3; > 0
  int probe_rows = 1;                     // 0: no beta rows (an ablation, brainshift ablate); 0 or 1
  int vessel_rows = 1;                    // 0: no Phi rows (an ablation); 0 or 1
  int vessel_pairing = 1;                 // 0: each US vessel point with the nearest current MRA segment (§6.2.4);
                                          // 1: with the MRA segment nearest to it after a rigid vessel fit
                                          // (core/constraint_detection.h); 0 or 1
};

struct SolverParameters {
  int max_steps = 60;                  // linearized static steps (§4.3), >= 1
  int max_redetections = 0;            // contact detections after the first, once the steps on the rows in use
                                       // meet the stopping test (core/registration_engine.h); in [0, 10]
  double step_tolerance_mm = 0.1;      // stop when the residual and the violation are below this (mm, the
                                       // stopping test of core/registration_engine.h), > 0
  int pgs_max_iterations = 2000;       // projected Gauss-Seidel sweeps of a constraint solve whose active-set
                                       // guesses cycle (core/active_set_solver.h), >= 1
  double pgs_tolerance_mm = 1.0e-5;    // floor of a step's constraint-solve residual (the natural-map residual
                                       // of active_set_solver.h; a step stops at 0.01 x the residual)
  double barrier_volume_ratio = 0.9;   // J_min of the compression barrier (core/corotational_fem.h): a tet
                                       // below this volume ratio is pushed back open; 0: off; in [0, 1)
};

// Label numbers of the segmentation volume (preop model building, §5.1). Each in [1, 65535],
// all different. The phantom (preop/phantom) writes these numbers.
struct LabelParameters {
  int brain = 1;
  int tumor = 2;
  int falx = 3;
  int tentorium = 4;
  int cerebellum = 5;
  int brainstem = 6;
};

// Preop model building (§5.1): meshing, collision surface, boundary conditions, MRA.
// Changing any of these needs a new model bundle (a new compliance precomputation).
struct ModelParameters {
  double cell_size_mm = 9.0;           // CGAL Mesh_3 max tet circumradius, brain; in [1, 30] (7, 12, 15 mm no
                                       // better on the suite, issue 12: docs/measurements/README.md)
  double tumor_cell_size_mm = 5.0;     // same inside the tumor; in [1, 30]
  double facet_distance_mm = 2.0;      // max distance boundary facets - label boundary; in [0.1, 10]
  double surface_spacing_mm = 9.0;     // collision/dura surface target edge length; in [1, 30]
  double omega_distance_mm = 4.0;      // surface vertices this close to falx/tentorium -> Omega; in [0, 30]
  double fixed_base_height_mm = 20.0;  // nodes this close above the brainstem's lowest point -> fixed; (0, 50]
                                       // (6 mm left the hemisphere on 25 nodes and 2 of 3 ellipsoid phantom
                                       // solves diverged; 20 mm: 67 nodes, all 3 converge)
  double mra_crop_margin_mm = 40.0;    // MRA crop box = tumor bounding box grown by this; in [0, 200]
  double skeleton_spacing_mm = 2.5;    // B-spline resampling of skeleton branches (§5.1.5); in [0.2, 10]
  double mra_centreline_radius_mm = 1.5;  // sub-voxel MRA centrelines (imaging/centreline_refinement.h): the
                                          // cross-section searched; 0: off; 0 or [0.5, 5]
  int mesh_seed = 1;                   // CGAL's random generator; >= 0
};

// Intraoperative extraction and registration choices that need no new precomputation
// (the daemon accepts them per case during surgery).
struct IntraopParameters {
  double doppler_threshold = 0;         // Doppler vessel threshold, image units; 0: automatic (§5.2.1); >= 0
  double doppler_centreline_radius_mm = 1.5;  // sub-voxel Doppler centrelines (imaging/centreline_refinement.h):
                                              // the cross-section searched; 0: off; 0 or [0.5, 5]
  int doppler_edge_one_sided = 1;       // a Doppler vessel point whose cross-section the sweep's edge cuts has
                                        // a one-sided Phi row across the edge (imaging/sweep_edge.h); 0 or 1
  double doppler_edge_margin_mm = 0.5;  // cut: the edge nearer than the vessel's radius + this; [0, 5]
  double doppler_mask_centring_radius_mm = 1.5;  // Doppler points not cut moved to the middle of their mask
                                                // (imaging/doppler_mask_centring.h): the cross-section centred;
                                                // 0: off; 0 or [1, 5]
  double doppler_edge_centring_radius_mm = 2.5;  // the same for the cut points, along the edge only; 0: off;
                                                // 0 or [1, 5]
  double bmode_threshold = 0;           // B-mode footprint threshold, image units; 0: automatic (§5.2.2); >= 0
  double craniotomy_margin_mm = 5.0;    // dura contacts this close to the aligned footprint are off (§5.2.4); [0, 50]
  int rigid_prealign = 2;               // rigid pre-alignment of the US data to the model first (§8.1.1,
                                        // intraop/intraop_registration.h): 0 never, 1 always, 2 when a
                                        // localization error is suspected
  double footprint_outside_limit_mm = 2.0;  // a footprint whose median lies farther outside the preop brain
                                            // surface means a likely localization error; (0, 25]
  double background_value = 0;          // warped-image value where the brain has left, image units
  int probe_face = 1;                   // 1: the transducer is on the k = 0 side of the B-mode grid (a
                                        // probe-aligned reconstruction); 0: unknown, the brightest large
                                        // boundary patch is the footprint (§5.2.2); 0 or 1
  int min_vessel_points = 8;            // fewer decimated US vessel points: result flagged as too sparse; >= 0
  double field_spacing_mm = 2.0;        // grid spacing of the forward displacement field (over the MRI box);
                                        // 0: the MRI grid. 2 mm keeps the trilinear resampling error at the
                                        // MRI voxels in the brain <= 0.1 mm at the 99th percentile
                                        // (tests/intraop/field_spacing_bench.cc); 0 or [0.5, 10]
};

// Freehand tracked 2D ultrasound (issue 16, reconstruction/): how a streamed or recorded
// sweep becomes the Doppler and B-mode volumes. Intraop-safe (no rebuild).
struct ReconstructionParameters {
  double spacing_mm = 0.5;               // voxel size of the reconstructed volumes; in [0.1, 5]
  int hole_fill_radius_voxels = 1;       // hole-filling kernel half-width; 0: none; in [0, 5]
  int min_frames = 10;                   // fewer usable frames is an error; in [1, 100000]
  double min_sweep_length_mm = 5;        // a sweep whose frame centres span less is an error; in [0, 500]
  double time_offset_s = 0;              // tracker-to-video offset: a frame stamped t has the pose the
                                         // tracker stamped t + time_offset_s; in [-2, 2]
  double max_pose_gap_s = 0.1;           // a frame farther than this from the pose before or after it
                                         // has no pose (skipped, reconstruction/pose_history.h); in (0, 5]
  int max_frames = 3000;                 // frames held per acquisition (both channels); in [1, 100000]
  double max_megabytes = 512;            // frame bytes held per acquisition (8-bit, one byte a pixel),
                                         // MB of 10^6 bytes; in (0, 16384]
  double max_duration_s = 120;           // first to last frame of one acquisition; in (0, 3600]
};

struct Parameters {
  LabelParameters labels;
  ModelParameters model;
  MaterialParameters material;
  ConstraintParameters constraints;
  SolverParameters solver;
  IntraopParameters intraop;
  ReconstructionParameters reconstruction;

  // Throws std::invalid_argument naming the first key out of range.
  void validate() const;
};

// Loads a YAML file over the defaults. Unknown keys are errors (a typo must not
// silently leave a default in place). Throws std::runtime_error naming the file.
Parameters load_parameters_yaml(const std::string& path);

// The same from YAML text; `origin` names the source in error messages.
Parameters parse_parameters_yaml(const std::string& text, const std::string& origin);

// Applies one override "section.key=value" (e.g. "solver.max_steps=10").
// Throws std::invalid_argument naming the key or the value.
void apply_parameter_override(Parameters& parameters, const std::string& assignment);

// The YAML text of the parameters, with units as comments (config/brainshift.yaml
// is this text for the defaults; a test checks that they agree).
std::string to_yaml(const Parameters& parameters);

}  // namespace brainshift
