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
//   beta (§6.2.3): the probe face, known by the footprint points p_i, presses along its
//     normal n (probe_face_normal: the footprint's plane, into the brain) on the FE
//     boundary nodes under it, one unilateral row per node (node-to-surface contact).
//     A boundary node b is under the face when
//       - its nearest footprint point across the beam (lateral coordinates s, the plane
//         orthogonal to n) is within 3/4 of the footprint spacing h (the rim),
//       - its outward normal m_b faces the probe, m_b . n < -1/2,
//       - no other boundary face lies between it and the probe: the ray x_b - t n meets
//         none for d_t < t <= the search radius (a fold of brain above it; nearer faces
//         are those of its own thin surface cap, pressed with it).
//     Its row is
//         delta_b = n . x_b - h_face(s_b) >= 0,  0 <= lambda_b <= f_beta A_b / h^2   (eq. 22)
//     with h_face the face height n . p at s_b by a weighted least-squares plane through
//     the footprint points within 1.5 h (weights exp(-|s - s_b|^2 / (2 h^2)), the slope
//     damped where the points do not spread across it: at the rim a line of points
//     tilted the plane into a 10 mm cliff between two nodes 2 mm apart), and A_b a third
//     of the boundary faces around b: the force bound f_beta of a footprint patch h^2
//     (contact_force_bound.h) shared by area. A node gets no row where the face is rough
//     around it: the points' weighted RMS deviation from that plane exceeds
//     face_roughness_limit_mm (2.5 mm), where the footprint dips into a sulcus or a hole
//     and the height under the node is not known. Measured on the suite (issue 12, a
//     Python study of the 418 nodes under the face at 61e7fee, docs/measurements/
//     history.md): where the points deviated 2-3 mm from the plane, its
//     height lay 0.87 mm deeper than the node's true height on average (p90 3.2 mm);
//     under 0.5 mm, 0.25 mm shallower (p90 0.34 mm deeper). On s3 parietal left analytic
//     a5 one such node was pushed 7.7 mm in the first step, 1.68 times the case's largest
//     shift, where the truth moves it 2.9 mm. Then the median rule
//     |delta_b - median| <= max(d_t, 3 sigma), sigma = 1.4826 MAD (eq. 24 with a robust
//     width: the indentation varies across a tilted footprint).
//     Measured on colin27 (issue 12): the paper's rows, one per footprint point on a
//     triangle of the 9 mm collision surface, load 42 points of a 4260-node boundary,
//     each through one small cap tet, and crush it (a point load on a soft solid dents
//     without bound as the mesh is refined); the K0 iteration then creeps and stops
//     unconverged (0 of 12 suite cases converged, at 20 steps and 2 redetections). Rows on
//     every node under the face spread the force as a contact pressure (9 of 12 converged
//     at 60 steps without redetection, min V / V0 0.16-0.54). One direction for the
//     whole face: the local plane normals of the footprint turned by up to 50 degrees at
//     its rim and pushed rim nodes sideways by 11 mm; and the normal of the deforming
//     brain surface turns as it dents (registration_engine_test, one point pressed 5 mm:
//     the residual + violation jumped from 0.36 to 1.44 mm for a 0.007 mm step).
//   Phi (§6.2.4-5): each US vessel point p_j -> its nearest current MRA segment
//     point q_j; two normals orthogonal to the segment (the first along q_j - p_j);
//     delta_jk = n_jk . (q_j - p_j)                                           (eq. 23)
//     then the outlier filter of §6.2.5 (eq. 24) and the bound f_max (eq. 25).
//     Our addition: a US point with an edge normal e_j (its vessel cut lengthwise by the
//     sweep's edge, imaging/sweep_edge.h) shows only the part of the vessel inside the
//     sweep, so its true axis lies at or beyond it across the edge, never inside it. Where
//     e_j's part across the segment, e_perp = e_j - (e_j . a) a for the segment's unit axis
//     a, has |e_perp| >= kEdgeAcrossMin, the first normal is n_j1 = -e_perp / |e_perp| and
//     its row is unilateral, delta_j1 >= 0 with 0 <= lambda_j1 <= f_max: it pushes the
//     MRA vessel out to the US point when it lies farther into the sweep than the point,
//     and lets it lie beyond. The row along the edge, n_j2 = a x n_j1, stays bounded as
//     above. Elsewhere (the edge across the vessel's end, where the error lies along the
//     vessel and Phi does not see it) both rows stay. Measured on the suite (history.md, "vessels cut by the sweep's
//     edge"): mean vessel landmark error 0.992 -> 0.957 mm; left out instead of
//     one-sided, 0.967.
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

// The probe face's normal into the brain: the least-squares plane normal of the footprint
// points, turned towards interior_mm (a point inside the brain); with 1 or 2 points, the
// direction from them to interior_mm. Throws std::invalid_argument without a point.
Eigen::Vector3d probe_face_normal(const Positions& footprint_points_mm, const Eigen::Vector3d& interior_mm);

struct ProbeRowOptions {
  double spacing_mm = 5;                // h: the footprint decimation step; > 0
  double patch_force_bound_n = 0;       // f_beta of one footprint patch h^2 (contact_force_bound.h); > 0
  double outlier_threshold_mm = 1.5;    // d_t of the median rule; > 0
  double search_radius_mm = 25;         // boundary nodes farther than this from every footprint point
                                        // are not under the face (2 d_max + h at the defaults); > 0
  double face_roughness_limit_mm = 2.5; // no row where the footprint's weighted RMS deviation from the
                                        // plane fitted at the node exceeds this; > 0
};

struct ProbeFilterReport {
  int candidates = 0;            // boundary nodes under the probe face and facing it
  int rejected_rough = 0;        // the footprint around the node is rougher than face_roughness_limit_mm
  int rejected_outliers = 0;     // depth outside the median window
  double median_depth_mm = 0;    // median delta over the candidates not rejected as rough
  int kept() const { return candidates - rejected_rough - rejected_outliers; }
};

// beta rows on the boundary nodes under the probe face. boundary_faces: the FE
// boundary (tet_mesh.h boundary_faces, counter-clockwise seen from outside) over the
// nodes node_positions_mm. Row b acts on collision vertex vertex_offset + s with
// contact_nodes[s] its FE node (appended; rows ordered by node). Throws
// std::invalid_argument when the beam is not a unit vector or an option is out of range.
ProbeFilterReport detect_probe_contacts(const Triangles& boundary_faces, const Positions& node_positions_mm,
                                        const Positions& footprint_points_mm, const Eigen::Vector3d& beam_direction,
                                        const ProbeRowOptions& options, int vertex_offset,
                                        std::vector<int>& contact_nodes, std::vector<ConstraintRow>& rows);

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
  int edge_one_sided = 0;         // kept pairings whose row across the sweep's edge is one-sided
  int rejected_same_segment = 0;  // another US point was nearer to the same segment
  int rejected_distance = 0;      // d_j outside [median - d_t, median + d_t]
  double median_distance_mm = 0;  // median over the one-per-segment pairings
  int kept() const { return candidates - rejected_same_segment - rejected_distance; }
};

// §6.2.5: keep the nearest pairing per segment, then those with d_j within d_t of
// the median (eq. 24). Deterministic (ties broken by US point index).
std::vector<VesselPairing> filter_vessel_pairings(std::vector<VesselPairing> pairings, double threshold_mm,
                                                  VesselFilterReport* report);

// |e_perp| (the sine of the angle between an edge normal and the segment's axis) at or
// above which the row across the edge is one-sided: 30 degrees.
inline constexpr double kEdgeAcrossMin = 0.5;

// Phi rows (two per kept pairing), bounded by +-max_force_n; the row across the sweep's
// edge of a point whose vessel the edge cuts is one-sided, in [0, max_force_n].
// vessel_vertex_offset is the global index of the first MRA point. edge_normals: empty,
// or one row per US point (the edge's unit normal into the sweep, or 0 where the edge
// does not cut its vessel). pairing_points_mm: empty (§6.2.4: each US
// point paired with the current MRA segment nearest to it), or the US points mapped
// into the model's rest frame by a rigid vessel fit (#U x 3): each US point is then
// paired with the rest MRA segment nearest to its mapped point, the eq. 24 distances are
// the rigid fit's residuals, and the row pulls that segment point, wherever it is now,
// to the US point. Throws std::invalid_argument when the point counts differ.
VesselFilterReport detect_vessel_contacts(const VesselSkeleton& mra_rest, const Positions& mra_positions_mm,
                                          int vessel_vertex_offset, const Positions& us_points_mm,
                                          const Positions& edge_normals, const Positions& pairing_points_mm,
                                          double threshold_mm, double max_force_n, std::vector<ConstraintRow>& rows);

}  // namespace brainshift
