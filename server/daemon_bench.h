// The daemon benchmark (issue 7, "Benchmark"): replays a session recording against an
// in-process daemon on a loopback port with any Pipeline, while a tracker peer streams
// TRANSFORM, and reports
//   - per job: latency from the last byte of the triggering message sent (for a registration,
//     the second US volume of the acquisition) to the job's terminal STATUS, which the daemon
//     sends right after the last result byte (server/README.md: results precede it);
//   - TRANSFORM throughput (messages the daemon processed per second; the tracker sends
//     bursts of `transform_burst` at `transforms_per_second` and then a GET_STATUS, whose
//     answer says all were handled), the time from a burst's first TRANSFORM to that answer
//     (an upper bound of a TRANSFORM's latency) and the GET_STATUS round trip, each split by
//     whether a registration was running;
//   - with `viewers` > 0, that many viewer sessions on the case that read every result, the
//     first of which also sends a GET_STATUS every `query_interval` (or, when one is still
//     unanswered, as soon as it is answered): its round trip while results
//     stream (replies go ahead of queued bulk results, at message boundaries), over all its
//     queries and over those made while results streamed to it (`while_streaming`), and
//     the bytes each viewer received;
//   - memory: resident and peak of this process (daemon, replay client, tracker, viewers).
// Figures only: nothing passes or fails on time (DESIGN.md §3).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/parameters.h"
#include "server/pipeline.h"

namespace brainshift::server {

struct DaemonBenchOptions {
  std::filesystem::path recording;   // the session to replay (e.g. the colin27 phantom's)
  std::filesystem::path work_dir;    // case store and results go here (emptied first)
  int transform_burst = 10;          // TRANSFORMs per burst before each GET_STATUS
  double transforms_per_second = 1000;  // pace of the tracker; 0 = as fast as the daemon takes them
  int viewers = 0;                   // sessions that select the recording's case and read its results
  std::chrono::milliseconds query_interval{20};  // the querying viewer's GET_STATUS period
  std::string case_id;               // the recording's case (for the viewers)
};

// Returns the report as JSON text (also what the benchmark programs print).
std::string run_daemon_bench(const DaemonBenchOptions& options, Pipeline& pipeline, const Parameters& defaults);
// The same against a running daemon (e.g. `brainshift serve` with the product pipeline):
// the memory figures are the daemon's own, from its GET_STATUS (peak since it started).
// options.work_dir is not used.
std::string run_daemon_bench_against(const DaemonBenchOptions& options, const std::string& host, std::uint16_t port);

}  // namespace brainshift::server
