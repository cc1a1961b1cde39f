// A simulated freehand sweep of tracked 2D ultrasound frames (issue 16, part 4): the probe
// of the 3D acquisition (ultrasound_simulation.h: the same axes u, v, w from the same seed,
// the same top point standoff_mm above the deformed craniotomy centre) moved by hand along
// its elevation v, imaging one plane per video frame. Each frame is rendered on its own from
// the deformed anatomy (ultrasound_rendering.h on a grid of (columns, 1, rows)), not resliced
// from the 3D volumes, and comes with what a tracker reports of its pose.
//
// Frames. Frame f (0 <= f < N) is taken t_f = f / frame_rate_hz after the first (timestamp
// start_time_s + t_f, s) at the nominal elevation v_f = -sweep_mm / 2 + f s, s the step
// sweep_speed_mm_per_s / frame_rate_hz (N: the frames with v_f <= sweep_mm / 2). It is the 3D
// grid's slice at that elevation: columns along u (as many as the 3D grid's i), rows along w
// from the top plane (as many as its k), pixels of voxel_mm.
// Hand tremor moves the true pose off the nominal one: a translation along (u, v, w) and
// rotations about (u, v, w) through the top point (R = R_w R_v R_u), each of the six
//   x(t) = A sum_k c_k sin(2 pi f_k t + phi_k),   k = 1 .. tremor_sinusoids,
// with seeded f_k uniform in [tremor_min_hz, tremor_max_hz], phi_k in [0, 2 pi) and weights
// c_k > 0 summing to 1, so |x| <= A (A = tremor_translation_mm or tremor_rotation_deg).
// Tracking. A frame is rendered at its true pose and reported with a noisy one,
//   ProbeToReference_reported = ProbeToReference_true * delta,
// delta a rigid motion in the probe frame: rotations by N(0, tracking_noise_deg) about the
// probe's x, y, z axes through its origin, then a translation N(0, tracking_noise_mm) along
// each. Each frame loses its pose with probability dropped_tracking_fraction (seeded;
// pose_valid false: PLUS's TransformStatus INVALID, matrix identity). The tracker-to-video
// time offset is not simulated: the timestamps are the frames' own.
//
// Coordinate frames (PLUS's names; matrices 4x4 row-major, mm):
//   Image      pixel (c, r, 0): column c along u, row r along w (depth), row 0 the top plane;
//   Probe      origin at the image's top centre (column (n_c - 1) / 2, row 0), x = u, y = w,
//              z = u x w = -v; ImageToProbe = [h 0 0 -h (n_c - 1) / 2; 0 h 0 0; 0 0 h 0;
//              0 0 0 1] (h = voxel_mm; the constant calibration);
//   Reference  the tracker's reference, not the RAS frame: ReferenceToRas is a seeded rigid
//              motion (rotation 20-40 deg about a random axis, translation 100-300 mm);
//   RAS        = ReferenceToRas * ProbeToReference * ImageToProbe * (c, r, 0, 1).
// Artefacts. Per frame its own footprint and Doppler noise (a stream seeded from the seed and
// the frame number) and, with probability flash_count / N, one flash (about flash_count in
// the sweep); false_blob_count false blobs fixed in 3D at swept tissue pixels of seeded
// frames, seen by every frame they cross. Speckle is attached to the rest positions, so
// neighbouring frames share it.
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/ground_truth_simulation.h"
#include "preop/phantom/ultrasound_rendering.h"
#include "preop/phantom/ultrasound_simulation.h"
#include "reconstruction/plus_sequence.h"
#include "reconstruction/tracked_frame.h"

#include <cstdint>
#include <vector>

namespace brainshift {

struct FreehandSweepOptions {
  double frame_rate_hz = 30;                // video frame rate, in [1, 200]
  double sweep_speed_mm_per_s = 7.5;        // along v, in (0, 200]; 7.5 at 30 Hz: frames 0.25 mm apart
  double start_time_s = 1000;               // tracker clock at the first frame, s, in [0, 1e9]
  double tremor_translation_mm = 0.3;       // A of each translation, in [0, 5]
  double tremor_rotation_deg = 0.5;         // A of each rotation, in [0, 10]
  int tremor_sinusoids = 3;                 // per axis, in [1, 10]
  double tremor_min_hz = 1;                 // in (0, tremor_max_hz]
  double tremor_max_hz = 8;                 // in [tremor_min_hz, 30]
  double tracking_noise_mm = 0.1;           // sd per axis of the reported translation, in [0, 5]
  double tracking_noise_deg = 0.1;          // sd per axis of the reported rotation, in [0, 5]
  double dropped_tracking_fraction = 0.03;  // of the frames without a pose, in [0, 1)
};

// Throws std::invalid_argument naming every option out of range.
void validate_freehand_sweep_options(const FreehandSweepOptions& options);

struct FreehandSweep {
  // N frames each, the same poses, timestamps and validity; pixels rounded from the
  // renderer's values in [0, 255]; image_to_reference_mm = the reported ProbeToReference *
  // ImageToProbe.
  std::vector<TrackedFrame> bmode, doppler;
  std::vector<PlusPose> probe_to_reference;          // reported, per frame (identity, not valid, when dropped)
  std::vector<Matrix4Rows> true_probe_to_reference;  // the pose each frame was rendered at
  std::vector<double> elevation_mm;                  // nominal v_f
  Matrix4Rows image_to_probe = kIdentity4;
  Matrix4Rows reference_to_ras = kIdentity4;
  int dropped_frames = 0;                            // frames without a pose
  int flash_frames = 0;                              // frames with a flash
  std::vector<FalseBlob> false_blobs;                // RAS
};

// tree: the true vascular tree at rest. Throws std::invalid_argument on options out of range
// (either struct, or more than 20000 frames), std::runtime_error when no frame sees brain.
FreehandSweep simulate_freehand_sweep(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                      const UltrasoundOptions& ultrasound, const FreehandSweepOptions& options,
                                      std::uint64_t seed);

}  // namespace brainshift
