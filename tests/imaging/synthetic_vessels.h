// Test scenes for the vessel and footprint extraction: a known tree of tubes (capsules
// around straight centreline segments, radius linear along each segment) rendered into a
// voxel grid, as a binary mask or as an intensity volume with partial volume and seeded
// noise. Everything in patient RAS mm. Shared by the unit tests and the benchmark.
#pragma once

#include "core/volume.h"

#include <array>
#include <cstdint>
#include <vector>

namespace brainshift::testing {

struct TubeSegment {
  std::array<double, 3> a_ras_mm, b_ras_mm;
  double radius_a_mm, radius_b_mm;
};

struct TubeTree {
  std::vector<TubeSegment> segments;
  std::vector<std::array<double, 3>> junctions_ras_mm;  // true bifurcations
  std::vector<std::array<double, 3>> ends_ras_mm;       // true free ends
};

// Five segments, two bifurcations, four ends, radii 1.2-2 mm, inside a 40 mm cube centred
// on centre_ras_mm; `scale` multiplies the positions (not the radii).
TubeTree reference_tree(const std::array<double, 3>& centre_ras_mm = {0, 0, 0}, double scale = 1.0);

// Index-to-RAS matrix: rotation by angle_deg about a unit axis, times diag(spacing), with
// the grid centred on centre_ras_mm for the given size.
std::array<double, 16> grid_matrix(const std::array<std::int64_t, 3>& size, const std::array<double, 3>& spacing_mm,
                                   const std::array<double, 3>& centre_ras_mm, const std::array<double, 3>& axis,
                                   double angle_deg);

// Distance (mm) from p to the nearest centreline segment, and signed distance to the tube
// surface (negative inside).
double centreline_distance_mm(const TubeTree& tree, const std::array<double, 3>& p_ras_mm);
double tube_signed_distance_mm(const TubeTree& tree, const std::array<double, 3>& p_ras_mm);
// Distance (mm) from q to the nearest of `points` (infinity when there is none).
double nearest_mm(const std::vector<std::array<double, 3>>& points, const std::array<double, 3>& q);

// Mask: voxel centres inside a tube.
Volume<std::uint8_t> render_mask(const TubeTree& tree, const std::array<std::int64_t, 3>& size,
                                 const std::array<double, 16>& X_ras_ijk);

// Intensity: background + (vessel - background) * partial-volume fraction
// clamp(0.5 - signed distance / min spacing, 0, 1), plus Gaussian noise of sd noise_sd
// (std::mt19937 seeded with `seed`), clamped at 0.
ScalarVolume render_intensity(const TubeTree& tree, const std::array<std::int64_t, 3>& size,
                              const std::array<double, 16>& X_ras_ijk, float background, float vessel, float noise_sd,
                              unsigned seed);

// MRA: air 5, a head (ball) 100, vessels of `tree` and `other` 320, a round blob 400,
// Gaussian noise sd 10 (seeded), partial volume over one voxel; clamped at 0.
struct MraScene {
  std::array<double, 3> head_centre_ras_mm;
  double head_radius_mm;
  std::array<double, 3> blob_centre_ras_mm;
  double blob_radius_mm;
};
ScalarVolume render_mra(const TubeTree& tree, const TubeTree& other, const MraScene& scene,
                        const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk, unsigned seed);

// Doppler: swept region a cone of half-angle 40 deg and depth 50 mm pointing from probe_ras
// towards -S. Inside: flow 220 on the vessels (partial volume, noise sd 15) and, on a
// fraction noise_fraction of the other voxels, noise uniform in [1, 40]; elsewhere 0.
ScalarVolume render_doppler(const TubeTree& tree, const std::array<std::int64_t, 3>& size,
                            const std::array<double, 16>& X_ras_ijk, const std::array<double, 3>& probe_ras, unsigned seed,
                            float noise_fraction = 0.05f);

// A linear probe's sweep: orthonormal frame, u and v along the face, w the beam direction.
struct ProbeFrame {
  std::array<double, 3> origin_ras, u, v, w;
  std::array<double, 3> local(const std::array<double, 3>& p_ras) const;  // (u, v, w) coordinates, mm
};
// Face centre at origin_ras, beam mostly towards -S, tilted by about 17 deg.
ProbeFrame tilted_probe(const std::array<double, 3>& origin_ras);
// B-mode: region |u| <= half_u, |v| <= half_v, 0 <= w <= depth (mm), 0 elsewhere; speckle
// 1 + Rayleigh(scale 40 exp(-w / 30)); near-field band w < 1.5 mm: 200 + Rayleigh(20);
// a far-face reflector |u|, |v| <= 4, w > depth - 1.5: 300.
ScalarVolume render_bmode(const ProbeFrame& probe, double half_u_mm, double half_v_mm, double depth_mm,
                          const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk, unsigned seed);

}  // namespace brainshift::testing
