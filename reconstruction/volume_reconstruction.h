// Volume reconstruction from a freehand sweep of tracked 2D ultrasound frames (issue 16),
// the method of PLUS's reconstructor (Gobbi and Peters 2002):
//   1. frames are checked and skipped, each reason counted: an invalid pose, a duplicate
//      (the timestamp of the last used frame, or its pose and pixels again: a frozen
//      video), a timestamp before the last used one;
//   2. the grid is aligned with the sweep (sweep_grid): i along the middle used frame's
//      columns, k along its rows (the depth, made orthogonal to i), j = k x i across the
//      frames (the sweep direction); its box holds the centres of every used frame's
//      corner pixels (so at a spacing equal to the pixel size the voxel centres fall on
//      the pixel centres of the middle frame, not halfway between them, where the nearest
//      voxel would be a tie); its spacing is a parameter. So the transducer (row 0) is on the grid's k = 0 side, the
//      probe-aligned convention the extraction reads (intraop.probe_face = 1);
//   3. pixel nearest neighbour: each pixel goes to the voxel nearest to its centre, where
//      the frames' values are compounded, by their mean (B-mode) or their maximum
//      (power Doppler: a vessel seen in one frame stays a vessel);
//   4. hole filling: an empty voxel whose (2 r + 1)^3 neighbourhood holds data in at least
//      a given fraction of its voxels takes their mean (or maximum).
// Voxels without data stay 0: the convention of the US volumes the registration reads
// (0 outside the swept region, intraop/us_extraction.h).
// Positions in patient RAS mm: RAS = reference_to_ras * image_to_reference * (c, r, 0, 1),
// with reference_to_ras the navigation system's patient registration (PLUS's
// ReferenceToRas, a TRANSFORM or a parameter).
#pragma once

#include "core/parameters.h"
#include "core/volume.h"
#include "reconstruction/tracked_frame.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <vector>

namespace brainshift {

enum class Compounding { kMean, kMax };

struct ReconstructionOptions {
  double spacing_mm = 0.5;               // output voxel size; > 0
  int hole_fill_radius_voxels = 1;       // r of the hole-filling kernel; 0: no hole filling
  double hole_fill_min_fraction = 0.25;  // of the kernel's voxels with data, in (0, 1]
  int min_frames = 10;                   // fewer used frames is an error; >= 1
  double min_sweep_length_mm = 5;        // a sweep whose frame centres span less is an error; >= 0
  std::int64_t max_voxels = 200'000'000;  // a larger grid is an error (memory: 9 bytes a voxel while compounding)
};

struct ReconstructionReport {
  int frames = 0;                  // given
  int frames_used = 0;
  int skipped_invalid_pose = 0;
  int skipped_duplicate = 0;
  int skipped_out_of_order = 0;
  double sweep_length_mm = 0;      // largest distance between two used frames' centres
  std::int64_t voxels = 0;         // of the grid
  std::int64_t voxels_with_data = 0;   // reached by a pixel
  std::int64_t voxels_hole_filled = 0;
};

// The frames the reconstruction uses (indices into `frames`, in order), the skips counted
// in `report`. Throws std::invalid_argument when a frame's pixel count is not columns *
// rows, when the frames differ in size, when no frame has a valid pose, when fewer than
// options.min_frames remain or when they span less than options.min_sweep_length_mm.
std::vector<int> usable_frames(const std::vector<TrackedFrame>& frames, const ReconstructionOptions& options,
                               ReconstructionReport* report = nullptr);

// The empty grid (voxels all 0) aligned with the sweep of `used` frames, in RAS. Throws
// std::invalid_argument when it would exceed options.max_voxels or the spacing is not > 0.
ScalarVolume sweep_grid(const std::vector<TrackedFrame>& frames, const std::vector<int>& used,
                        const Matrix4Rows& reference_to_ras, const ReconstructionOptions& options);

// Reconstructs the `used` frames onto `grid` (its size and X_ras_ijk; its voxels are
// replaced). Fills report's voxel counts.
ScalarVolume reconstruct_on_grid(const std::vector<TrackedFrame>& frames, const std::vector<int>& used,
                                 const Matrix4Rows& reference_to_ras, const ScalarVolume& grid,
                                 Compounding compounding, const ReconstructionOptions& options,
                                 ReconstructionReport* report = nullptr);

// usable_frames, sweep_grid and reconstruct_on_grid in one call.
ScalarVolume reconstruct_volume(const std::vector<TrackedFrame>& frames, const Matrix4Rows& reference_to_ras,
                                Compounding compounding, const ReconstructionOptions& options,
                                ReconstructionReport* report = nullptr);

// One tracked US acquisition from its two sweeps: the B-mode by mean compounding on its
// own sweep grid, the power Doppler by maximum compounding on the same grid (one grid for
// the two volumes, as the registration reads them). Throws what usable_frames and
// sweep_grid throw, naming the channel.
struct SweepVolumes {
  ScalarVolume bmode, doppler;
  ReconstructionReport bmode_report, doppler_report;
};
SweepVolumes reconstruct_acquisition(const std::vector<TrackedFrame>& bmode, const std::vector<TrackedFrame>& doppler,
                                     const Matrix4Rows& reference_to_ras, const ReconstructionOptions& options);

// The options of the reconstruction.* parameters (core/parameters.h); max_voxels stays.
ReconstructionOptions reconstruction_options(const ReconstructionParameters& parameters);

// The report as JSON: frames, frames_used, the three skip counts, sweep_length_mm and the
// voxel counts (reconstruction.json of `brainshift reconstruct`, the daemon's job STATUS).
nlohmann::json report_json(const ReconstructionReport& report);

}  // namespace brainshift
