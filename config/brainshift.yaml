# brainshift default parameters (Morin et al. 2017, Table 4, and the solver's).
# Units: mm, N, s; stress in N/mm^2 (1.5 kPa = 1.5e-3). Every subcommand reads this
# file unless --config names another; --set section.key=value overrides one key.
labels:                          # label numbers of the segmentation volume
  brain: 1
  tumor: 2
  falx: 3
  tentorium: 4
  cerebellum: 5                  # excluded from the model
  brainstem: 6                   # its base is fixed
model:                           # preop model building (§5.1); changes need a new bundle
  cell_size_mm: 9.0              # CGAL Mesh_3 tet size (circumradius) in the brain (5 -> 9: same
                                 # tumor error, half the intraop time; `sweep speed-accuracy`)
  tumor_cell_size_mm: 5.0        # same inside the tumor
  facet_distance_mm: 2.0         # boundary approximation error (1 -> 2: fewer small boundary tets
                                 # for the probe to push under the compression barrier, 32-149
                                 # against 170-377; colin27 suite, mesh seeds 1 and 2, each model
                                 # rebuilt: 24 of 24 solves converged against
                                 # 21, 8.0-9.2 steps against 23.8-25.3, solve 0.21-0.22 s against
                                 # 0.67-0.68, vessel / tumor 60.2-60.9 / 84.7-84.9% against
                                 # 61.6-61.7 / 85.0-85.5; 1.5 and 3 mm: 11 of 12 converged)
  surface_spacing_mm: 9.0        # collision/dura surface edge length
  omega_distance_mm: 4.0         # surface this close to falx/tentorium slides (Omega)
  fixed_base_height_mm: 20.0     # nodes this close above the brainstem base are fixed
  mra_crop_margin_mm: 40.0       # MRA crop box = tumor bounding box grown by this
  skeleton_spacing_mm: 2.5       # skeleton B-spline resampling step (§5.1.5); 1 -> 2.5 (the vessel decimation step):
                                 # the same suite accuracy, a third of the MRA collision points (validate suite)
  mra_centreline_radius_mm: 1.5  # sub-voxel MRA centrelines, the cross-section searched; 0: off (validate suite:
                                 # vessel / in view / tumor 63.8 / 80.3 / 86.5% against 63.0 / 78.2 / 85.7% with both off)
  mesh_seed: 1                   # seed of the mesher's random generator
material:
  youngs_modulus_brain_n_per_mm2: 1.5e-3   # E brain (1.5 kPa), > 0
  youngs_modulus_tumor_n_per_mm2: 1.0e-2   # E tumor (10 kPa), > 0
  poisson_ratio: 0.45                      # nu, in (-1, 0.5)
constraints:
  vessel_decimation_mm: 2.5      # US vessel skeleton: 1 point / 2.5 mm (§5.2.3)
  footprint_decimation_mm: 2.0   # probe footprint: 1 point / 2 mm (§5.2.3 says 10; 5 measured better, issue 5; 2 better
                                 # than 5 on the suite, issue 14: 64.7 / 81.1 / 87.3% against 63.8 / 80.3 / 86.5%)
  outlier_threshold_mm: 1.5      # d_t, eq. 24
  max_vessel_force_n: 0          # f_max per vessel row, eq. 25; 0: derived, a 2.5 mm patch dragged by d_t inside the tissue (1.97e-2 N at these defaults; core/contact_force_bound.h)
  probe_max_indentation_mm: 10.0 # deepest local dent one probe row may make (1 cm, the largest shift); sets its force bound
  probe_face_roughness_mm: 2.5   # no probe row where the footprint deviates from its local plane by more (RMS): a sulcus or a hole (issue 12)
  probe_rows: 1                  # 0: no probe (beta) rows, an ablation (brainshift ablate)
  vessel_rows: 1                 # 0: no vessel (Phi) rows, an ablation
  vessel_pairing: 1              # 0: nearest current MRA segment (§6.2.4); 1: nearest after a rigid vessel fit (suite 61.5% / 85.5% against 51.4% / 71.2%)
solver:
  max_steps: 60                  # linearized static steps (§4.3); the suite's converged solves took 8-42
  max_redetections: 0            # contact detections after the first, once converged on the rows in use (0: SOFA's one per solve)
  step_tolerance_mm: 0.1         # stop when the residual and the violation < this (core/registration_engine.h)
  pgs_max_iterations: 2000       # Gauss-Seidel sweeps of a constraint solve whose active-set guesses cycle
  pgs_tolerance_mm: 1.0e-5       # floor of a step's constraint-solve residual (each step stops at 0.01 x the residual)
  barrier_volume_ratio: 0.9      # compression barrier J_min (core/corotational_fem.h); 0: off
intraop:                         # extraction and registration; settable during surgery
  doppler_threshold: 0           # Doppler vessel threshold (image units); 0: automatic
  doppler_centreline_radius_mm: 1.5  # sub-voxel Doppler centrelines, the cross-section searched; 0: off
  doppler_edge_one_sided: 1      # a Doppler vessel point whose cross-section the sweep's edge cuts: its Phi
                                 # row across the edge one-sided (the vessel at or beyond the point); 0: off
  doppler_edge_margin_mm: 0.5    # cut: the edge nearer than the vessel's radius + this
  doppler_mask_centring_radius_mm: 1.5  # a Doppler point not cut moved to the middle of its mask within this
                                 # cross-section (mm), across the mask's own axis; 0: off
  doppler_edge_centring_radius_mm: 2.5  # a cut point, the same along the edge only; 0: off
  bmode_threshold: 0             # B-mode footprint threshold (image units); 0: automatic
  craniotomy_margin_mm: 5.0      # dura contacts this close to the aligned footprint are off
  rigid_prealign: 2              # rigidly pre-align the US data to the model: 0 never, 1 always, 2 on a
                                 # suspected localization error (the footprint outside the brain surface)
  footprint_outside_limit_mm: 2.0  # footprint's median farther outside the brain surface: localization error
  background_value: 0            # warped-image value where the brain has left
  probe_face: 1                  # 1: transducer on the k = 0 side of the B-mode grid; 0: unknown
  min_vessel_points: 8           # fewer US vessel points after decimation: flagged too sparse
  field_spacing_mm: 2.0          # displacement field grid over the MRI box (0: the MRI grid); 2 mm: trilinear
                                 # resampling error <= 0.1 mm at p99 of brain voxels (field_spacing_bench)
reconstruction:                  # tracked 2D frames to volumes (issue 16); settable during surgery
  spacing_mm: 0.5                # voxel size of the reconstructed Doppler and B-mode
  hole_fill_radius_voxels: 1     # hole-filling kernel half-width (0: none)
  min_frames: 10                 # fewer usable frames: the acquisition is refused
  min_sweep_length_mm: 5         # a sweep spanning less: refused
  time_offset_s: 0               # tracker-to-video offset: a frame at t has the pose stamped t + this
  max_pose_gap_s: 0.1            # a frame this far from the pose before or after it has no pose (skipped)
  max_frames: 3000               # frames held per streamed acquisition (both channels)
  max_megabytes: 512             # frame bytes held per streamed acquisition (one byte a pixel)
  max_duration_s: 120            # first to last frame of one streamed acquisition
