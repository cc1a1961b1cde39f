// JobQueue: the daemon's two worker lanes and its job policy (server/README.md, "Jobs").
//
//   lane "build"     one worker thread for model builds (minutes);
//   lane "register"  one worker thread for intraop registrations (seconds), and for
//                    preparing a case's model for them (load and factorization),
// so a long build never holds back the registration of another (or the same) case.
// Within a lane jobs run one at a time, first come first served. Latest-wins per case: a
// new job of the same kind and case cancels the older one, queued (dropped at once) or
// running (its CancelToken is set; the pipeline stops at its next check). Every job has a
// timeout counted from the moment it starts running; it reaches the pipeline through the
// same CancelToken (cooperative: a pipeline that never checks cannot be stopped).
//
// Every change of a job is reported to the observer as a JobEvent: Queued (from submit, on
// the caller's thread, before the job can start), Running (start, then each progress report
// with its stage), then exactly one terminal event: Done, Failed, Cancelled or TimedOut,
// carrying the stage timings (a stage lasts from its first progress report to the next
// stage's or the job's end). Events of one job arrive in that order.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "protocol/status_codec.h"
#include "server/pipeline.h"

namespace brainshift::server {

enum class JobKind { kBuild, kRegister, kPrepare };
enum class JobState { kQueued, kRunning, kDone, kFailed, kCancelled, kTimedOut };

std::string job_kind_name(JobKind kind);    // "build", "register", "prepare"
std::string job_state_name(JobState state);  // "Queued", "Running", "Done", "Failed", ...
bool is_terminal(JobState state);

// Thrown by a job's own work for a failure with a known kind (e.g. kNotReady: no model).
class JobError : public std::runtime_error {
 public:
  JobError(protocol::ErrorKind kind, const std::string& what) : std::runtime_error(what), kind(kind) {}
  protocol::ErrorKind kind;
};

struct StageTiming {
  std::string name;
  double seconds = 0;
};

struct JobEvent {
  std::uint64_t job_id = 0;
  JobKind kind = JobKind::kBuild;
  std::string case_id;
  std::uint64_t origin_session = 0;
  JobState state = JobState::kQueued;
  std::string stage;           // Running: current stage
  double fraction = 0;         // Running: in [0, 1]
  std::string message;         // Running: the pipeline's message; terminal: the reason
  protocol::ErrorKind error_kind = protocol::ErrorKind::kOk;  // Failed / TimedOut / Cancelled
  std::vector<StageTiming> stages;  // terminal events
  double queued_s = 0;         // time spent waiting in the lane, s
  double elapsed_s = 0;        // time since the job started running, s
};

using JobWork = std::function<void(const ProgressCallback& progress, const CancelToken& cancel)>;
using JobObserver = std::function<void(const JobEvent&)>;

struct JobSpec {
  JobKind kind = JobKind::kBuild;
  std::string case_id;
  std::uint64_t origin_session = 0;
  std::chrono::milliseconds timeout{60000};
  JobWork work;
  std::uint64_t id = 0;  // from reserve_id(), or 0: submit() assigns one
};

struct JobSnapshot {
  std::uint64_t id = 0;
  JobKind kind = JobKind::kBuild;
  std::string case_id;
  JobState state = JobState::kQueued;
  std::string stage;
  double fraction = 0;
};

class JobQueue {
 public:
  explicit JobQueue(JobObserver observer);
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // An id for a job submitted later (so a command can be answered with the id before the
  // job's first event is sent).
  std::uint64_t reserve_id();
  // Queues the job (latest-wins, see above) and returns its id (ids start at 1).
  // Throws std::runtime_error after shutdown().
  std::uint64_t submit(JobSpec spec);
  // Cancels one queued or running job; false if no such job is queued or running.
  bool cancel(std::uint64_t id, const std::string& reason);
  // Cancels every queued or running job of `case_id`; returns how many.
  std::size_t cancel_case(const std::string& case_id, const std::string& reason);
  // Cancels everything, waits for the running jobs to return, stops the workers.
  void shutdown(const std::string& reason);

  // The queued and running jobs (a job that has ended is not listed).
  std::vector<JobSnapshot> snapshot() const;
  // Waits until no job is queued or running (tests, replay); false on timeout.
  bool wait_idle(std::chrono::milliseconds timeout) const;

 private:
  struct Job;
  struct Lane {
    std::deque<std::shared_ptr<Job>> queue;
    std::shared_ptr<Job> running;
    std::thread worker;
  };
  void worker_loop(Lane& lane);
  void run(Job& job);
  std::vector<std::shared_ptr<Job>> cancel_where_locked(const std::function<bool(const Job&)>& match,
                                                        const std::string& reason);
  void emit_cancelled(const std::vector<std::shared_ptr<Job>>& dropped);
  Lane& lane_of(JobKind kind) { return kind == JobKind::kBuild ? build_ : register_; }

  JobObserver observer_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  bool stopping_ = false;
  std::uint64_t next_id_ = 1;
  Lane build_;
  Lane register_;
};

}  // namespace brainshift::server
