// Preop model building (§5.1), stage by stage, from the MRI, the label volume and the MRA
// to a model bundle (preop/model_bundle.h):
//   1. check        MRI and labels share one grid (size and index-to-RAS); the MRA may
//                   have its own grid (it is read through its own index-to-RAS)
//   2. domain       the tumor hemisphere (preop/model_domain.h)
//   3. mesh         CGAL Mesh_3, finer in the tumor (preop/label_mesher.h), materials
//   4. surface      boundary of the mesh, decimated: collision and dura mesh
//   5. conditions   Omega / Psi / fixed (preop/boundary_conditions.h)
//   6. vessels      MRA masked to the model (grown by 3 mm), crop around the tumor, MIP x3
//                   threshold, back-projection, skeleton (§5.1.4-5.1.5); points outside
//                   the model dropped
//   7. compliance   K0 factorization and C = J K0^-1 J^T (core/registration_engine.h)
// Each stage reports its time and a one-line summary through `progress` as it ends.
// Positions in patient RAS mm; times in s.
#pragma once

#include "core/mesh_quality.h"
#include "preop/mesh_gate.h"
#include "core/parameters.h"
#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "preop/model_bundle.h"

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace brainshift {

class RegistrationEngine;

struct PreopImages {
  ScalarVolume mri;
  LabelVolume labels;
  ScalarVolume mra;                 // empty (size 0) when given_vessels replaces the extraction
  SkeletonGraph given_vessels;      // ready MRA centrelines (RAS mm), used when mra is empty
};

struct BuildStage {
  std::string name;
  double seconds = 0;
  std::string summary;
};

struct BuildReport {
  std::vector<BuildStage> stages;
  MeshQuality mesh_quality;
  int removed_tets = 0;  // tets outside the largest face-connected component
  MeshGateReport mesh_gate;  // after its repair (preop/mesh_gate.h)
  std::int64_t mesh_seed = 0;  // the CGAL seed of the mesh kept: model.mesh_seed, or a later one
  int mesh_attempts = 0;       // meshings made: the next seeds are tried while the gate fails
  int mra_points_outside_mesh = 0;  // MRA skeleton points dropped: outside the FE mesh
  double total_seconds = 0;
};

// build_model's stages in order; BuildProgress is called as each one ends.
inline constexpr std::array<const char*, 7> kBuildStageNames = {"check",      "domain",  "mesh",      "surface",
                                                                "conditions", "vessels", "compliance"};

using BuildProgress = std::function<void(const BuildStage&)>;

// Throws std::invalid_argument naming the problem in the inputs (mismatched geometry,
// missing labels, empty hemisphere, no vessel found) and std::runtime_error when a stage
// fails (meshing, factorization). `cancelled`, when given, is polled between stages;
// a cancelled build throws std::runtime_error("model build cancelled").
// `engine`, when given, receives the engine the compliance stage factorized: the one that
// RegistrationEngine(bundle.model, bundle.compliance) would make from the returned bundle
// (or from the file it is saved to), ready to register without a load.
ModelBundle build_model(const PreopImages& images, const Parameters& parameters, const std::string& case_id,
                        BuildReport* report = nullptr, const BuildProgress& progress = {},
                        const std::function<bool()>& cancelled = {},
                        std::shared_ptr<const RegistrationEngine>* engine = nullptr);

}  // namespace brainshift
