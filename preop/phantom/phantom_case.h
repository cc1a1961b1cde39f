// One phantom case, generated in memory and written as a case folder (issue 4; paper
// §7.2; DESIGN.md §6): anatomy and labels, tumor, vascular tree, MRA, ground-truth brain
// shift, true forward displacement field on the MRI grid, landmarks before and after,
// rigid floor, and one simulated US acquisition (Doppler + B-mode, oblique grid); with
// sweep 2d also a freehand sweep of tracked 2D frames of the same probe (freehand_sweep.h).
//
// Every random choice derives from the one seed (seeding.h), so the same kind, seed and
// site give the same files bit for bit on the same machine.
//
// Folder layout and manifest (case.json, read by preop/case_manifest.h): every file with
// its role, frame ("RAS": volumes carry X_ras_ijk in RAS, LPS on disk per image_io.h;
// points are RAS) and units ("mm"; intensities have "a.u."):
//   mri_t1.nii.gz (mri), labels.nii.gz (labels: brain 1, tumor 2, falx 3, tentorium 4,
//   cerebellum 5, brainstem 6), mra.nii.gz (mra), us_doppler.nii.gz (doppler),
//   us_bmode.nii.gz (bmode), true_displacement.nii.gz (true_displacement: forward field u
//   on the MRI grid, mm; LPS components on disk like every ITK displacement field, stated
//   in its manifest entry as "component_frame": "LPS"),
//   landmarks.json (landmarks), vessel_tree.json (vessel_tree), craniotomy.json
//   (craniotomy);
// and the numeric keys initial_vessel_mm, initial_tumor_mm, best_rigid_vessel_mm,
// best_rigid_tumor_mm (landmarks.h), joint_rigid_tumor_mm, max_shift_mm (largest node
// displacement of the ground truth), seed, the counts of landmarks, and the ground
// truth's mesh spacing, drain depth and craniotomy radius (mm), nodes and US voxel size.
// craniotomy.json also holds the probe axis and the true footprint (transducer-face
// points, after the shift).
// With sweep 2d, also us_sweep_bmode.igs.mha (sweep_bmode) and us_sweep_doppler.igs.mha
// (sweep_doppler): PLUS sequences (zlib-compressed MetaImage, plus_sequence.h) of 8-bit
// frames with the reported per-frame ProbeToReference transform; their manifest entries
// have frame "Reference" (the tracker's) and "transform": "ProbeToReference". The key
// "sweep" holds what maps them to RAS, RAS = reference_to_ras * ProbeToReference *
// image_to_probe * (c, r, 0, 1) (16 numbers each, row-major, mm), and the sweep's
// settings: frames, dropped frames, frame rate, spacing, speed, tremor, tracking noise.
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/analytic_truth.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/freehand_sweep.h"
#include "preop/phantom/ground_truth_simulation.h"
#include "preop/phantom/landmarks.h"
#include "preop/phantom/mra_rendering.h"
#include "preop/phantom/tumor.h"
#include "preop/phantom/ultrasound_simulation.h"
#include "preop/phantom/vascular_tree.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace brainshift {

enum class PhantomKind { kColin27, kEllipsoid };

// Whether the case also holds a 2D freehand sweep (freehand_sweep.h): "none" | "2d";
// throws std::invalid_argument naming the text.
enum class SweepKind { kNone, k2d };
SweepKind parse_sweep_kind(const std::string& text);
std::string to_string(SweepKind kind);

// The ground-truth family: "fe" (ground_truth_simulation.h: buoyancy loss on a linear FE
// model with its own mesh, materials and boundary conditions) or "analytic"
// (analytic_truth.h: closed-form sag and rotation). Throws std::invalid_argument naming
// the text.
enum class TruthFamily { kFe, kAnalytic };
TruthFamily parse_truth_family(const std::string& text);
std::string to_string(TruthFamily family);

// "colin27" | "ellipsoid"; throws std::invalid_argument naming the text.
PhantomKind parse_phantom_kind(const std::string& text);
std::string to_string(PhantomKind kind);

struct PhantomCaseOptions {
  PhantomKind kind = PhantomKind::kEllipsoid;
  std::uint64_t seed = 1;
  TumorSite site = TumorSite::kFrontal;
  std::string colin27_t1_path;   // empty: the Debian mricron-data template
  std::string colin27_aal_path;  // empty: the AAL atlas beside it
  TumorOptions tumor;
  VascularTreeOptions tree;
  // Ground truth. Three settings have per-kind defaults, used when <= 0 (measured, see
  // phantom_case.cc): mesh spacing, drain depth and craniotomy radius.
  GroundTruthOptions ground_truth;
  TruthFamily truth = TruthFamily::kFe;
  AnalyticTruthOptions analytic;
  // > 0: the shift amplitude, mm: the FE truth scaled to this largest node displacement,
  // or the analytic sag A. 0: the family's default (the FE load as it is; A = 10 mm).
  double amplitude_mm = 0;
  double mesh_spacing_mm = 0;
  double drain_depth_mm = 0;
  double craniotomy_radius_mm = 0;
  LandmarkOptions landmarks;
  MraOptions mra;
  UltrasoundOptions ultrasound;
  SweepKind sweep = SweepKind::kNone;  // none: no sweep files, every other output the same
  FreehandSweepOptions freehand;       // used with sweep 2d
};

struct PhantomCase {
  std::string case_id;  // "<kind>-s<seed>", plus "-<site>" when not frontal, "-left", "-analytic"
                        // for that family and "-a<mm>" for a set amplitude
  PhantomCaseOptions options;
  Anatomy anatomy;      // with the tumor inserted
  Tumor tumor;
  SkeletonGraph tree;   // rest positions
  std::unique_ptr<GroundTruth> truth;
  Landmarks before, after;
  RigidFloor floor;
  ScalarVolume mra;
  VectorVolume true_displacement;
  UltrasoundAcquisition ultrasound;
  std::optional<FreehandSweep> sweep;  // with sweep 2d
  double sweep_seconds = 0;            // wall-clock time of simulate_freehand_sweep, s
};

// Throws what the steps throw (bad options, unreadable template, no brain under the probe).
PhantomCase generate_phantom_case(const PhantomCaseOptions& options);

// Writes the folder (created if missing) and its case.json; returns the manifest path.
// Throws std::runtime_error naming the file that cannot be written.
std::string write_phantom_case(const PhantomCase& phantom, const std::string& folder);

}  // namespace brainshift
