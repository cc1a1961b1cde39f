// Collision detection of the four constraints of §6.2, producing ConstraintRows.
//
// Collision vertices are numbered globally: the brain-surface vertices first, then
// the MRA skeleton points (offset = surface vertex count). Every function takes the
// current positions of the vertices it needs (mm, RAS) and appends rows.
//   Omega / Psi (§6.2.1-2): each active dura vertex x_j is projected on the smooth
//     dura surface (PN triangles over the fixed rest surface): p_j; the row's normal is
//     the vertex's rest normal, n_j = -m_j (m_j its area-weighted outward normal, so n_j
//     points into the brain, the free side); delta_j = n_j . (x_j - p_j)   (eq. 21).
//     The patch normal at p_j would jump where the dura folds (the midline face meets
//     the convexity at about 90 degrees): a vertex there moving 1-2 mm switched its
//     normal from (0.16, 0.05, 0.99) to (0.83, 0.05, 0.55) and the steps never settled
//     (ellipsoid phantom, issue 12). With the fixed vertex normal delta_j stays
//     continuous across the fold (the nearest point jumps between faces where its
//     distances to both are equal).
//   beta (§6.2.3): each footprint point p_j is carried along its probe beam n_j (the
//     normal of the footprint patch around p_j, into the brain) to where the line
//     p_j + t n_j meets the current brain-surface triangles, q_j (the hit nearest p_j;
//     the nearest surface point when the line misses). Depth and force are both along
//     the beam: delta_j = n_j . (q_j - p_j) >= 0 keeps the brain under the probe (eq. 22).
//     The paper (and issue 12) push along the normal of q_j's triangle instead; measured
//     (registration_engine_test, one point pressed 5 mm): that normal turns as the surface
//     dents and jumps when the hit changes triangle, so the residual + violation jumps from
//     0.36 to 1.44 mm for a 0.007 mm step and the line search stops unconverged; with
//     the fixed beam the same press converges. Then at most one row per triangle (the
//     deepest), the median rule |delta_j - median| <= max(d_t, 3 sigma),
//     sigma = 1.4826 MAD (eq. 24 with a robust width: the indentation varies across a
//     tilted footprint), and the force bound 0 <= lambda_j <= f_beta
//     (contact_force_bound.h).
//   Phi (§6.2.4-5): each US vessel point p_j -> its nearest current MRA segment
//     point q_j; two normals orthogonal to the segment (the first along q_j - p_j);
//     delta_jk = n_jk . (q_j - p_j)                                           (eq. 23)
//     then the outlier filter of §6.2.5 (eq. 24) and the bound f_max (eq. 25).
#pragma once

#include "core/collision_models.h"
#include "core/constraints.h"
#include "core/pn_triangle_surface.h"

#include <vector>

namespace brainshift {

// Omega (bilateral) or Psi (unilateral) rows for the given surface vertices;
// rest_vertex_normals: vertex_normals(dura.mesh()) (#V x 3, outward).
void detect_dura_contacts(const PnTriangleSurface& dura, const Positions& rest_vertex_normals,
                          const Positions& surface_positions_mm, const std::vector<int>& vertices,
                          ConstraintKind kind, std::vector<ConstraintRow>& rows);

// Beam direction at each footprint point (#F x 3, unit): the normal of the least-squares
// plane through the footprint points within radius_mm (all of them when fewer than 3
// are near), turned to point towards interior_mm (a point inside the brain).
Positions probe_beam_directions(const Positions& footprint_points_mm, const Eigen::Vector3d& interior_mm,
                                double radius_mm);

struct ProbeRowOptions {
  double max_force_n = 0;             // f_beta, per row (contact_force_bound.h); > 0
  double outlier_threshold_mm = 1.5;  // d_t of the median rule; > 0
};

struct ProbeFilterReport {
  int candidates = 0;            // footprint points
  int merged_same_triangle = 0;  // a deeper row hit the same surface triangle
  int rejected_outliers = 0;     // depth outside the median window
  double median_depth_mm = 0;    // median delta over the one-per-triangle rows
  int kept() const { return candidates - merged_same_triangle - rejected_outliers; }
};

// beta rows, at most one per surface triangle, pushing along the beam at its hit. Rows are ordered by footprint point. Throws std::invalid_argument when the
// beam count differs from the footprint's or the options are out of range.
ProbeFilterReport detect_probe_contacts(const Triangles& surface_triangles, const Positions& surface_positions_mm,
                                        const Positions& footprint_points_mm, const Positions& beam_directions,
                                        const ProbeRowOptions& options, std::vector<ConstraintRow>& rows);

// A candidate pairing of a US vessel point with its nearest MRA segment.
struct VesselPairing {
  int us_point = -1;
  int segment = -1;
  double t = 0;            // q = (1 - t) a + t b on the segment
  Eigen::Vector3d q_mm;    // nearest point on the segment
  double distance_mm = 0;  // d_j = |p_j - q_j|
};

struct VesselFilterReport {
  int candidates = 0;
  int rejected_same_segment = 0;  // another US point was nearer to the same segment
  int rejected_distance = 0;      // d_j outside [median - d_t, median + d_t]
  double median_distance_mm = 0;  // median over the one-per-segment pairings
  int kept() const { return candidates - rejected_same_segment - rejected_distance; }
};

// §6.2.5: keep the nearest pairing per segment, then those with d_j within d_t of
// the median (eq. 24). Deterministic (ties broken by US point index).
std::vector<VesselPairing> filter_vessel_pairings(std::vector<VesselPairing> pairings, double threshold_mm,
                                                  VesselFilterReport* report);

// Phi rows (two per kept pairing), bounded by +-max_force_n. vessel_vertex_offset is
// the global index of the first MRA point.
VesselFilterReport detect_vessel_contacts(const VesselSkeleton& mra_rest, const Positions& mra_positions_mm,
                                          int vessel_vertex_offset, const Positions& us_points_mm,
                                          double threshold_mm, double max_force_n,
                                          std::vector<ConstraintRow>& rows);

}  // namespace brainshift
