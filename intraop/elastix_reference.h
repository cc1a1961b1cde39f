// Image-based reference registration with Debian's elastix 5.0.1 (GitHub issue 5): what a
// user might pick instead of the constraint-based method of Morin et al. 2017 for MRI-to-
// B-mode registration, run on the same cases so that the speed-accuracy chart (§7.2,
// Fig. 12) holds it as a reference point. elastix and transformix run as child processes
// (posix_spawnp, argument vectors, no shell) on files in a temporary folder.
//
// Registration: fixed = the B-mode volume (intraop), moving = the MRI (preop); fixed mask
// = the swept region, the B-mode voxels > 0 (the reconstruction is 0 outside it). Two
// stages, each AdvancedMattesMutualInformation, adaptive stochastic gradient descent,
// `resolutions` pyramid levels, RandomCoordinate sampling of `samples` points per
// iteration with a fixed RandomSeed: a rigid (Euler, centre of rotation = fixed image
// centre, identity start: the tracked US is already in the MRI's RAS frame), then a cubic
// B-spline with final control-point spacing grid_spacing_mm (spacing schedule 2^(R-1-r)).
// Recursive pyramids with elastix's default schedule (factor 2^(R-1-r) in voxels, per
// image). No regularization term: on a translated blob phantom the rigid stage is exact
// to 0.03 mm and the B-spline stage then bends by up to ~0.8 mm where structure is thin.
//
// Frames and the inversion. elastix's result maps FIXED points to MOVING points:
//   T(y) = y + d(y),  y intraop (B-mode grid)  ->  T(y) preop (MRI),
// the BACKWARD map; transformix samples d at the B-mode voxel centres (deformationField,
// LPS components on disk, read as RAS by imaging/image_io.h). The product's field is the
// FORWARD one on the MRI grid (DESIGN.md §4): x preop -> x + u(x) intraop, so u(x) = y - x
// with T(y) = x. At each MRI voxel centre x inside the box of the B-mode voxel centres:
//   y_0 = x,   y_{n+1} = x - d(y_n)          (d trilinear, voxel_grid.h),
// stopped when |y_{n+1} - y_n| < inversion_tolerance_mm, u(x) = y_{n+1} - x. The iteration
// is a contraction when |grad d| < 1 (a folding-free B-spline). An iterate outside the box
// reads d at the nearest point of the box (d extended constantly). Outside the box u = 0:
// the US says nothing there (documented, and counted in covered_voxel_count).
//
// Timing: `seconds` is the wall time of elastix + transformix + reading the field +
// inversion (not writing the inputs nor deleting the folder).
//
// Errors: std::invalid_argument for bad options or volumes (naming the value, e.g. a
// B-mode with no voxel > 0: an empty mask); std::runtime_error when a program cannot be
// started or fails, naming it, its exit status, the folder and the tail of its log.
#pragma once

#include "core/volume.h"
#include "intraop/voxel_grid.h"

#include <cstdint>
#include <string>

namespace brainshift {

struct ElastixOptions {
  double grid_spacing_mm = 10.0;  // final B-spline control-point spacing, mm, > 0
  int iterations = 250;           // MaximumNumberOfIterations per resolution and stage, >= 1
  int samples = 4000;             // NumberOfSpatialSamples per iteration, >= 1
  int resolutions = 3;            // NumberOfResolutions, in [1, 8]
  int histogram_bins = 32;        // NumberOfHistogramBins of the Mattes MI, >= 4
  std::uint32_t random_seed = 121212;  // RandomSeed: same inputs, same thread count -> same output
  int thread_count = 0;           // -threads of elastix and transformix and the inversion; 0 = all cores
  double inversion_tolerance_mm = 0.01;  // stop |y_{n+1} - y_n| < tolerance, mm, > 0
  int inversion_max_iterations = 20;     // >= 1
  bool keep_folder = false;       // keep the temporary folder (inputs, parameters, logs, field)
  std::string work_parent;        // where the temporary folder goes; empty = temp_directory_path()
  std::string elastix_program = "elastix";        // looked up on PATH unless it holds a '/'
  std::string transformix_program = "transformix";
};

struct ElastixResult {
  VectorVolume forward_displacement_mm;  // u(x) on the MRI grid, RAS components, mm; 0 outside the US box
  double seconds = 0;                    // elastix + transformix + reading + inversion, wall time, s
  double elastix_seconds = 0;            // of which elastix, s
  double transformix_seconds = 0;        // of which transformix, s
  double inversion_seconds = 0;          // of which reading the field and inverting it, s
  std::int64_t covered_voxel_count = 0;  // MRI voxels inside the US box (where u comes from elastix)
  std::int64_t unconverged_voxel_count = 0;  // of those, where the tolerance was not reached
  double max_inversion_residual_mm = 0;  // max |y + d(y) - x| over the covered voxels, mm
  std::string log_tail;                  // last lines of elastix.log
  std::string folder;                    // the temporary folder (removed unless keep_folder)
};

// Registers `mri` (moving) to `bmode` (fixed, 0 outside the swept region) with elastix and
// returns the forward displacement field on the MRI grid (see the header comment).
ElastixResult run_elastix_reference(const ScalarVolume& mri, const ScalarVolume& bmode,
                                    const ElastixOptions& options = {});

struct ForwardFromBackward {
  VectorVolume forward_displacement_mm;  // on the requested grid, RAS, mm
  std::int64_t covered_voxel_count = 0;
  std::int64_t unconverged_voxel_count = 0;
  double max_residual_mm = 0;            // max |y + d(y) - x|, mm
};

// The inversion step alone: from a backward displacement d (RAS components, mm, on its own
// grid: T(y) = y + d(y)) to the forward field u on `grid` by the fixed-point iteration of
// the header comment. Deterministic for any thread count (0 = all cores).
ForwardFromBackward forward_from_backward_field(const VectorVolume& backward_displacement_mm,
                                                const VoxelGrid& grid, double tolerance_mm,
                                                int max_iterations, int thread_count);

}  // namespace brainshift
