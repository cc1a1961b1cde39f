# brainshift default parameters (Morin et al. 2017, Table 4, and the solver's).
# Units: mm, N, s; stress in N/mm^2 (1.5 kPa = 1.5e-3). Every subcommand reads this
# file unless --config names another; --set section.key=value overrides one key.
material:
  youngs_modulus_brain_n_per_mm2: 1.5e-3   # E brain (1.5 kPa), > 0
  youngs_modulus_tumor_n_per_mm2: 1.0e-2   # E tumor (10 kPa), > 0
  poisson_ratio: 0.45                      # nu, in (-1, 0.5)
constraints:
  vessel_decimation_mm: 2.5      # US vessel skeleton: 1 point / 2.5 mm (§5.2.3)
  footprint_decimation_mm: 10.0  # probe footprint: 1 point / 10 mm (§5.2.3)
  outlier_threshold_mm: 1.5      # d_t, eq. 24
  max_vessel_force_n: 1.0e-3     # f_max per vessel row, eq. 25
solver:
  max_steps: 20                  # linearized static steps (§4.3)
  step_tolerance_mm: 0.1         # stop when the largest nodal increment < this
  pgs_max_iterations: 500        # Gauss-Seidel sweeps per step
  pgs_tolerance_mm: 1.0e-5       # floor of a step's PGS residual (each step stops at 0.1 x the last increment)
