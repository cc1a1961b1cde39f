// The worker lanes and their documented policy (server/README.md, "Jobs").
#include <catch2/catch.hpp>

#include <condition_variable>
#include <mutex>

#include "server/job_queue.h"
#include "tests/server/fake_pipeline.h"

using namespace brainshift::server;
using namespace brainshift::server::testing;
using namespace std::chrono_literals;

namespace {

// Collects every event; waits for a job's terminal one.
class Recorder {
 public:
  void operator()(const JobEvent& e) {
    {
      std::lock_guard lock(mutex_);
      events_.push_back(e);
    }
    changed_.notify_all();
  }
  JobEvent wait_terminal(std::uint64_t id, std::chrono::milliseconds timeout = 20s) {
    std::unique_lock lock(mutex_);
    JobEvent found;
    const bool ok = changed_.wait_for(lock, timeout, [&] {
      for (const auto& e : events_) {
        if (e.job_id == id && is_terminal(e.state)) {
          found = e;
          return true;
        }
      }
      return false;
    });
    if (!ok) throw std::runtime_error("job " + std::to_string(id) + " did not end");
    return found;
  }
  std::vector<JobEvent> of(std::uint64_t id) {
    std::lock_guard lock(mutex_);
    std::vector<JobEvent> out;
    for (const auto& e : events_) {
      if (e.job_id == id) out.push_back(e);
    }
    return out;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<JobEvent> events_;
};

JobSpec spec(JobKind kind, const std::string& case_id, JobWork work, std::chrono::milliseconds timeout = 20s) {
  JobSpec s;
  s.kind = kind;
  s.case_id = case_id;
  s.timeout = timeout;
  s.work = std::move(work);
  return s;
}

}  // namespace

TEST_CASE("a running model build does not hold back a registration", "[jobs]") {
  Recorder rec;
  Gate build_gate;
  build_gate.close();
  JobQueue q([&](const JobEvent& e) { rec(e); });
  const auto build = q.submit(spec(JobKind::kBuild, "A", [&](const ProgressCallback& p, const CancelToken& c) {
    p("mesh", 0.1, "");
    build_gate.pass(c);
  }));
  REQUIRE(build_gate.wait_entered(20s));
  const auto reg = q.submit(spec(JobKind::kRegister, "B", [](const ProgressCallback& p, const CancelToken&) {
    p("solve", 0.5, "");
  }));
  CHECK(rec.wait_terminal(reg).state == JobState::kDone);
  const auto snap = q.snapshot();
  REQUIRE(snap.size() == 1);
  CHECK(snap[0].id == build);
  CHECK(snap[0].state == JobState::kRunning);
  CHECK(snap[0].stage == "mesh");
  build_gate.open();
  CHECK(rec.wait_terminal(build).state == JobState::kDone);
}

TEST_CASE("events of a job come in order Queued, Running..., one terminal with stage timings", "[jobs]") {
  Recorder rec;
  JobQueue q([&](const JobEvent& e) { rec(e); });
  const auto id = q.submit(spec(JobKind::kRegister, "A", [](const ProgressCallback& p, const CancelToken&) {
    p("extract", 0.0, "");
    p("extract", 0.2, "");
    p("solve", 0.5, "");
  }));
  const JobEvent end = rec.wait_terminal(id);
  const auto events = rec.of(id);
  REQUIRE(events.size() == 6);
  CHECK(events[0].state == JobState::kQueued);
  for (int i = 1; i < 5; ++i) CHECK(events[i].state == JobState::kRunning);
  CHECK(events[2].stage == "extract");
  CHECK(events[4].stage == "solve");
  CHECK(end.state == JobState::kDone);
  REQUIRE(end.stages.size() == 2);
  CHECK(end.stages[0].name == "extract");
  CHECK(end.stages[1].name == "solve");
  CHECK(end.stages[0].seconds >= 0);
  CHECK(end.elapsed_s >= end.stages[0].seconds + end.stages[1].seconds - 1e-9);
}

TEST_CASE("latest wins: a new job of the same kind and case cancels the queued and the running one", "[jobs]") {
  Recorder rec;
  Gate gate;
  gate.close();
  JobQueue q([&](const JobEvent& e) { rec(e); });
  auto held = [&](const ProgressCallback&, const CancelToken& c) { gate.pass(c); };
  const auto first = q.submit(spec(JobKind::kRegister, "A", held));
  REQUIRE(gate.wait_entered(20s));
  const auto other_case = q.submit(spec(JobKind::kRegister, "B", held));  // queued behind `first`
  const auto second = q.submit(spec(JobKind::kRegister, "A", held));      // supersedes `first`
  const auto third = q.submit(spec(JobKind::kRegister, "A", [](const ProgressCallback&, const CancelToken&) {}));
  const JobEvent e1 = rec.wait_terminal(first);
  CHECK(e1.state == JobState::kCancelled);
  CHECK_THAT(e1.message, Catch::Contains("superseded by job " + std::to_string(second)));
  const JobEvent e2 = rec.wait_terminal(second);  // dropped while queued
  CHECK(e2.state == JobState::kCancelled);
  CHECK(e2.elapsed_s == 0);
  gate.open();
  CHECK(rec.wait_terminal(other_case).state == JobState::kDone);  // another case is not touched
  CHECK(rec.wait_terminal(third).state == JobState::kDone);
}

TEST_CASE("cancel by id and by case, unknown ids are reported", "[jobs]") {
  Recorder rec;
  Gate gate;
  gate.close();
  JobQueue q([&](const JobEvent& e) { rec(e); });
  auto held = [&](const ProgressCallback&, const CancelToken& c) { gate.pass(c); };
  const auto a = q.submit(spec(JobKind::kBuild, "A", held));
  REQUIRE(gate.wait_entered(20s));
  const auto b = q.submit(spec(JobKind::kRegister, "A", held));
  CHECK_FALSE(q.cancel(999, "nobody"));
  CHECK(q.cancel(a, "by test"));
  const JobEvent ea = rec.wait_terminal(a);
  CHECK(ea.state == JobState::kCancelled);
  CHECK(ea.message == "by test");
  CHECK(q.cancel_case("A", "case cancelled") == 1);
  CHECK(rec.wait_terminal(b).state == JobState::kCancelled);
  CHECK(q.wait_idle(20s));
}

TEST_CASE("a job that overruns its timeout ends TimedOut with a Timeout error", "[jobs]") {
  Recorder rec;
  Gate gate;
  gate.close();
  JobQueue q([&](const JobEvent& e) { rec(e); });
  const auto id = q.submit(spec(
      JobKind::kRegister, "A", [&](const ProgressCallback&, const CancelToken& c) { gate.pass(c); }, 50ms));
  const JobEvent e = rec.wait_terminal(id);
  CHECK(e.state == JobState::kTimedOut);
  CHECK(e.error_kind == brainshift::protocol::ErrorKind::kTimeout);
  CHECK_THAT(e.message, Catch::Contains("timed out"));
}

TEST_CASE("failures keep their kind: invalid input, not converged, internal", "[jobs]") {
  Recorder rec;
  JobQueue q([&](const JobEvent& e) { rec(e); });
  using brainshift::protocol::ErrorKind;
  const auto bad = q.submit(spec(JobKind::kRegister, "A", [](const ProgressCallback&, const CancelToken&) {
    throw std::invalid_argument("threshold -1 is negative");
  }));
  const auto nc = q.submit(spec(JobKind::kRegister, "B", [](const ProgressCallback&, const CancelToken&) {
    throw NotConverged("PGS residual 1e-2 after 500 sweeps");
  }));
  const auto internal = q.submit(spec(JobKind::kRegister, "C", [](const ProgressCallback&, const CancelToken&) {
    throw std::runtime_error("out of disk");
  }));
  const JobEvent e1 = rec.wait_terminal(bad);
  CHECK(e1.state == JobState::kFailed);
  CHECK(e1.error_kind == ErrorKind::kInvalidInput);
  CHECK(e1.message == "threshold -1 is negative");
  CHECK(rec.wait_terminal(nc).error_kind == ErrorKind::kNotConverged);
  CHECK(rec.wait_terminal(internal).error_kind == ErrorKind::kInternal);
}

TEST_CASE("shutdown cancels running and queued jobs with ShuttingDown and refuses new ones", "[jobs]") {
  Recorder rec;
  Gate gate;
  gate.close();
  JobQueue q([&](const JobEvent& e) { rec(e); });
  auto held = [&](const ProgressCallback&, const CancelToken& c) { gate.pass(c); };
  const auto running = q.submit(spec(JobKind::kBuild, "A", held));
  REQUIRE(gate.wait_entered(20s));
  const auto queued = q.submit(spec(JobKind::kBuild, "B", held));
  q.shutdown("daemon shutting down");
  for (auto id : {running, queued}) {
    const JobEvent e = rec.wait_terminal(id, 1s);  // shutdown() has joined: events are there
    CHECK(e.state == JobState::kCancelled);
    CHECK(e.error_kind == brainshift::protocol::ErrorKind::kShuttingDown);
  }
  CHECK_THROWS_WITH(q.submit(spec(JobKind::kBuild, "C", held)), Catch::Contains("shutting down"));
}
