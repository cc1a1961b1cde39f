// The ultrasound image model of ultrasound_simulation.h (B-mode and power Doppler of the
// deformed brain) rendered on any probe-aligned grid (issue 16, part 4): the 3D
// acquisition is the renderer on its full grid, one 2D frame of a freehand sweep
// (freehand_sweep.h) the renderer on a grid one voxel thick. Both see the same anatomy,
// the same vessels and the same speckle (attached to the rest positions).
//
// A probe-aligned grid (ProbeGrid) has its i axis along the probe's lateral u, j along
// its elevation v, k along its axis w into the brain, cubic voxels of h = voxel_mm, and its
// top plane (k = 0) centred on the probe's top point: voxel (i, j, k) lies at
//   top + (i - (n_i - 1) / 2) h u + (j - (n_j - 1) / 2) h v + k h w          (RAS mm),
// its probe coordinates u_mm = (i - (n_i - 1) / 2) h, v_mm = (j - (n_j - 1) / 2) h. A 2D
// frame (n_j = 1, columns along i, rows along k) is the plane v_mm = 0 of its own pose.
//
// Rendering runs in stages, in this order (the 3D acquisition's random draws follow it):
//  1. image_region: per voxel the rest position (the backward map, extended above the
//     staircase surface per column) and whether it is tissue; per column (i, j) the face,
//     its first tissue voxel along k (none when that is the top voxel); the swept region
//     (ultrasound_simulation.h) in the column's probe coordinates, the depth d counted
//     along k from the face.
//  2. B-mode, its footprint noise drawn from the grid's random stream.
//  3. Doppler: the visible vessel tubes (chosen once per acquisition, UltrasoundScene),
//     the grid's flashes (random), false blobs (picked at random swept tissue voxels of
//     this grid, or fixed 3D objects given), then |Gaussian| noise (random), 0 outside the
//     swept region.
// Two renders of one grid differ only by their random streams (UltrasoundRandom).
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/ground_truth_simulation.h"
#include "preop/phantom/tube_painter.h"
#include "preop/phantom/ultrasound_simulation.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace brainshift {

// One random stream: the engine and the two distributions drawing from it, kept together
// (std::normal_distribution caches every second value, so it belongs to one engine).
struct UltrasoundRandom {
  explicit UltrasoundRandom(std::uint64_t seed) : engine(seed) {}
  double uniform() { return unit(engine); }   // in [0, 1)
  double normal() { return gauss(engine); }   // N(0, 1)

  std::mt19937_64 engine;
  std::uniform_real_distribution<double> unit{0.0, 1.0};
  std::normal_distribution<double> gauss{0.0, 1.0};
};

// A probe pose in RAS: unit axes u (lateral), v (elevation), w (probe axis, into the
// brain), right-handed (v = w x u), and the top point, the centre of a grid's top plane.
struct ProbeFrame {
  Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY(), w = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d top_ras_mm = Eigen::Vector3d::Zero();
};

// The acquisition's probe (ultrasound_simulation.h): w the inward craniotomy normal tilted
// by tilt_deg about an axis t orthogonal to it, t drawn from `random` (three normal draws,
// the stream's first), u = t made orthogonal to w, v = w x u; the top point standoff_mm
// above the deformed craniotomy centre along -w.
ProbeFrame acquisition_probe(const GroundTruth& truth, const UltrasoundOptions& options, UltrasoundRandom& random);

struct ProbeGrid {
  ProbeFrame probe;
  std::array<std::int64_t, 3> size{0, 0, 0};  // voxels along u, v, w
  double voxel_mm = 0;                         // h
  std::array<double, 16> X_ras_ijk() const;    // index to RAS, row-major (the formula above)
};

// The 3D acquisition's grid size: the widened face width, the sweep and the standoff plus
// depth, each with a margin (ultrasound_simulation.cc).
std::array<std::int64_t, 3> acquisition_grid_size(const UltrasoundOptions& options);

// A vessel piece the Doppler shows: a segment (RAS mm, deformed) and how it is painted.
struct DopplerTube {
  std::array<double, 3> a_ras_mm{}, b_ras_mm{};
  TubeStyle style;
};

// A false Doppler blob: a ball of radius_mm at 0.6 doppler_value with the Doppler blur.
struct FalseBlob {
  std::array<double, 3> centre_ras_mm{};
  double radius_mm = 1;
};

// What every grid of one acquisition images. Holds references: anatomy, truth and options
// must outlive it.
struct UltrasoundScene {
  const Anatomy& anatomy;
  const GroundTruth& truth;
  const UltrasoundOptions& options;
  std::uint64_t speckle_seed = 0;     // of the B-mode speckle lattice (rest frame)
  std::vector<DopplerTube> vessels;   // the tree pieces past the dropouts and the wall filter
};

// The scene of an acquisition with nominal probe `probe` (its axis w gives the beam angle
// of the wall filter; the Doppler depth is counted along w below the deformed craniotomy
// centre). tree: the true tree at rest (the forward map deforms it).
UltrasoundScene make_ultrasound_scene(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                      const UltrasoundOptions& options, const ProbeFrame& probe, std::uint64_t seed);

// Stage 1 on one grid; all per-voxel arrays in core/volume.h layout, per-column arrays
// indexed i + n_i j.
struct ImageRegion {
  std::vector<Eigen::Vector3d> rest_ras_mm;  // where each voxel's tissue was before the shift
  std::vector<std::uint8_t> tissue;          // 1: the anatomy labels the rest position
  std::vector<std::int64_t> face_k;          // per column: the face voxel's k, -1 if none
  std::vector<std::uint8_t> swept;           // 1: inside the swept region
  std::int64_t swept_voxels = 0;
  PointList footprint_ras_mm;                // face voxel centres of the columns |u_mm| <= width_mm / 2
};
ImageRegion image_region(const UltrasoundScene& scene, const ProbeGrid& grid);

// Up to `count` false blobs at random swept tissue voxels of the region, radius 1-2 mm
// (at most 10000 draws in all, so a region with little tissue gets fewer).
std::vector<FalseBlob> pick_false_blobs(const ProbeGrid& grid, const ImageRegion& region, int count,
                                        UltrasoundRandom& random);

// The artefacts of one grid (stage 3).
struct UltrasoundArtefacts {
  int flashes = 0;                          // drawn on this grid at random swept tissue voxels
  std::uint64_t flash_speckle_seed = 0;     // flash n's speckle is seeded flash_speckle_seed + n
  int picked_false_blobs = 0;               // pick_false_blobs on this grid, after the flashes
  std::vector<FalseBlob> fixed_false_blobs;  // painted as well (a sweep's blobs, fixed in 3D)
};

struct UltrasoundImage {
  ScalarVolume bmode, doppler;  // on the grid; values in [0, 255], 0 outside the swept region
};

// Stages 2 and 3 on the grid of `region` (image_region(scene, grid)).
UltrasoundImage render_ultrasound(const UltrasoundScene& scene, const ProbeGrid& grid, const ImageRegion& region,
                                  const UltrasoundArtefacts& artefacts, UltrasoundRandom& random);

}  // namespace brainshift
