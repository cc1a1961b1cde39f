// The swept region's edge, seen from a US vessel centreline point: how far the edge is and
// which way it faces. Our addition to §5.2.1. A vessel that the edge of the sweep cuts
// lengthwise shows only the part of its cross-section inside the sweep; the Doppler
// centreline of that part lies inside the true axis, across the edge (on colin27 s3
// parietal left fe a10, 84% of the centreline points more than 0.8 mm from the true vessel
// lie within 1.5 mm of the edge, against 6% of those within 0.3 mm; two thirds of their
// squared error across the vessel lies along the edge's normal; docs/measurements/
// history.md, "vessels cut by the sweep's edge"). Such a point is measured along the edge;
// across it the vessel's axis lies at or beyond the point, and the engine's Phi row across
// the edge is one-sided (core/constraint_detection.h).
//
// The swept region is the B-mode voxels > 0, as for the footprint (imaging/probe_footprint.h:
// the reconstruction writes 0 outside the sweep), and any pocket of voxels <= 0 it encloses
// (an anechoic cavity: not 6-connected to the grid's faces through voxels <= 0); beyond the
// grid is outside too. For a point p, with O the centres of the outside voxels within
// search_radius_mm of p:
//   distance_mm = max(min_{o in O} |o - p| - s / 2, 0)   (s: the smallest spacing; the
//                 edge lies half a voxel before the first outside centre)
//   inward_ras  = p - mean{o in O : |o - p| <= min |o - p| + s}, unit: the edge's normal
//                 into the sweep, averaged over the nearest outside voxels
// and, with no outside voxel within the search radius, distance_mm = +inf and inward_ras
// = 0. Patient RAS mm. Deterministic.
#pragma once

#include "core/volume.h"

#include <array>
#include <vector>

namespace brainshift {

struct SweepEdgeSample {
  double distance_mm = 0;               // from the point to the swept region's edge, mm
  std::array<double, 3> inward_ras{};  // unit normal of the edge into the sweep; 0 when none is near
};

// Throws std::invalid_argument on a malformed volume (as ImageGrid), a non-finite point or
// a search radius not in (0, 20] mm.
std::vector<SweepEdgeSample> sweep_edge_near(const ScalarVolume& bmode,
                                             const std::vector<std::array<double, 3>>& points_ras_mm,
                                             double search_radius_mm);

}  // namespace brainshift
