// Pipeline: the seam between the daemon and the computational pipeline (DESIGN.md §2).
//
// The daemon owns sockets, sessions, the case store and the job lanes; it calls a Pipeline
// on its worker threads for the two computations of the product:
//   build_model          preop (minutes to hours): MRI + labels + MRA (or ready meshes and
//                        skeletons) -> a model bundle file (tet mesh, boundary conditions,
//                        MRA skeleton, precomputed compliance, Morin et al. 2017 §5.1, §4.4.3);
//   register_acquisition intraop (seconds): one tracked US acquisition (Doppler + B-mode,
//                        §5.2) + the bundle -> the constraint-based solve (§4.4) and its
//                        outputs (§6.3): the warped MRI on the MRI grid, the displacement
//                        field on a grid of intraop.field_spacing_mm over the MRI box.
// Everything here is plain data (core/volume.h, core/skeleton_graph.h, protocol/poly_mesh.h):
// no ITK, no Eigen. Frames and units: patient RAS millimetres; the forward displacement
// u(x) carries a preop point x to x + u(x) in the intraop brain (RAS components, mm).
//
// Threading: the daemon calls build_model on its build lane and register_acquisition on its
// registration lane, so one call of each may run at the same time (for different cases or
// the same case); an implementation must allow that. Cancellation is cooperative: check
// `cancel.stop_requested()` (or call `cancel.throw_if_stopped()`) between stages; a job's
// timeout reaches the pipeline the same way. Errors: std::invalid_argument for bad inputs
// (reported to the console as invalid input), NotConverged when the solver gives up,
// JobStopped when stopped, anything else is reported as an internal error.
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/parameters.h"
#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "protocol/poly_mesh.h"

namespace brainshift::server {

// Preoperative inputs of one case, as uploaded (IMAGE MRI, LABELS, MRA; POLYDATA BRAIN_MESH,
// TUMOR_MESH, MRA_VESSELS). `labels` is on the MRI grid (same size and X_ras_ijk, checked by
// the daemon). Either `mra` or `mra_vessels` is present (an empty mra has size 0, 0, 0);
// a ready mesh, when given, replaces the one the pipeline would derive from the labels.
struct PreopInputs {
  ScalarVolume mri;
  LabelVolume labels;
  ScalarVolume mra;
  std::optional<protocol::PolyMesh> brain_mesh;   // triangles, RAS mm
  std::optional<protocol::PolyMesh> tumor_mesh;   // triangles, RAS mm
  std::optional<SkeletonGraph> mra_vessels;       // centrelines, RAS mm
};

// One tracked US acquisition (§5.2): both volumes with their index-to-RAS matrices already
// composed with the probe pose when the pose came as a TRANSFORM.
struct Acquisition {
  ScalarVolume doppler;
  ScalarVolume bmode;
  std::int64_t timestamp_ns = 0;  // the later IMAGE header time stamp, ns since the epoch
};

// What one registration sends back to the console (§6.3).
struct RegistrationOutputs {
  VectorVolume forward_displacement_ras_mm;  // u(x) in RAS mm, on the field grid (intraop_outputs.h)
  ScalarVolume warped_mri;                   // the MRI resampled through the backward map
  protocol::PolyMesh surface;                // deformed brain surface, RAS mm
  protocol::PolyMesh vessels;                // deformed MRA vessel centrelines, RAS mm
  protocol::PolyMesh tumor;                  // deformed tumor surface, RAS mm
  // The solve's status word ("converged"; a pipeline never returns an unconverged result,
  // it throws NotConverged): sent with the results (server/README.md, "Result facts").
  std::string solve_status;
  // The registration's warnings, one sentence each (a footprint outside the brain surface:
  // a likely localization error; too few vessel points; ...): sent with the results, joined
  // by "; " (server/README.md, "Result facts").
  std::vector<std::string> warnings;
  // Inputs, parameters, solver report, versions, as JSON; a top-level "summary" string (e.g.
  // "vessel error 4.1 -> 1.2 mm, 71% corrected") is printed by `brainshift replay`. Keep it
  // deterministic (no wall-clock times) so that replays reproduce it byte for byte, and
  // under 65535 bytes (one STRING; a longer one is replaced by its summary).
  std::string provenance_json;
};

// A progress report: stage name (e.g. "extract_vessels"), fraction of the job done in
// [0, 1], and a free message. The daemon times stages from these calls: a stage lasts from
// its first report to the first report of the next stage (or the job's end).
using ProgressCallback =
    std::function<void(std::string_view stage, double fraction, std::string_view message)>;

// Thrown by CancelToken::throw_if_stopped.
class JobStopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown by a pipeline whose solver did not converge (the job fails with that reason).
class NotConverged : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Cooperative stop request for one job: set by a Cancel command, by a newer acquisition of
// the same case (latest-wins), by the daemon's shutdown, or by the job's deadline.
class CancelToken {
 public:
  using Clock = std::chrono::steady_clock;
  explicit CancelToken(Clock::time_point deadline = Clock::time_point::max()) : deadline_(deadline) {}

  bool stop_requested() const { return cancelled_.load() || Clock::now() >= deadline_; }
  bool deadline_passed() const { return Clock::now() >= deadline_; }
  void throw_if_stopped() const;
  void request_stop() { cancelled_.store(true); }
  void set_deadline(Clock::time_point deadline) { deadline_ = deadline; }

 private:
  std::atomic<bool> cancelled_{false};
  Clock::time_point deadline_;
};

class Pipeline {
 public:
  virtual ~Pipeline() = default;

  // One line naming the implementation and its version (goes into the daemon's status).
  virtual std::string name() const = 0;

  // Builds the model of `case_id` and writes the bundle to `bundle_path`, a temporary file
  // in the case's directory: the store fsyncs it and renames it over the case's model only
  // after this returns, so a failure or crash never damages the previous model. Throws on
  // failure (see the header comment); a partial file is removed by the daemon.
  virtual void build_model(const std::string& case_id, const PreopInputs& inputs,
                           const Parameters& parameters, const std::filesystem::path& bundle_path,
                           const ProgressCallback& progress, const CancelToken& cancel) = 0;

  // Makes the model of the bundle at `bundle_path` ready for registration (loaded, its
  // stiffness factorized), so that the next register_acquisition of it pays no load. The
  // daemon calls it on its registration lane when a build ends, when a case with a model is
  // selected, and at start for the last active case (server/README.md, "Jobs"). An
  // implementation without a cache does nothing.
  virtual void prepare(const std::filesystem::path& bundle_path, const CancelToken& cancel) {
    (void)bundle_path;
    (void)cancel;
  }

  // Registers one acquisition against the bundle at `bundle_path` (read-only). `previous`
  // is the last result of the case when the console asked to continue from it, else null
  // (start from the preop model). Every acquisition of a case comes with the same path, and
  // a bundle file is never modified in place (a rebuild renames a new file over it, never
  // while a registration holds the case's model), so an implementation may keep the loaded
  // model (compliance and all) cached, keyed by path and the file's inode and mtime.
  virtual RegistrationOutputs register_acquisition(const std::filesystem::path& bundle_path,
                                                   const Acquisition& acquisition,
                                                   const Parameters& parameters,
                                                   const RegistrationOutputs* previous,
                                                   const ProgressCallback& progress,
                                                   const CancelToken& cancel) = 0;
};

// How a command (serve, replay --offline) gets its Pipeline: the daemon's default parameters
// are passed in (the lead's real pipeline plugs in here, at cli/main.cc).
using PipelineFactory = std::function<std::unique_ptr<Pipeline>(const Parameters& defaults)>;

// Whether changing parameter `key` ("section.name") invalidates a built model. Sections
// `labels` (which label is which structure), `model` (meshing, boundary conditions, MRA
// extraction) and `material` (stiffness, Poisson ratio: the compliance is precomputed from
// them, §4.4.3) need a rebuild; every other key (constraints: d_t, f_max, decimation steps;
// solver iterations and tolerances) is intraop-safe and can change during surgery without
// new precomputation.
bool needs_model_rebuild(std::string_view key);

}  // namespace brainshift::server
