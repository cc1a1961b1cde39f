// FakePipeline: the test double behind server/pipeline.h, so the daemon is tested without
// meshing or solving. Deterministic: same inputs and parameters, same bytes out.
//
// build_model writes a small bundle: a text header ("FAKEBUNDLE 1", case id, the MRI grid
// size and X_ras_ijk, the sum of the label voxels) followed by the MRI voxels as float32;
// it reports stages "mesh" and "compliance" and writes the file in two halves with the
// build gate between them (a test can stop or kill a build while a partial temporary file
// exists).
// register_acquisition reads the bundle back and returns, on the MRI grid, the constant
// displacement u = s * (c_doppler - c_bmode) + u_previous, where c is the RAS centre of a
// volume's grid, s = constraints.outlier_threshold_mm / 1.5 (so an intraop parameter change
// shows in the result) and u_previous the previous result's u (0 unless continuing); the
// warped MRI is the MRI plus u_x; the surface, vessels and tumor are small meshes moved by u.
// Stages "extract_vessels", "solve", "warp", with the register gate inside "solve", led by
// "load_model" when the bundle (path and modification time) was not prepared (prepare())
// or registered before: the cache of a real pipeline, without the cost.
//
// Gates let a test hold a job in a known stage without sleeping: close() makes the next
// jobs wait at the gate (polling their CancelToken every 2 ms, so cancel and timeouts
// still work), open() lets them through, wait_entered() waits until a job is waiting.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "server/pipeline.h"

namespace brainshift::server::testing {

class Gate {
 public:
  void close();
  void open();
  // Blocks while closed; throws JobStopped when the token stops the job.
  void pass(const CancelToken& cancel);
  // True once some job waits at the closed gate (or has passed it since close()).
  bool wait_entered(std::chrono::milliseconds timeout);

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool closed_ = false;
  int entered_ = 0;
};

class FakePipeline : public Pipeline {
 public:
  std::string name() const override { return "fake pipeline (tests/server)"; }
  void build_model(const std::string& case_id, const PreopInputs& inputs, const Parameters& parameters,
                   const std::filesystem::path& bundle_path, const ProgressCallback& progress,
                   const CancelToken& cancel) override;
  void prepare(const std::filesystem::path& bundle_path, const CancelToken& cancel) override;
  RegistrationOutputs register_acquisition(const std::filesystem::path& bundle_path, const Acquisition& acquisition,
                                           const Parameters& parameters, const RegistrationOutputs* previous,
                                           const ProgressCallback& progress, const CancelToken& cancel) override;

  Gate build_gate;
  Gate register_gate;
  std::atomic<int> builds_started{0};
  std::atomic<int> registrations_started{0};
  std::atomic<int> registrations_continued{0};  // calls with a previous result
  std::atomic<int> prepares{0};
  // A pipeline that ignores the CancelToken for this long inside "solve" (ms; 0 = none):
  // models a solver that checks only between stages.
  std::atomic<int> uninterruptible_solve_ms{0};
  // Bytes of padding added to the provenance JSON (to exceed the 65535-byte STRING limit).
  std::atomic<int> provenance_padding_bytes{0};
  // The warnings every registration reports (set before the acquisition is sent: the job
  // queue orders the write before the worker's read).
  std::vector<std::string> warnings;

 private:
  // Marks the bundle loaded; true if it already was (same path and modification time).
  bool mark_loaded(const std::filesystem::path& bundle_path);
  std::mutex loaded_mutex_;
  std::map<std::string, std::filesystem::file_time_type> loaded_;
};

// The displacement FakePipeline returns for an acquisition, without continuing (tests
// compare it with what came over the wire).
std::array<float, 3> expected_displacement(const Acquisition& acquisition, const Parameters& parameters);

}  // namespace brainshift::server::testing
