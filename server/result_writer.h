// ResultWriter: where `brainshift replay` puts what one job sent back.
//
// A ReplayJob is one job the daemon announced on the replay's connection (STATUS "JOB"
// Queued ... terminal) with the result messages that preceded its terminal STATUS
// (DISPLACEMENT, WARPED_MRI, SURFACE, VESSELS, TUMOR, PROVENANCE for a registration).
// RawMessageWriter, the writer used today, stores each result message exactly as received
// under <out>/job_<NNN>_<kind>_<case>/<DEVICE>.igtl plus job.json (state, stage timings,
// one line per output); results carry the acquisition's time stamp, so the same session
// gives byte-identical files online and offline. A writer of NIfTI/VTK files (through ITK
// and VTK, outside server/) can replace it behind this interface.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "protocol/frame.h"

namespace brainshift::server {

struct ReplayJob {
  int ordinal = 0;                 // 1, 2, ... in the order the jobs were announced
  std::uint64_t daemon_job_id = 0;
  std::string kind;                // "build" or "register"
  std::string case_id;
  std::string state;               // Done, Failed, Cancelled, TimedOut
  std::string final_status_json;   // the terminal STATUS message (stage timings)
  double latency_s = 0;            // from the triggering message sent to the terminal STATUS
  std::string provenance_summary;  // the PROVENANCE JSON's top-level "summary" string, if any
  std::vector<protocol::Frame> results;
};

class ResultWriter {
 public:
  virtual ~ResultWriter() = default;
  virtual void write_job(const ReplayJob& job) = 0;
};

class RawMessageWriter : public ResultWriter {
 public:
  explicit RawMessageWriter(std::filesystem::path out_dir);
  void write_job(const ReplayJob& job) override;
  static std::string job_dir_name(const ReplayJob& job);

 private:
  std::filesystem::path out_dir_;
};

}  // namespace brainshift::server
