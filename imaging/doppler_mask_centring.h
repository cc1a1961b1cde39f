// Doppler centreline points moved to the middle of their vessel's Doppler mask, across the
// vessel's axis taken from the mask itself. Our addition to §5.1.5 and §5.2.1.
//
// The sub-voxel centroid (imaging/centreline_refinement.h) is taken in the plane normal to
// the skeleton's own direction, and where the skeleton wanders that plane is tilted:
//   - where the sweep's edge cuts a vessel lengthwise (imaging/sweep_edge.h), its mask is a
//     sliver and the skeleton traced through it wanders across it (on colin27 s3 parietal
//     left fe a10, 0.64 mm RMS along the edge on the cut points against 0.33 mm on the
//     others; 0.46 mm once centred as below);
//   - on a freehand 2D sweep reconstructed onto a grid, the Doppler mask is rough and so is
//     the skeleton (on s3 parietal left analytic a5, the points not cut lie 0.53 mm from
//     the true vessel in the median, against 0.11 mm from the 3D volume; 0.41 mm once
//     centred as below, 0.30 mm with a 2.5 mm cross-section).
// docs/measurements/history.md, "Doppler points centred on their mask".
//
// For a point p, the mask M = the Doppler voxels >= threshold, voxel centres x_v,
// d_v = x_v - p:
//   t     = the principal axis of {d_v : v in M, |d_v| <= axis_radius_mm} (the largest
//           eigenvector of their scatter about their mean): the vessel's direction;
//   D(R)  = {d_v - (d_v . t) t : v in M, |d_v . t| <= slab_mm, |d_v - (d_v . t) t| <= R}:
//           the mask's cross-section within R of p;
//   a point not cut (its edge normal 0): p' = p + mean D(whole_radius_mm);
//   a cut point, with the edge's inward unit normal n: n' = (n - (n . t) t) / |...|,
//           b = t x n' (along the edge, across the vessel), p' = p + b mean{b . d : d in
//           D(cut_radius_mm)}. Across the edge the point stays: there the visible part's
//           middle lies inside the true axis, and the engine's row across the edge is
//           one-sided (core/constraint_detection.h).
// A point stays where it is with fewer than 4 mask voxels for its axis, with an empty
// cross-section, with its radius 0, or, cut, where |n - (n . t) t| < 0.5 (the edge's normal
// within 30 degrees of the vessel: the vessel leaves the sweep through the edge rather
// than running along it). Patient RAS mm, on the Doppler volume's grid. Deterministic.
#pragma once

#include "core/volume.h"
#include "imaging/sweep_edge.h"

#include <array>
#include <vector>

namespace brainshift {

struct DopplerMaskCentringParameters {
  double whole_radius_mm = 1.5;  // a point not cut: the cross-section centred, mm; 0: not moved; >= 0
  double cut_radius_mm = 2.5;    // a cut point: the cross-section centred along the edge, mm; 0: not moved; >= 0
  double axis_radius_mm = 2.0;   // the ball whose mask gives the vessel's direction, mm; > 0
  double slab_mm = 1.0;          // half-thickness of the cross-section along the vessel, mm; > 0
};

struct DopplerMaskCentringReport {
  int whole = 0, cut = 0;                     // points not cut and cut
  int whole_moved = 0, cut_moved = 0;         // of those, points moved
  double whole_mean_move_mm = 0, cut_mean_move_mm = 0;  // their mean move
};

// edge has one sample per point (sweep_edge_near), its inward normal 0 where the point is
// not cut. Returns the points, moved. Throws std::invalid_argument on parameters out of
// range, a malformed volume (as ImageGrid), a count mismatch or a non-finite point.
std::vector<std::array<double, 3>> centre_on_doppler_mask(const ScalarVolume& doppler, double threshold,
                                                          const std::vector<std::array<double, 3>>& points_ras_mm,
                                                          const std::vector<SweepEdgeSample>& edge,
                                                          const DopplerMaskCentringParameters& parameters = {},
                                                          DopplerMaskCentringReport* report = nullptr);

}  // namespace brainshift
