// Doppler centreline points of a vessel that the sweep's edge cuts, re-centred along the
// edge on the vessel's own Doppler mask. Our addition to §5.1.5 and §5.2.1. Where the edge
// cuts a vessel lengthwise (imaging/sweep_edge.h), its mask inside the sweep is a sliver,
// and the skeleton traced through a sliver wanders across it: the branch direction from
// the skeleton's neighbours is off, the sub-voxel centroid (imaging/centreline_refinement.h)
// is taken in a tilted plane, and the point stays off the middle of its mask along the
// edge (on colin27 s3 parietal left fe a10, 0.64 mm RMS along the edge on the cut points
// against 0.33 mm on the others; 0.46 mm once centred as below; docs/measurements/
// history.md, "cut vessels re-centred along the edge"). Across the edge the point stays:
// there the visible part's middle lies inside the true axis, and the engine's row across
// the edge is one-sided (core/constraint_detection.h).
//
// For a point p with the edge's inward unit normal n (a 0 normal: not cut, not moved), the
// mask M = the Doppler voxels >= threshold, voxel centres x_v, d_v = x_v - p:
//   t   = the principal axis of {d_v : v in M, |d_v| <= axis_radius_mm} (the largest
//         eigenvector of their scatter about their mean): the vessel's direction from its
//         mask, not from the skeleton;
//   n'  = (n - (n . t) t) / |...|, b = t x n': the direction along the edge, across the vessel;
//   p'  = p + b * mean{d_v . b : v in M, |d_v . t| <= slab_mm, |d_v - (d_v . t) t| <= disc_radius_mm}.
// A point stays where it is with fewer than 4 mask voxels for its axis, with no mask voxel
// in its disc, or where |n - (n . t) t| < 0.5 (the edge's normal within 30 degrees of the
// vessel: the vessel leaves the sweep through the edge rather than running along it).
// Patient RAS mm, on the Doppler volume's grid. Deterministic.
#pragma once

#include "core/volume.h"
#include "imaging/sweep_edge.h"

#include <array>
#include <vector>

namespace brainshift {

struct CutVesselCentringParameters {
  double disc_radius_mm = 2.5;  // the cross-section whose mask is centred, mm; > 0
  double axis_radius_mm = 2.0;  // the ball whose mask gives the vessel's direction, mm; > 0
  double slab_mm = 1.0;         // half-thickness of the cross-section along the vessel, mm; > 0
};

struct CutVesselCentringReport {
  int cut = 0;              // points with a nonzero normal
  int moved = 0;            // of those, points moved
  double mean_move_mm = 0;  // their mean move
};

// edge has one sample per point (sweep_edge_near), its inward normal 0 where the point is
// not cut. Returns the points, the cut ones re-centred. Throws std::invalid_argument on
// parameters out of range, a malformed volume (as ImageGrid), a count mismatch or a
// non-finite point.
std::vector<std::array<double, 3>> centre_cut_vessel_points(const ScalarVolume& doppler, double threshold,
                                                            const std::vector<std::array<double, 3>>& points_ras_mm,
                                                            const std::vector<SweepEdgeSample>& edge,
                                                            const CutVesselCentringParameters& parameters = {},
                                                            CutVesselCentringReport* report = nullptr);

}  // namespace brainshift
