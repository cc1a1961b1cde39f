// Service: the daemon's behaviour, independent of how peers are connected.
//
// It owns the case store, the job lanes (job_queue.h), the per-case intraop state (pending
// US halves, last acquisition, last result, continue mode, parameters), the daemon-wide
// tables of latest poses (TRANSFORM by device name) and device-role aliases, and the
// optional session recording. A transport opens a session with an Outbox, hands it every
// received Frame through handle() in arrival order, and closes it; handle() decodes, answers
// and queues jobs without ever waiting on a computation (the only blocking work on the
// caller's thread is storing an uploaded preop message). Network sessions (connection.h)
// and the in-process transport of offline replay (local_transport.h) both drive this same
// code. The wire interface (device names, commands, replies, pairing and job policies) is
// documented in server/README.md, the one place that lists it. Thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "core/parameters.h"
#include "protocol/command_codec.h"
#include "protocol/frame.h"
#include "protocol/pose.h"
#include "protocol/recording_writer.h"
#include "protocol/status_codec.h"
#include "server/case_store.h"
#include "server/frame_stream.h"
#include "server/job_queue.h"
#include "server/outbox.h"
#include "server/pipeline.h"

namespace brainshift::server {

struct ServiceOptions {
  std::filesystem::path store_dir = "brainshift-store";
  std::optional<std::filesystem::path> record_path;  // records every received message
  std::chrono::milliseconds build_timeout{3600 * 1000};
  std::chrono::milliseconds register_timeout{120 * 1000};
  std::uint64_t max_voxels = 1ull << 28;  // per IMAGE
};

using SessionId = std::uint64_t;

class Service {
 public:
  // Opens the store (scanning it: cases survive restarts) and starts the job lanes.
  Service(ServiceOptions options, Pipeline& pipeline, Parameters defaults);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  SessionId open_session(std::shared_ptr<Outbox> outbox, const std::string& peer);
  void close_session(SessionId id);
  // One received message, in arrival order per session. Never throws for bad input: every
  // problem is answered (STATUS or a FAIL reply) and logged.
  void handle(SessionId id, const protocol::Frame& frame);
  // A framing error on a session (malformed header, CRC, size limit, stall, cut-off body):
  // answered with a STATUS error; the transport then closes the connection.
  void report_framing_error(SessionId id, protocol::ErrorKind kind, const std::string& what);

  // Cancels every job (they end as Cancelled, code 19), waits for the lanes, closes the
  // recording. handle() refuses new jobs afterwards. Idempotent.
  void shutdown();

  std::string status_json() const;
  std::size_t session_count() const;
  bool wait_idle(std::chrono::milliseconds timeout) const { return jobs_->wait_idle(timeout); }
  CaseStore& store() { return store_; }

 private:
  struct PendingImage {
    ScalarVolume volume;
    std::uint64_t stamp = 0;  // the IMAGE header's time stamp (32.32 fixed point)
  };
  // An acquisition and the time stamp its results carry (the later of the two IMAGEs', or
  // a streamed acquisition's last frame's).
  struct StampedAcquisition {
    std::shared_ptr<const Acquisition> acquisition;
    std::uint64_t stamp = 0;
    std::string reconstruction_json;  // reconstructed from tracked 2D frames: the report, JSON; else ""
  };
  // A command's answer, and what to do once the answer is posted (start the job it
  // announces, so its STATUS stream follows the reply).
  struct CommandOutcome {
    protocol::CommandReply reply;
    std::function<void()> then = nullptr;
  };
  struct CaseState {
    Parameters parameters;
    std::optional<PendingImage> doppler;
    std::optional<PendingImage> bmode;
    StampedAcquisition last_acquisition;
    std::shared_ptr<const RegistrationOutputs> last_result;
    bool continue_from_last = false;
    std::shared_ptr<FrameStream> stream;  // the open acquisition of tracked 2D frames, if any
    std::uint64_t stream_stamp = 0;       // the latest frame time stamp of the open acquisition
    std::uint64_t frames_ignored = 0;     // frames received outside an acquisition
    bool told_ignored = false;            // the first of them was answered (once per acquisition cycle)
    bool told_limit = false;              // the first frame over a limit was answered
  };
  struct SessionState {
    std::shared_ptr<Outbox> outbox;
    std::string peer;
    protocol::HeaderVersion version = protocol::HeaderVersion::kV1;
    std::optional<std::string> selected_case;
    std::set<std::string> subscriptions;  // cases whose results it asked for (Subscribe)
    bool sent_data = false;               // it sent an IMAGE, POLYDATA or TRANSFORM
  };
  struct DeviceRole {
    std::string role;         // MRI, LABELS, MRA, US_DOPPLER, US_BMODE, ...
    std::string pose_device;  // TRANSFORM device the IMAGE matrix is relative to, or ""
  };
  struct LatestPose {
    protocol::Pose pose;
    double t_s = 0;  // its time stamp (arrival time when unstamped), s
  };

  void dispatch(SessionId id, const protocol::Frame& frame);
  void on_image(SessionId id, const protocol::Frame& frame);
  void on_polydata(SessionId id, const protocol::Frame& frame);
  void on_transform(const protocol::Frame& frame);
  void on_command(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome run_command(SessionId id, const protocol::CommandRequest& request);
  // One command: its name on the wire, its attributes and effect, its handler.
  struct CommandSpec {
    const char* name;
    const char* usage;
    CommandOutcome (Service::*run)(SessionId id, const protocol::CommandRequest& request);
  };
  static const std::vector<CommandSpec>& commands();
  CommandOutcome command_help(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_list_cases(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_select_case(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_build_model(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_start_registration(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_cancel(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_continue_or_reset(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_subscription(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_get_status(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_get_parameters(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_set_parameters(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_set_device_role(SessionId id, const protocol::CommandRequest& request);
  void on_us_image(SessionId id, const std::string& case_id, const std::string& role,
                   const protocol::Frame& frame, ScalarVolume volume);

  // Tracked 2D frames (service_stream.cc; server/README.md, "Tracked 2D frames").
  void on_us_frame(SessionId id, const std::string& case_id, const DeviceRole& role, const protocol::Frame& frame,
                   const protocol::ImageVolume& image);
  CommandOutcome command_start_acquisition(SessionId id, const protocol::CommandRequest& request);
  CommandOutcome command_stop_acquisition(SessionId id, const protocol::CommandRequest& request);
  // The reconstruction of a finished stream, then its registration, as one job.
  void stream_work(const std::string& case_id, const std::shared_ptr<FrameStream>& stream, std::uint64_t stamp,
                   const std::optional<protocol::Pose>& reference_to_ras, const Parameters& parameters,
                   const ProgressCallback& progress, const CancelToken& cancel);
  void send_reconstruction(const std::string& case_id, const Acquisition& acquisition, std::uint64_t stamp,
                           std::uint64_t result_set);
  // The patient registration: the TRANSFORM ReferenceToRas (or the device given that role), if received.
  std::optional<protocol::Pose> reference_to_ras_locked() const;

  // Submit a job under an id from jobs_->reserve_id() (0: a new one).
  std::uint64_t submit_build(SessionId id, const std::string& case_id, std::uint64_t job_id = 0);
  // Queues a silent job (no STATUS to sessions) that makes the case's model ready for its
  // first registration (Pipeline::prepare); nothing if the case has no model.
  void submit_prepare(const std::string& case_id);
  std::uint64_t submit_registration(SessionId id, const std::string& case_id, StampedAcquisition acquisition,
                                    std::uint64_t job_id = 0);
  // Any job of the register lane (a registration, a streamed acquisition's reconstruction
  // and registration), with its timeout.
  std::uint64_t submit_register_job(SessionId id, const std::string& case_id, std::uint64_t job_id,
                                    std::function<void(const ProgressCallback&, const CancelToken&)> work);
  void build_work(const std::string& case_id, const Parameters& parameters, const ProgressCallback& progress,
                  const CancelToken& cancel);
  // result_set: the number the results go under (0: a new one; a streamed acquisition's
  // reconstructed volumes and its results share one, so neither gives way to the other).
  void register_work(const std::string& case_id, const StampedAcquisition& acquisition,
                     const Parameters& parameters, const ProgressCallback& progress, const CancelToken& cancel,
                     std::uint64_t result_set = 0);
  void on_job_event(const JobEvent& event);
  void send_results(const std::string& case_id, std::shared_ptr<const RegistrationOutputs> outputs,
                    std::uint64_t stamp, std::uint64_t result_set);
  // Posts one result set (its messages carry its number) to the sessions that receive the
  // case's results: `encode` makes its messages once per header version (the CRC64 of a
  // large body is the costly part), and the sessions of one version share them.
  void post_result_set(const std::string& case_id,
                       const std::function<std::vector<OutgoingMessage>(protocol::HeaderVersion)>& encode);
  std::uint64_t new_result_set();

  // Effective case of a session: its selected case, else the daemon's active case.
  std::optional<std::string> case_of_locked(SessionId id) const;
  std::string require_case(SessionId id, const protocol::XmlElement& command);
  CaseState& case_state_locked(const std::string& case_id);
  // Makes `case_id` the session's case and the daemon's active case; returns true if the
  // active case changed (the caller then stores it and prepares its model).
  bool select_locked(SessionId id, const std::string& case_id);
  void on_active_case_changed(const std::string& case_id);
  // The sessions that receive a case's results (server/README.md, "Who receives results"):
  // those that selected or subscribed to it, and pure listeners (never sent data, selected
  // nothing) while it is the active case. Job STATUS goes to these and to the job's origin.
  bool receives_results_locked(const SessionState& session, const std::string& case_id) const;
  struct Target {
    std::shared_ptr<Outbox> outbox;
    protocol::HeaderVersion version;
    bool origin;  // the session that started the job
  };
  std::vector<Target> targets_locked(std::optional<SessionId> origin, const std::string& case_id) const;
  DeviceRole role_of_locked(const std::string& device_name) const;

  void post(SessionId id, OutgoingMessage message);
  void send_status(SessionId id, const std::string& device, const protocol::Status& status);
  void send_error(SessionId id, const std::string& device, protocol::ErrorKind kind, const std::string& what);
  protocol::HeaderVersion version_of(SessionId id) const;

  ServiceOptions options_;
  Pipeline& pipeline_;
  Parameters defaults_;
  CaseStore store_;
  const std::chrono::steady_clock::time_point started_;

  mutable std::mutex mutex_;  // everything below, and the states in cases_
  std::map<SessionId, SessionState> sessions_;
  SessionId next_session_ = 1;
  std::uint64_t next_result_set_ = 1;
  std::optional<std::string> active_case_;
  std::map<std::string, CaseState> cases_;
  std::map<std::string, LatestPose> poses_;
  std::map<std::string, DeviceRole> aliases_;
  std::uint64_t transforms_received_ = 0;
  bool shut_down_ = false;

  std::mutex record_mutex_;
  std::unique_ptr<protocol::RecordingWriter> recording_;

  std::unique_ptr<JobQueue> jobs_;  // last: its workers call back into the members above
};

// Where the daemon stands: resident and peak memory of this process in KiB (/proc/self/status).
struct MemoryUse {
  std::uint64_t rss_kib = 0;
  std::uint64_t peak_rss_kib = 0;
};
MemoryUse memory_use();

}  // namespace brainshift::server
