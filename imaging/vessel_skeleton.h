// Vessel centrelines from a binary vessel mask (Morin et al. 2017 §5.1.5), shared by the
// preoperative MRA (§5.1.4) and the intraoperative Doppler (§5.2.1) extraction.
//
// The work runs on the block of voxels around the vessels (one voxel of background
// margin), which gives the same skeleton as the whole volume (tested) in less time.
// Per 26-connected component of the mask (components under min_component_volume_mm3
// dropped):
//  1. DBF: distance from each vessel voxel to the nearest background voxel, mm
//     (imaging/distance_map.h).
//  2. Voxel graph: 26-neighbours, edge cost = length_mm / (mean DBF of its two voxels)^e,
//     so that paths along the centre (large DBF) are cheap. The paper's "inverse DBF" is
//     e = 1; we default to e = 2: with e = 1 minimum-cost paths cut the inner corner of a
//     bifurcation, and 3 of the 6 junctions of the reference test tree (radii 1.2-2 mm, on
//     three grids) landed 2.1-3.6 mm from the true ones; with e = 2 all 6 lie 0.4-1.5 mm
//     away (e = 4 or 8 passed the same test).
//  3. Modified Dijkstra (Wan et al. 2002, "Automatic centerline extraction for virtual
//     colonoscopy"): root = the voxel of largest DBF; one Dijkstra pass gives every voxel
//     its minimum-cost path to the root and the length (mm) of that path. Repeatedly the
//     uncovered voxel farthest along its path is taken; its path is traced back until it
//     meets the skeleton. The branch's tip is trimmed to the first path voxel whose
//     maximal ball (radius DBF) contains the tip voxel, so that a branch ends at the
//     centre of its end cap and a surface bump gives a branch of length ~0. Voxels within
//     coverage_scale * DBF of any voxel of the traced path become covered. The branch is
//     added when it reaches >= min_branch_length_mm beyond the surface of the vessel it
//     joins: trimmed length minus the DBF of its join voxel (the parent's radius; nothing
//     subtracted for a branch leaving the root); otherwise only the coverage is kept.
//     Stops when every voxel is covered. (Measuring from the join voxel instead kept a
//     2.3 mm twig off a 1.2 mm-radius vessel at 0.9-1 mm voxels, and up to 2 extra
//     branches on the 4 test MRAs.)
//  4. The voxel tree is cut into branches (chains between points of degree != 2); each is
//     smoothed by a cubic smoothing B-spline and resampled every resample_spacing_mm
//     (core/smoothing_spline.h) with its two end points kept, so junctions stay shared
//     and the topology (junctions, ends, branches) is that of the voxel tree.
// Radii: DBF - min spacing / 2 (>= min spacing / 2), interpolated along each branch.
// Output in patient RAS mm. Deterministic (ties broken by voxel index; single thread
// apart from ITK's exact distance transform, whose result does not depend on threads).
#pragma once

#include "core/skeleton_graph.h"
#include "core/smoothing_spline.h"
#include "core/volume.h"

#include <cstdint>

namespace brainshift {

struct SkeletonParameters {
  double min_component_volume_mm3 = 2.0;  // smaller 26-connected components dropped; >= 0
  double min_branch_length_mm = 2.0;      // shortest branch added, beyond its parent's surface, mm; >= 0
  double dbf_exponent = 2.0;              // e in the edge cost length / DBF^e; > 0 (paper: 1)
  double coverage_scale = 1.5;            // covered radius around a path voxel, in DBFs; >= 1
  double resample_spacing_mm = 1.0;       // output point spacing along each branch, mm; > 0
  SmoothingSplineParameters smoothing;    // branch B-spline: knot spacing (mm) and penalty
};

struct SkeletonResult {
  SkeletonGraph graph;           // smoothed, resampled; radii_mm per point
  SkeletonGraph voxel_skeleton;  // the traced voxel tree (voxel centres, DBF radii), before smoothing
  int components_found = 0;      // 26-connected components of the mask
  int components_kept = 0;       // components that produced at least one branch
  int branches = 0;              // chains between points of degree != 2
  int junctions = 0;             // points of degree >= 3
  int ends = 0;                  // points of degree 1
};

// mask: vessel voxels != 0. Throws std::invalid_argument on a mask with no vessel voxel,
// no background voxel, a 2D or malformed volume, or parameters out of range;
// std::runtime_error when no component yields a branch (the message gives the largest
// component's volume and the limits).
SkeletonResult skeletonize(const Volume<std::uint8_t>& mask, const SkeletonParameters& parameters = {});

// The mask {voxel >= threshold} of `volume`, then as above.
SkeletonResult skeletonize(const ScalarVolume& volume, float threshold, const SkeletonParameters& parameters = {});

// Degree census of a graph: points of degree 1 (ends) and >= 3 (junctions), and the
// number of chains between points of degree != 2.
struct GraphTopology {
  int ends = 0;
  int junctions = 0;
  int branches = 0;
};
GraphTopology graph_topology(const SkeletonGraph& graph);

}  // namespace brainshift
