// Sub-voxel centreline refinement: each skeleton point moves, in the plane normal to its
// branch, to the centroid of the vessel's intensity around it. Our addition to §5.1.5:
// the traced skeleton's points lie on voxel centres, so a centreline is off by up to half
// a voxel per axis, and the branch B-spline (core/smoothing_spline.h) removes only part of
// it. A thin vessel's partial-volume profile (MRA) or flow signal (Doppler) is symmetric
// about its axis, so its centroid finds the axis between voxel centres.
//
// For a point p whose branch direction is the unit t (the chord between its two
// neighbours; the edge to its only neighbour at an end):
//   the voxels v of the cube of half-width ceil(radius_mm / spacing) voxels around p's
//   nearest voxel, background b = the median intensity of that cube (a thin vessel fills
//   few of its voxels), d_v = x_v - p, d_perp = d_v - (d_v . t) t;
//   weights w_v = max(I_v - b, 0) where |d_perp| <= radius_mm and |d_v . t| <= slab_mm;
//   p' = p + sum_v w_v d_perp / sum_v w_v.
// Junctions (3 or more neighbours), isolated points and points with no weight stay where
// they are. Every point moves from the positions given (one pass, order-free). Patient
// RAS mm. Measured on colin27 s1 frontal right (the skeleton's median distance to the
// true centreline): MRA 0.37 -> 0.19 mm, Doppler 0.30 -> 0.21 mm
// (docs/measurements/history.md, "sub-voxel centrelines").
#pragma once

#include "core/skeleton_graph.h"
#include "core/volume.h"

#include <optional>

namespace brainshift {

struct CentrelineRefinementParameters {
  double radius_mm = 1.5;  // the cross-section searched, mm; > 0
  double slab_mm = 1.0;    // half-thickness of the slab along the branch, mm; > 0
};

struct CentrelineRefinementReport {
  int moved = 0;            // points moved
  double mean_move_mm = 0;  // their mean move
};

// The refinement of a configured cross-section radius (model.mra_centreline_radius_mm,
// intraop.doppler_centreline_radius_mm): the default slab at that radius; none at 0 or less.
std::optional<CentrelineRefinementParameters> centreline_refinement_of_radius(double radius_mm);

// Throws std::invalid_argument on parameters out of range, a malformed volume (as
// ImageGrid), or edges indexing outside the skeleton.
void refine_centreline(SkeletonGraph& skeleton, const ScalarVolume& intensity,
                       const CentrelineRefinementParameters& parameters = {},
                       CentrelineRefinementReport* report = nullptr);

}  // namespace brainshift
