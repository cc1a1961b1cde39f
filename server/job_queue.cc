#include "server/job_queue.h"

#include <spdlog/spdlog.h>

namespace brainshift::server {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

std::string job_kind_name(JobKind kind) {
  switch (kind) {
    case JobKind::kBuild: return "build";
    case JobKind::kRegister: return "register";
    case JobKind::kPrepare: return "prepare";
  }
  return "unknown";
}

std::string job_state_name(JobState state) {
  switch (state) {
    case JobState::kQueued: return "Queued";
    case JobState::kRunning: return "Running";
    case JobState::kDone: return "Done";
    case JobState::kFailed: return "Failed";
    case JobState::kCancelled: return "Cancelled";
    case JobState::kTimedOut: return "TimedOut";
  }
  return "Unknown";
}

bool is_terminal(JobState state) { return state != JobState::kQueued && state != JobState::kRunning; }

struct JobQueue::Job {
  std::uint64_t id = 0;
  JobSpec spec;
  CancelToken token;
  std::string cancel_reason;  // set with token.request_stop(), under the queue mutex
  Clock::time_point submitted;
  Clock::time_point started;
  JobState state = JobState::kQueued;
  std::string stage;
  double fraction = 0;
  std::vector<StageTiming> stages;
  Clock::time_point stage_started;

  JobEvent event(JobState s) const {
    JobEvent e;
    e.job_id = id;
    e.kind = spec.kind;
    e.case_id = spec.case_id;
    e.origin_session = spec.origin_session;
    e.state = s;
    return e;
  }
};

JobQueue::JobQueue(JobObserver observer) : observer_(std::move(observer)) {
  build_.worker = std::thread([this] { worker_loop(build_); });
  register_.worker = std::thread([this] { worker_loop(register_); });
}

JobQueue::~JobQueue() { shutdown("daemon shutting down"); }

std::uint64_t JobQueue::reserve_id() {
  std::lock_guard lock(mutex_);
  return next_id_++;
}

std::uint64_t JobQueue::submit(JobSpec spec) {
  auto job = std::make_shared<Job>();
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw std::runtime_error("the job queue is shutting down");
    job->id = spec.id != 0 ? spec.id : next_id_++;
  }
  job->spec = std::move(spec);
  job->submitted = Clock::now();
  observer_(job->event(JobState::kQueued));
  std::vector<std::shared_ptr<Job>> dropped;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) {
      job->cancel_reason = "daemon shutting down";
      dropped.push_back(job);
    } else {
      const std::string reason = "superseded by job " + std::to_string(job->id);
      dropped = cancel_where_locked(
          [&](const Job& j) { return j.spec.kind == job->spec.kind && j.spec.case_id == job->spec.case_id; }, reason);
      lane_of(job->spec.kind).queue.push_back(job);
    }
  }
  changed_.notify_all();
  emit_cancelled(dropped);
  return job->id;
}

std::vector<std::shared_ptr<JobQueue::Job>> JobQueue::cancel_where_locked(
    const std::function<bool(const Job&)>& match, const std::string& reason) {
  std::vector<std::shared_ptr<Job>> dropped;
  for (Lane* lane : {&build_, &register_}) {
    for (auto it = lane->queue.begin(); it != lane->queue.end();) {
      if (match(**it)) {
        (*it)->cancel_reason = reason;
        dropped.push_back(*it);
        it = lane->queue.erase(it);
      } else {
        ++it;
      }
    }
    if (lane->running && match(*lane->running) && !lane->running->token.stop_requested()) {
      lane->running->cancel_reason = reason;
      lane->running->token.request_stop();
    }
  }
  return dropped;
}

void JobQueue::emit_cancelled(const std::vector<std::shared_ptr<Job>>& dropped) {
  for (const auto& job : dropped) {
    JobEvent e = job->event(JobState::kCancelled);
    e.message = job->cancel_reason;
    e.error_kind = job->cancel_reason == "daemon shutting down" ? protocol::ErrorKind::kShuttingDown
                                                                : protocol::ErrorKind::kOk;
    e.queued_s = seconds_between(job->submitted, Clock::now());
    observer_(e);
  }
  if (!dropped.empty()) changed_.notify_all();
}

bool JobQueue::cancel(std::uint64_t id, const std::string& reason) {
  bool found = false;
  std::vector<std::shared_ptr<Job>> dropped;
  {
    std::lock_guard lock(mutex_);
    for (Lane* lane : {&build_, &register_}) {
      found = found || (lane->running && lane->running->id == id);
      for (const auto& j : lane->queue) found = found || j->id == id;
    }
    dropped = cancel_where_locked([&](const Job& j) { return j.id == id; }, reason);
  }
  emit_cancelled(dropped);
  return found;
}

std::size_t JobQueue::cancel_case(const std::string& case_id, const std::string& reason) {
  std::size_t count = 0;
  std::vector<std::shared_ptr<Job>> dropped;
  {
    std::lock_guard lock(mutex_);
    for (Lane* lane : {&build_, &register_}) {
      if (lane->running && lane->running->spec.case_id == case_id && !lane->running->token.stop_requested()) ++count;
    }
    dropped = cancel_where_locked([&](const Job& j) { return j.spec.case_id == case_id; }, reason);
  }
  emit_cancelled(dropped);
  return count + dropped.size();
}

void JobQueue::shutdown(const std::string& reason) {
  std::vector<std::shared_ptr<Job>> dropped;
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && !build_.worker.joinable() && !register_.worker.joinable()) return;
    stopping_ = true;
    dropped = cancel_where_locked([](const Job&) { return true; }, reason);
  }
  changed_.notify_all();
  emit_cancelled(dropped);
  for (Lane* lane : {&build_, &register_}) {
    if (lane->worker.joinable()) lane->worker.join();
  }
}

std::vector<JobSnapshot> JobQueue::snapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<JobSnapshot> out;
  for (const Lane* lane : {&build_, &register_}) {
    auto add = [&](const Job& j) {
      if (is_terminal(j.state)) return;
      out.push_back(JobSnapshot{j.id, j.spec.kind, j.spec.case_id, j.state, j.stage, j.fraction});
    };
    if (lane->running) add(*lane->running);
    for (const auto& j : lane->queue) add(*j);
  }
  return out;
}

bool JobQueue::wait_idle(std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] {
    return build_.queue.empty() && register_.queue.empty() && !build_.running && !register_.running;
  });
}

void JobQueue::worker_loop(Lane& lane) {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return stopping_ || !lane.queue.empty(); });
      if (stopping_ && lane.queue.empty()) return;
      job = lane.queue.front();
      lane.queue.pop_front();
      job->state = JobState::kRunning;
      job->started = Clock::now();
      job->token.set_deadline(job->started + job->spec.timeout);
      lane.running = job;
    }
    run(*job);
    {
      std::lock_guard lock(mutex_);
      lane.running.reset();
    }
    changed_.notify_all();
  }
}

void JobQueue::run(Job& job) {
  JobEvent start = job.event(JobState::kRunning);
  start.queued_s = seconds_between(job.submitted, job.started);
  observer_(start);

  const ProgressCallback progress = [&](std::string_view stage, double fraction, std::string_view message) {
    const Clock::time_point now = Clock::now();
    {
      std::lock_guard lock(mutex_);
      if (job.stage != stage) {
        if (!job.stage.empty()) job.stages.push_back({job.stage, seconds_between(job.stage_started, now)});
        job.stage = std::string(stage);
        job.stage_started = now;
      }
      job.fraction = fraction;
    }
    JobEvent e = job.event(JobState::kRunning);
    e.stage = std::string(stage);
    e.fraction = fraction;
    e.message = std::string(message);
    e.elapsed_s = seconds_between(job.started, now);
    observer_(e);
  };

  JobState final_state = JobState::kDone;
  protocol::ErrorKind kind = protocol::ErrorKind::kOk;
  std::string reason;
  try {
    job.spec.work(progress, job.token);
  } catch (const JobStopped& e) {
    final_state = JobState::kCancelled;
    reason = e.what();
  } catch (const NotConverged& e) {
    final_state = JobState::kFailed;
    kind = protocol::ErrorKind::kNotConverged;
    reason = e.what();
  } catch (const JobError& e) {
    final_state = JobState::kFailed;
    kind = e.kind;
    reason = e.what();
  } catch (const std::invalid_argument& e) {
    final_state = JobState::kFailed;
    kind = protocol::ErrorKind::kInvalidInput;
    reason = e.what();
  } catch (const std::exception& e) {
    final_state = JobState::kFailed;
    kind = protocol::ErrorKind::kInternal;
    reason = e.what();
  } catch (...) {
    final_state = JobState::kFailed;
    kind = protocol::ErrorKind::kInternal;
    reason = "unknown exception";
  }
  const Clock::time_point end = Clock::now();
  JobEvent e = job.event(JobState::kDone);
  {
    std::lock_guard lock(mutex_);
    if (!job.stage.empty()) job.stages.push_back({job.stage, seconds_between(job.stage_started, end)});
    if (final_state == JobState::kCancelled || (final_state == JobState::kFailed && job.token.stop_requested())) {
      // A pipeline may report a stop as another exception: the token tells why it stopped.
      if (job.token.deadline_passed() && job.cancel_reason.empty()) {
        final_state = JobState::kTimedOut;
        kind = protocol::ErrorKind::kTimeout;
        reason = "timed out after " + std::to_string(job.spec.timeout.count() / 1000.0) + " s";
      } else if (!job.cancel_reason.empty()) {
        final_state = JobState::kCancelled;
        kind = job.cancel_reason == "daemon shutting down" ? protocol::ErrorKind::kShuttingDown
                                                           : protocol::ErrorKind::kOk;
        reason = job.cancel_reason;
      }
    }
    job.state = final_state;
    e.stages = job.stages;
  }
  e.state = final_state;
  e.error_kind = kind;
  e.message = reason;
  e.queued_s = seconds_between(job.submitted, job.started);
  e.elapsed_s = seconds_between(job.started, end);
  if (final_state == JobState::kFailed) {
    spdlog::warn("job {} ({} {}) failed: {}", job.id, job_kind_name(job.spec.kind), job.spec.case_id, reason);
  } else {
    spdlog::info("job {} ({} {}) {} after {:.3f} s{}", job.id, job_kind_name(job.spec.kind), job.spec.case_id,
                 job_state_name(final_state), e.elapsed_s, reason.empty() ? "" : ": " + reason);
  }
  observer_(e);
}

}  // namespace brainshift::server
