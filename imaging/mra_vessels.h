// Preoperative vessel centrelines from an MRA (Morin et al. 2017 §5.1.4, after Vermandel
// et al. 2007), then skeletonized as in §5.1.5 (imaging/vessel_skeleton.h).
//
//  1. Crop: the voxels whose centres lie in the RAS box centre +- half extent, clipped to
//     the volume (held in the index-aligned block of voxels around the box; for an oblique
//     volume the block's corners outside the box take no part). A box that misses the
//     volume, or leaves fewer than 2 voxels along an axis, is an error.
//  2. MIP along each of the three index axes (i, j, k; "x, y, z" of the paper) over the
//     cropped voxels: three 2D images of maxima (rays with no cropped voxel left out).
//  3. Each MIP is thresholded just after the second peak of its histogram (background and
//     soft tissue): the rule, bins and smoothing are in imaging/intensity_threshold.h.
//  4. Back-projection and intersection: a voxel is a vessel voxel iff its ray is above the
//     threshold in all three MIPs AND its own intensity is >= the lowest of the three
//     thresholds. The voxel test is our addition: the three back-projected cylinders also
//     intersect where unrelated vessels only cross in projection ("ghost" voxels, which
//     would bridge separate vessels); a voxel on a vessel is itself bright. Measured on the
//     test MRA (tests/imaging/mra_vessels_test.cc, 4 grids): without the voxel test
//     16-33 branches and 57-75% of the points within 2 voxels of the true tree; with it
//     5-7 branches (true: 5) and 100%.
//  5. skeletonize (§5.1.5) with options.skeleton: 26-connected components under
//     skeleton.min_component_volume_mm3 (noise) and round blobs (no branch survives the tip
//     trimming) give no skeleton.
//  6. With options.refinement, the centrelines move between voxel centres to the MRA
//     intensity's centroid across each branch (imaging/centreline_refinement.h).
// Output: centreline points in patient RAS mm with radii (mm), edges.
#pragma once

#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "imaging/centreline_refinement.h"
#include "imaging/vessel_skeleton.h"

#include <array>
#include <cstdint>
#include <optional>

namespace brainshift {

struct MraExtractionOptions {
  std::array<double, 3> crop_centre_ras_mm{};   // centre of the crop box, patient RAS mm
  std::array<double, 3> crop_half_extent_mm{};  // half sizes of the box along R, A, S, mm; > 0
  SkeletonParameters skeleton;
  std::optional<CentrelineRefinementParameters> refinement = CentrelineRefinementParameters{};  // nullopt: step 6 off
};

struct MraExtractionReport {
  float threshold = 0;             // the lowest of the three MIP thresholds (MRA units)
  std::int64_t mask_voxels = 0;    // vessel voxels after step 4
  int components_kept = 0;         // components that gave a skeleton
  int branches = 0;
  int junctions = 0;
  CentrelineRefinementReport refinement;  // step 6: points moved and their mean move
};

// Throws std::invalid_argument on a malformed volume, a non-positive or non-finite crop
// extent, or a crop box outside the volume (the message gives the box and the volume's
// RAS bounds); std::runtime_error when no vessel is found (a flat MIP, an empty mask or
// no skeleton branch: the message gives the three thresholds and the mask size).
SkeletonGraph extract_mra_vessels(const ScalarVolume& mra, const MraExtractionOptions& options,
                                  MraExtractionReport* report = nullptr);

}  // namespace brainshift
